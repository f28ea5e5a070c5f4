# Google Benchmark programs; see bench/README.md.

# --- issue 4: empty-space skipping (bench/skipping_bench.cpp) ---------------
# Uses the synthetic volumes of tests/test_support (sparse spheres, dense).
if(TARGET fracvol_test_support)
  add_executable(skipping_bench skipping_bench.cpp)
  target_include_directories(skipping_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(skipping_bench PRIVATE fracvol_render fracvol_test_support benchmark::benchmark)
  target_compile_options(skipping_bench PRIVATE ${FRACVOL_WARNINGS})
endif()
