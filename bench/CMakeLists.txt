# Benchmarks: one folder each (bench/<name>/CMakeLists.txt), each printing JSON with median, p99,
# max and a baseline measured in the same run. They are built but never run by ctest.
file(GLOB _bench_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir IN LISTS _bench_dirs)
  if(IS_DIRECTORY ${_dir} AND EXISTS ${_dir}/CMakeLists.txt)
    add_subdirectory(${_dir})
  endif()
endforeach()
