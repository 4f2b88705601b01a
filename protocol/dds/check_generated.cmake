# cmake -DFILES=a|b -P check_generated.cmake: fails the build when a generator "succeeded"
# without writing its outputs (idlc -l py exits 0 when its Python plugin is missing).
string(REPLACE "|" ";" _files "${FILES}")
foreach(f IN LISTS _files)
  if(NOT EXISTS "${f}")
    message(FATAL_ERROR "code generation produced no ${f} (is the cyclonedds Python package installed in the venv?)")
  endif()
endforeach()
