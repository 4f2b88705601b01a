# bench_geometry: unwarp of a 2560x1920 BGR frame with our maps vs plain cv::remap, and 1e5 triangulations.
add_executable(bench_geometry bench_geometry.cpp)
target_link_libraries(bench_geometry PRIVATE panohead_geometry opencv_core opencv_imgproc)
panohead_warnings(bench_geometry)
