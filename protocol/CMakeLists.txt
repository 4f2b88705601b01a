# protocol/: the contracts between components — configuration conventions (SPEC §7), the CAN
# transport, and the DDS and CAN protocol definitions with their generated code (issue #3).

add_library(panohead_config config/src/config.cpp config/src/cli.cpp)
target_include_directories(panohead_config PUBLIC config/include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(panohead_config PRIVATE PkgConfig::YAMLCPP)
panohead_warnings(panohead_config)

add_library(panohead_canbus canbus/src/can_bus.cpp canbus/src/socketcan_bus.cpp canbus/src/inprocess_bus.cpp)
target_include_directories(panohead_canbus PUBLIC canbus/include)
target_link_libraries(panohead_canbus PUBLIC Threads::Threads)
panohead_warnings(panohead_canbus)

# can_peer: a SocketCAN test peer used by the HIL suite (echo / send / receive modes).
add_executable(can_peer canbus/tools/can_peer.cpp)
target_link_libraries(can_peer PRIVATE panohead_canbus panohead_config)
panohead_warnings(can_peer)

panohead_add_gtest(config_test SOURCES config/tests/config_test.cpp config/tests/cli_test.cpp LIBS panohead_config)
panohead_add_gtest(canbus_test SOURCES canbus/tests/inprocess_bus_test.cpp canbus/tests/socketcan_bus_test.cpp LIBS panohead_canbus)
