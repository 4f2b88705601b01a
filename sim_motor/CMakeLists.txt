# sim_motor (issue #4): the physically modelled neck as CAN nodes, with lockstep time, fault
# injection and a Modbus TCP test bench. Layers: model/ (pure physics + drive logic, no I/O),
# nodes/ (CAN nodes, clocks, config), bench_server/ (Modbus TCP), src/ (the binary).
pkg_check_modules(LIBMODBUS REQUIRED IMPORTED_TARGET libmodbus)

# Header-only quadrature signal generator, for other components' decoder tests.
add_library(panohead_sim_quadrature INTERFACE)
target_include_directories(panohead_sim_quadrature INTERFACE model/include)

add_library(panohead_sim_model model/src/params.cpp model/src/plant.cpp model/src/encoder.cpp model/src/drive.cpp)
target_include_directories(panohead_sim_model PUBLIC model/include)
panohead_warnings(panohead_sim_model)

add_library(panohead_sim_nodes nodes/src/neck_nodes.cpp nodes/src/clock.cpp nodes/src/runner.cpp nodes/src/sim_config.cpp)
target_include_directories(panohead_sim_nodes PUBLIC nodes/include)
target_link_libraries(panohead_sim_nodes PUBLIC panohead_sim_model panohead_can_protocol panohead_canbus
                      PRIVATE panohead_config)
panohead_warnings(panohead_sim_nodes)

add_library(panohead_sim_bench_server bench_server/src/bench_server.cpp)
target_include_directories(panohead_sim_bench_server PUBLIC bench_server/include)
target_link_libraries(panohead_sim_bench_server PUBLIC panohead_sim_nodes PRIVATE PkgConfig::LIBMODBUS Threads::Threads)
panohead_warnings(panohead_sim_bench_server)

add_executable(sim_motor src/main.cpp)
target_link_libraries(sim_motor PRIVATE panohead_sim_nodes panohead_sim_bench_server panohead_config panohead_canbus)
panohead_warnings(sim_motor)

panohead_add_gtest(sim_motor_model_test
  SOURCES tests/plant_test.cpp tests/encoder_test.cpp tests/drive_test.cpp
  LIBS panohead_sim_model)
panohead_add_gtest(sim_motor_nodes_test
  SOURCES tests/nodes_test.cpp tests/config_test.cpp tests/bench_server_test.cpp
  LIBS panohead_sim_nodes panohead_sim_bench_server panohead_config)
if(TARGET sim_motor_nodes_test)
  target_compile_definitions(sim_motor_nodes_test PRIVATE PANOHEAD_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/..")
  target_link_libraries(sim_motor_nodes_test PRIVATE PkgConfig::LIBMODBUS)
endif()
