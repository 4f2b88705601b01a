add_executable(vision_pc src/main.cpp)
target_link_libraries(vision_pc PRIVATE panohead_config)
panohead_warnings(vision_pc)
