# The nodes as MPI ranks (docs/mpi.md): built when MPI is found (FRACVOL_MPI).
add_library(fracvol_mpi STATIC mpi_session.cpp rank_link.cpp rank_render.cpp rank_report.cpp)
target_include_directories(fracvol_mpi PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_mpi PUBLIC fracvol_job MPI::MPI_CXX nlohmann_json::nlohmann_json)
target_compile_options(fracvol_mpi PRIVATE ${FRACVOL_WARNINGS})
