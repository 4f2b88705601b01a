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

# ---- Code generation (issue #3): nothing generated is committed or edited by hand. ----
# Python with cantools and cyclonedds (the project venv; /tmp/venvtest while ci/setup builds it).
if(EXISTS ${CMAKE_SOURCE_DIR}/.venv/bin/python)
  set(_panohead_python_default ${CMAKE_SOURCE_DIR}/.venv/bin/python)
else()
  set(_panohead_python_default /tmp/venvtest/bin/python)
endif()
set(PANOHEAD_PYTHON ${_panohead_python_default} CACHE FILEPATH "Python interpreter with cantools and cyclonedds (code generation)")

# CAN: C pack/unpack from the DBC (cantools), wrapped by panohead_can_protocol.
set(PANOHEAD_DBC ${CMAKE_CURRENT_SOURCE_DIR}/can/panohead.dbc)
set(_can_gen_dir ${CMAKE_BINARY_DIR}/generated/can)
add_custom_command(
  OUTPUT ${_can_gen_dir}/panohead_can.c ${_can_gen_dir}/panohead_can.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_can_gen_dir}
  COMMAND ${PANOHEAD_PYTHON} -m cantools generate_c_source ${PANOHEAD_DBC}
          --database-name panohead_can --use-round -o ${_can_gen_dir}
  DEPENDS ${PANOHEAD_DBC}
  COMMENT "cantools: generating C pack/unpack from panohead.dbc"
  VERBATIM)
# Generated C: compiled without the project's -Werror set (we do not edit generated code).
add_library(panohead_can_generated STATIC ${_can_gen_dir}/panohead_can.c)
target_include_directories(panohead_can_generated PUBLIC ${_can_gen_dir})
target_link_libraries(panohead_can_generated PRIVATE m)
set_target_properties(panohead_can_generated PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(panohead_can_protocol can/src/can_protocol.cpp)
target_include_directories(panohead_can_protocol PUBLIC can/include)
target_link_libraries(panohead_can_protocol PUBLIC panohead_canbus PRIVATE panohead_can_generated)
panohead_warnings(panohead_can_protocol)

panohead_add_gtest(can_protocol_test SOURCES can/tests/can_protocol_test.cpp LIBS panohead_can_protocol)
