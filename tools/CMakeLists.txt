# Thin command-line front ends.
add_executable(fracvol main.cpp render_command.cpp scene_command.cpp devices_command.cpp topology_command.cpp
  simulate_command.cpp cluster_options.cpp scene_options.cpp info_command.cpp export_command.cpp lod_render.cpp)
target_include_directories(fracvol PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol PRIVATE fracvol_job fracvol_lod fracvol_topology CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(fracvol PRIVATE ${FRACVOL_WARNINGS})
if(FRACVOL_HAVE_MPI)
  target_sources(fracvol PRIVATE mpi_render.cpp)
  target_link_libraries(fracvol PRIVATE fracvol_mpi)
else()
  target_sources(fracvol PRIVATE mpi_render_unavailable.cpp)
endif()
