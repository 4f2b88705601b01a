# bench_perception: end-to-end perception per 2560x1920 frame pair (median, p99, max, per stage), with a
# full-frame cv::remap and MOG2 on the same frames as baselines measured in the same run.
add_executable(bench_perception bench_perception.cpp)
target_link_libraries(bench_perception PRIVATE panohead_perception panohead_geometry opencv_imgcodecs opencv_video)
panohead_warnings(bench_perception)
