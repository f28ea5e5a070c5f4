include(GoogleTest)

# The real scanner and simulation volumes the readers are tested on: ../shared/data beside the
# checkout (in CI too); read from there, never copied into the repository.
set(FRACVOL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "the shared data sets (../shared/data)")

add_library(fracvol_test_support STATIC test_support.cpp)
target_include_directories(fracvol_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_test_support PUBLIC fracvol_job GTest::gtest)
target_compile_options(fracvol_test_support PRIVATE ${FRACVOL_WARNINGS})

# Tests that run OpenCL kernels carry the label "opencl": CI requires the
# device (they fail, never skip, without one).
function(fracvol_test name)
  cmake_parse_arguments(T "OPENCL;MPI" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${FRACVOL_WARNINGS})
  target_compile_definitions(${name} PRIVATE FRACVOL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             FRACVOL_BINARY="$<TARGET_FILE:fracvol>"
                             FRACVOL_SHARED_DATA="${FRACVOL_SHARED_DATA}")
  set(labels cpu)
  if(T_OPENCL)
    set(labels opencl)
  endif()
  if(T_MPI)
    # under mpirun, with the device, on the native target only (the ISA matrix runs the label
    # opencl): they test the ranks, not the kernels
    set(labels mpi)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 60)
endfunction()

fracvol_test(image_io_test LIBS fracvol_image)
fracvol_test(scene_json_test LIBS fracvol_scene)
fracvol_test(embed_test LIBS fracvol_kernels)
fracvol_test(device_test LIBS fracvol_cl)
fracvol_test(kernel_path_test OPENCL LIBS fracvol_render)
fracvol_test(fractal_test OPENCL LIBS fracvol_test_support)
fracvol_test(raycast_test OPENCL LIBS fracvol_test_support)
fracvol_test(twin_test OPENCL LIBS fracvol_test_support)
fracvol_test(layout_test OPENCL LIBS fracvol_test_support)
fracvol_test(brick_test OPENCL LIBS fracvol_test_support)
fracvol_test(skipping_test OPENCL LIBS fracvol_test_support)
add_dependencies(skipping_test fracvol)
fracvol_test(cli_test OPENCL LIBS fracvol_test_support)
add_dependencies(cli_test fracvol)
fracvol_test(test_support_test LIBS fracvol_test_support)
fracvol_test(atomic_file_test LIBS fracvol_common)
fracvol_test(memory_fit_test LIBS fracvol_job)
fracvol_test(shading_test OPENCL LIBS fracvol_test_support)
fracvol_test(camera_test OPENCL LIBS fracvol_test_support)
fracvol_test(volume_kernels_test OPENCL LIBS fracvol_test_support)
fracvol_test(brick_source_test OPENCL LIBS fracvol_test_support)
fracvol_test(cluster_render_test OPENCL LIBS fracvol_test_support)
fracvol_test(distrib_test LIBS fracvol_distrib)
# Scientific volumes: the readers on the shared data sets and on small files the tests craft.
fracvol_test(volume_nrrd_test LIBS fracvol_volume)
fracvol_test(volume_itk_test LIBS fracvol_volume)
fracvol_test(volume_formats_test LIBS fracvol_volume)
fracvol_test(volume_render_test OPENCL LIBS fracvol_test_support)
fracvol_test(volume_scene_test LIBS fracvol_volume_render)
fracvol_test(volume_cli_test OPENCL LIBS fracvol_test_support nlohmann_json::nlohmann_json)
add_dependencies(volume_cli_test fracvol)
fracvol_test(volume_export_test OPENCL LIBS fracvol_test_support nlohmann_json::nlohmann_json)
add_dependencies(volume_export_test fracvol)
# Multi-resolution volumes: the brick store, camera paths and frame sequences (no device).
fracvol_test(brick_store_test LIBS fracvol_brick_store)
fracvol_test(camera_path_test LIBS fracvol_sequence)
fracvol_test(lod_test OPENCL LIBS fracvol_lod fracvol_test_support)
fracvol_test(lod_file_test OPENCL LIBS fracvol_lod fracvol_test_support)
fracvol_test(lod_cli_test OPENCL LIBS fracvol_test_support)
add_dependencies(lod_cli_test fracvol)
fracvol_test(topology_cli_test LIBS fracvol_topology nlohmann_json::nlohmann_json)
add_dependencies(topology_cli_test fracvol)
fracvol_test(simulate_cli_test OPENCL LIBS fracvol_test_support nlohmann_json::nlohmann_json)
add_dependencies(simulate_cli_test fracvol)
# The MPI ranks, under mpirun (label "mpi"); a build without MPI registers one test that says so
# (reported as skipped, never silently absent), and CI builds with -DFRACVOL_MPI=ON.
if(FRACVOL_HAVE_MPI)
  fracvol_test(mpi_render_test MPI LIBS fracvol_test_support nlohmann_json::nlohmann_json)
  add_dependencies(mpi_render_test fracvol)
  target_compile_definitions(mpi_render_test PRIVATE FRACVOL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
else()
  add_test(NAME mpi_render_test_not_built
           COMMAND sh -c "echo 'the MPI tests did not run: this build has no MPI (install libopenmpi-dev, -DFRACVOL_MPI=ON)'; exit 77")
  set_tests_properties(mpi_render_test_not_built PROPERTIES SKIP_RETURN_CODE 77 LABELS mpi)
endif()

add_subdirectory(topology)
