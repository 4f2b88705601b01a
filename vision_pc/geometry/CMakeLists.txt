# vision_pc geometry (issue #6): catadioptric camera model, mirror design, unwarping, rectification,
# depth and calibration. panohead_geometry is the pure library (Eigen + OpenCV maps, the rig loader);
# panohead_geometry_commands holds the CLI subcommands (geometry, mirror-design, calibrate).
add_library(panohead_geometry
  src/mirror.cpp
  src/camera.cpp
  src/rig.cpp
  src/stereo.cpp
  src/unwarp.cpp
  src/design.cpp
  src/calibrate.cpp)
target_include_directories(panohead_geometry PUBLIC include)
target_link_libraries(panohead_geometry
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc
  PRIVATE panohead_config opencv_calib3d opencv_ccalib)
target_include_directories(panohead_geometry SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
panohead_warnings(panohead_geometry)

add_library(panohead_geometry_commands src/commands.cpp src/csv.cpp)
target_include_directories(panohead_geometry_commands PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src src)
target_link_libraries(panohead_geometry_commands PUBLIC panohead_config PRIVATE panohead_geometry opencv_imgcodecs)
panohead_warnings(panohead_geometry_commands)

panohead_add_gtest(geometry_test
  SOURCES tests/mirror_test.cpp tests/camera_test.cpp tests/rig_test.cpp tests/stereo_test.cpp tests/unwarp_test.cpp tests/design_test.cpp tests/calibrate_test.cpp
          tests/csv_test.cpp src/csv.cpp
  LIBS panohead_geometry panohead_config opencv_imgcodecs)
if(TARGET geometry_test)
  target_include_directories(geometry_test PRIVATE src)
  target_compile_definitions(geometry_test PRIVATE PANOHEAD_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
endif()
