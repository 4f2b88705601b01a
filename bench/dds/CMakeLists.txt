# bench_dds_request: request -> reply round trip through panohead_dds_server (validation, ownership,
# reply) vs a bare DDS echo of the same types (baseline), same process, loopback config.
add_executable(bench_dds_request bench_dds_request.cpp)
target_link_libraries(bench_dds_request PRIVATE panohead_dds_server)
target_compile_definitions(bench_dds_request PRIVATE PANOHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
panohead_warnings(bench_dds_request)
