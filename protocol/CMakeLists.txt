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

# DDS: C types from the IDL (idlc), Python types (idlc -l py, the cyclonedds plugin).
find_package(CycloneDDS REQUIRED)
find_package(tinyxml2 REQUIRED)
find_program(PANOHEAD_IDLC idlc REQUIRED)  # Debian's cyclonedds-tools does not export an idlc target
set(PANOHEAD_IDL ${CMAKE_CURRENT_SOURCE_DIR}/dds/panohead.idl)
set(_dds_gen_dir ${CMAKE_BINARY_DIR}/generated/dds)
set(_py_gen_dir ${CMAKE_BINARY_DIR}/generated/python)
add_custom_command(
  OUTPUT ${_dds_gen_dir}/panohead.c ${_dds_gen_dir}/panohead.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_dds_gen_dir}
  COMMAND ${PANOHEAD_IDLC} -o ${_dds_gen_dir} ${PANOHEAD_IDL}
  DEPENDS ${PANOHEAD_IDL}
  COMMENT "idlc: generating C types from panohead.idl"
  VERBATIM)
add_library(panohead_dds_types STATIC ${_dds_gen_dir}/panohead.c)
target_include_directories(panohead_dds_types PUBLIC ${_dds_gen_dir})
target_link_libraries(panohead_dds_types PUBLIC CycloneDDS::ddsc)

# idlc -l py writes into the current directory, ignores -o, needs the venv's python3 first on PATH
# and exits 0 even when it generated nothing: so check the outputs exist.
get_filename_component(_py_bin_dir ${PANOHEAD_PYTHON} DIRECTORY)
set(_py_outputs ${_py_gen_dir}/panohead/__init__.py ${_py_gen_dir}/panohead/_panohead.py)
string(REPLACE ";" "|" _py_outputs_arg "${_py_outputs}")
add_custom_command(
  OUTPUT ${_py_outputs}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${_py_gen_dir}/panohead
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_py_gen_dir}
  COMMAND ${CMAKE_COMMAND} -E env "PATH=${_py_bin_dir}:$ENV{PATH}" ${PANOHEAD_IDLC} -l py ${PANOHEAD_IDL}
  COMMAND ${CMAKE_COMMAND} -DFILES=${_py_outputs_arg} -P ${CMAKE_CURRENT_SOURCE_DIR}/dds/check_generated.cmake
  WORKING_DIRECTORY ${_py_gen_dir}
  DEPENDS ${PANOHEAD_IDL}
  COMMENT "idlc -l py: generating Python types from panohead.idl"
  VERBATIM)
add_custom_target(panohead_dds_python ALL DEPENDS ${_py_outputs})

add_library(panohead_dds_qos dds/qos/src/qos_profile.cpp)
target_include_directories(panohead_dds_qos PUBLIC dds/qos/include)
target_compile_definitions(panohead_dds_qos PRIVATE PANOHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(panohead_dds_qos PUBLIC CycloneDDS::ddsc PRIVATE tinyxml2::tinyxml2)
panohead_warnings(panohead_dds_qos)
panohead_add_gtest(dds_qos_test SOURCES dds/qos/tests/qos_profile_test.cpp LIBS panohead_dds_qos)

# DDS server library (owned entities, validation, ownership) and the fake-neck test responder.
add_library(panohead_dds_server dds/server/src/server.cpp)
target_include_directories(panohead_dds_server PUBLIC dds/server/include)
target_link_libraries(panohead_dds_server PUBLIC panohead_dds_types panohead_dds_qos Threads::Threads)
panohead_warnings(panohead_dds_server)

add_executable(dds_test_responder dds/tools/test_responder.cpp)
target_link_libraries(dds_test_responder PRIVATE panohead_dds_server panohead_config)
panohead_warnings(dds_test_responder)

# Shared test vectors (protocol/vectors/*.yaml), checked here and by protocol/tests/test_vectors.py.
panohead_add_gtest(protocol_vectors_test SOURCES vectors/tests/vectors_test.cpp
                   LIBS panohead_can_protocol panohead_dds_types PkgConfig::YAMLCPP)
if(TARGET protocol_vectors_test)
  target_compile_definitions(protocol_vectors_test PRIVATE PANOHEAD_VECTORS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/vectors")
endif()
panohead_add_gtest(dds_server_test SOURCES dds/server/tests/server_test.cpp LIBS panohead_dds_server)
if(TARGET dds_server_test)
  target_compile_definitions(dds_server_test PRIVATE PANOHEAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
