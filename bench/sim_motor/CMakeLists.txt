# bench_sim_motor: plant steps per second (Plant::step at the shipped config, and the whole node
# step with CAN encode) vs the timer overhead, and the real-time loop's wake-up jitter with the
# node step in the loop vs the same absolute-deadline loop doing nothing (baseline). JSON output.
add_executable(bench_sim_motor bench_sim_motor.cpp)
target_link_libraries(bench_sim_motor PRIVATE panohead_sim_nodes panohead_config panohead_canbus)
target_compile_definitions(bench_sim_motor PRIVATE PANOHEAD_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
panohead_warnings(bench_sim_motor)
