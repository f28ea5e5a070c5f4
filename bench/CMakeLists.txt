# Google Benchmark programs (see bench/README.md). Each reports items per
# second and the device it ran on.
# Linked with fracvol_render unless LIBS names the libraries.
function(fracvol_bench name)
  cmake_parse_arguments(B "" "" "LIBS" ${ARGN})
  if(NOT B_LIBS)
    set(B_LIBS fracvol_job)
  endif()
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark)
  target_compile_options(${name} PRIVATE ${FRACVOL_WARNINGS})
endfunction()

fracvol_bench(fractal_bench)
fracvol_bench(raycast_bench)
fracvol_bench(brick_bench)
# The AMP search: CPU only, no OpenCL (issue 13: the speed goal that left the unit tests).
fracvol_bench(amp_bench LIBS fracvol_topology)

# The multi-resolution zoom (docs/lod.md): frame by frame, on demand against resident.
add_executable(lod_zoom lod_zoom.cpp)
target_include_directories(lod_zoom PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lod_zoom PRIVATE fracvol_lod)
target_compile_options(lod_zoom PRIVATE ${FRACVOL_WARNINGS})

# Two kernel builds side by side, frames interleaved (not a Google Benchmark).
add_executable(raycast_ab raycast_ab.cpp)
target_include_directories(raycast_ab PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(raycast_ab PRIVATE fracvol_job)
target_compile_options(raycast_ab PRIVATE ${FRACVOL_WARNINGS})

# --- issue 4: empty-space skipping (bench/skipping_bench.cpp) ---------------
# Uses the synthetic volumes of tests/test_support (sparse spheres, dense).
if(TARGET fracvol_test_support)
  add_executable(skipping_bench skipping_bench.cpp)
  target_include_directories(skipping_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(skipping_bench PRIVATE fracvol_render fracvol_test_support benchmark::benchmark)
  target_compile_options(skipping_bench PRIVATE ${FRACVOL_WARNINGS})
endif()
