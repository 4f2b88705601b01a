# vision_pc: geometry (#6) and perception (#8) libraries, one binary with subcommands.
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d ccalib video)

add_subdirectory(geometry)
add_subdirectory(perception)
add_subdirectory(client)

add_executable(vision_pc src/main.cpp)
target_include_directories(vision_pc PRIVATE src)
target_link_libraries(vision_pc PRIVATE panohead_config panohead_geometry_commands panohead_perception_commands)
panohead_warnings(vision_pc)
