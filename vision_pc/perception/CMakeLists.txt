# vision_pc perception (issue #8): sources, ego-motion-compensated motion segmentation, ROI features,
# matching and depth through the geometry library, attention, and the run/detect/eval subcommands.
add_library(panohead_perception
  src/motion2d.cpp
  src/ego_motion.cpp
  src/panorama.cpp
  src/segmentation.cpp
  src/stack_carry.cpp
  src/process_memory.cpp
  src/attention.cpp
  src/tracker.cpp
  src/pipeline.cpp
  src/stereo_refine.cpp
  src/detect_io.cpp)
target_include_directories(panohead_perception PUBLIC include)
target_link_libraries(panohead_perception PUBLIC panohead_geometry panohead_config ${OpenCV_LIBS} Eigen3::Eigen Threads::Threads)
panohead_warnings(panohead_perception)
# The per-pixel passes (panorama block average, stack carry, background median network, Motion2D's
# normal equations) are loops GCC vectorises and unrolls fully only at -O3, and RelWithDebInfo (the
# `release` preset, CI, the README's build) is -O2: at 78c8678 the -O2 build took 1.2-1.4x the CPU
# time per frame pair of the -O3 one (bench_perception, docs/perception.md "Speed"). Same output
# bytes as -O2 (no -ffast-math; no -march: the deployed boards differ, and the baseline ISA has no
# FMA to contract into).
target_compile_options(panohead_perception PRIVATE $<$<AND:$<CONFIG:RelWithDebInfo>,$<CXX_COMPILER_ID:GNU,Clang>>:-O3>)

# Frame sources of `run` (I/O: spool, PNG directories, OpenCV VideoCapture) and the pure stamp pairer.
add_library(panohead_perception_sources src/frame_pairing.cpp src/sources.cpp)
target_link_libraries(panohead_perception_sources PUBLIC panohead_perception PRIVATE opencv_imgcodecs opencv_videoio)
panohead_warnings(panohead_perception_sources)

add_library(panohead_perception_commands src/commands.cpp src/run_process.cpp)
target_include_directories(panohead_perception_commands PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_link_libraries(panohead_perception_commands PUBLIC panohead_config panohead_perception PRIVATE panohead_perception_sources panohead_neck_client opencv_imgcodecs opencv_videoio)
panohead_warnings(panohead_perception_commands)

panohead_add_gtest(perception_test
  SOURCES tests/motion2d_test.cpp tests/segmentation_test.cpp tests/stack_carry_test.cpp tests/wrap_ops_test.cpp tests/process_memory_test.cpp tests/attention_test.cpp tests/ego_motion_test.cpp
          tests/stereo_refine_test.cpp tests/tracker_test.cpp tests/pipeline_direction_test.cpp tests/times_csv_test.cpp
  LIBS panohead_perception)
if(TARGET perception_test)
  target_compile_definitions(perception_test PRIVATE PANOHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

panohead_add_gtest(perception_sources_test
  SOURCES tests/frame_pairing_test.cpp tests/video_source_test.cpp
  LIBS panohead_perception_sources opencv_videoio opencv_imgcodecs)
# Writes PNG sequences into MJPG AVIs and reads videos back with VideoCapture (pytest helper).
if(PANOHEAD_BUILD_TESTS)
  add_executable(perception_video_tool tests/video_tool.cpp)
  panohead_warnings(perception_video_tool)
  target_link_libraries(perception_video_tool PRIVATE ${OpenCV_LIBS})
endif()
