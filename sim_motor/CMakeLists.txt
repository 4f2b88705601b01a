# sim_motor (issue #4): the physically modelled neck as CAN nodes, with lockstep time, fault
# injection and a Modbus TCP test bench. Layers: model/ (pure physics + drive logic, no I/O),
# nodes/ (CAN nodes, clocks, fault injection), bench_server/ (Modbus TCP), src/ (the binary).

# Header-only quadrature signal generator, for other components' decoder tests.
add_library(panohead_sim_quadrature INTERFACE)
target_include_directories(panohead_sim_quadrature INTERFACE model/include)

add_library(panohead_sim_model model/src/params.cpp model/src/plant.cpp model/src/encoder.cpp model/src/drive.cpp)
target_include_directories(panohead_sim_model PUBLIC model/include)
panohead_warnings(panohead_sim_model)

add_executable(sim_motor src/main.cpp)
target_link_libraries(sim_motor PRIVATE panohead_sim_model panohead_config)
panohead_warnings(sim_motor)

panohead_add_gtest(sim_motor_model_test
  SOURCES tests/plant_test.cpp tests/encoder_test.cpp tests/drive_test.cpp
  LIBS panohead_sim_model)
