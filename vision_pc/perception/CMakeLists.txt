# Until issue #8 lands: `run` validates the config; detect/eval report that they are not built yet.
add_library(panohead_perception_commands src/commands.cpp)
target_include_directories(panohead_perception_commands PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_link_libraries(panohead_perception_commands PUBLIC panohead_config)
panohead_warnings(panohead_perception_commands)
