# Google Benchmark programs (see bench/README.md). Each reports items per
# second and the device it ran on.
function(fracvol_bench name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE fracvol_render benchmark::benchmark)
  target_compile_options(${name} PRIVATE ${FRACVOL_WARNINGS})
endfunction()

fracvol_bench(fractal_bench)
fracvol_bench(raycast_bench)
