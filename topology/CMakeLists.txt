# Graphs, routing and the paper's processor configurations. No OpenCL, no renderer headers, so
# schedulers and routes are tested without a device.
add_library(fracvol_topology STATIC
  amp.cpp
  generators.cpp
  graph.cpp
  metrics.cpp
  routing.cpp
  table.cpp
)
target_compile_features(fracvol_topology PUBLIC cxx_std_20)
target_include_directories(fracvol_topology PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(fracvol_topology PRIVATE ${FRACVOL_WARNINGS})
# The AMP search is a tight loop of bit operations that -O0 (and more so -O0 under ASan) slows
# about 60-fold, turning a one-second test into minutes; it stays optimised in every build type.
# Later flags win, so this overrides a Debug build's -O0 for this one file.
set_source_files_properties(amp.cpp PROPERTIES COMPILE_OPTIONS -O2)
