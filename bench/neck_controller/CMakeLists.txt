# bench_neck_loop: the controller's 1 kHz loop timing (wake latency, period jitter, compute per
# cycle) next to cyclictest (rt-tests) run on the same machine right after; JSON with the p99 ratio.
add_executable(bench_neck_loop bench_neck_loop.cpp)
target_link_libraries(bench_neck_loop PRIVATE panohead_neck_app)
panohead_warnings(bench_neck_loop)
