add_executable(sim_motor src/main.cpp)
target_link_libraries(sim_motor PRIVATE panohead_config)
panohead_warnings(sim_motor)
