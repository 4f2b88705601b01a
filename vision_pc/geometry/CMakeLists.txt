# Placeholder until issue #6 lands: the geometry subcommands report that they are not built yet.
add_library(panohead_geometry_commands src/commands.cpp)
target_include_directories(panohead_geometry_commands PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_link_libraries(panohead_geometry_commands PUBLIC panohead_config)
panohead_warnings(panohead_geometry_commands)
