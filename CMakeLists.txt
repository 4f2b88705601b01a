cmake_minimum_required(VERSION 3.25)
project(panohead VERSION 0.1.0 DESCRIPTION "Catadioptric stereo humanoid head: vision and neck control" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(PANOHEAD_WERROR "Treat warnings in project code as errors" ON)
option(PANOHEAD_BUILD_TESTS "Build unit tests" ON)
set(PANOHEAD_SANITIZE "" CACHE STRING "Sanitizers: '', 'address,undefined' or 'thread'")

if(PANOHEAD_SANITIZE)
  add_compile_options(-fsanitize=${PANOHEAD_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${PANOHEAD_SANITIZE})
endif()

# Warnings apply to project targets only (third-party headers are SYSTEM includes).
function(panohead_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual
    -Wcast-align -Wformat=2 -Wimplicit-fallthrough -Wmissing-declarations
    $<$<BOOL:${PANOHEAD_WERROR}>:-Werror>)
endfunction()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAMLCPP REQUIRED IMPORTED_TARGET yaml-cpp)

if(PANOHEAD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# panohead_add_gtest(NAME SOURCES a.cpp ... LIBS lib ...): one gtest binary, tests discovered by ctest.
function(panohead_add_gtest name)
  if(NOT PANOHEAD_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  panohead_warnings(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

configure_file(cmake/version.hpp.in ${CMAKE_BINARY_DIR}/generated/panohead/version.hpp @ONLY)

add_subdirectory(protocol)
add_subdirectory(sim_motor)
add_subdirectory(neck_controller)
add_subdirectory(vision_pc)
add_subdirectory(bench)
# The renderer's native core (issue #7) lives with its Python API in hil/render.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hil/render/native/CMakeLists.txt)
  add_subdirectory(hil/render/native)
endif()
