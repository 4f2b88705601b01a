# Renderer native core (issue #7): a shared library with a plain C ABI, loaded by
# hil/render/native.py through ctypes from ${PANOHEAD_BUILD_DIR}/hil/render/native/.
add_library(panohead_render SHARED render_core.cpp)
target_include_directories(panohead_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(panohead_render PRIVATE Threads::Threads)
# The per-ray loop is the whole cost of a frame: optimise it even in RelWithDebInfo builds.
target_compile_options(panohead_render PRIVATE -O3 -fno-math-errno)
set_target_properties(panohead_render PROPERTIES CXX_VISIBILITY_PRESET hidden C_VISIBILITY_PRESET hidden)
panohead_warnings(panohead_render)
