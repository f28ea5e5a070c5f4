# The runtime that drives the kernels. Libraries by layer, so tests link only
# what they exercise.
# Plain helpers every layer may use (no OpenCL, no image libraries).
add_library(fracvol_common STATIC common/atomic_file.cpp common/temp_file_registry.cpp)
target_include_directories(fracvol_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fracvol_common PRIVATE ${FRACVOL_WARNINGS})

add_subdirectory(image)
add_subdirectory(volume)
add_subdirectory(scene)
add_subdirectory(lod)

add_library(fracvol_cl STATIC cl/cl_error.cpp cl/device.cpp cl/host_backed_buffer.cpp cl/kernel_path.cpp cl/program.cpp
            cl/program_cache.cpp)
target_include_directories(fracvol_cl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_cl PUBLIC OpenCL::OpenCL fracvol_kernels)
target_compile_options(fracvol_cl PRIVATE ${FRACVOL_WARNINGS})

add_library(fracvol_render STATIC
  common/progress_bar.cpp
  render/backend.cpp
  render/frame_params.cpp
  render/brick_pool.cpp
  render/macro_grid.cpp
  render/tile_bricks.cpp
  render/opencl_backend.cpp
  render/opencl_bricks.cpp
  render/opencl_frame.cpp
  render/lod_device.cpp
  render/opencl_lod_device.cpp
  reference/reference_backend.cpp
  reference/reference_lod_device.cpp)
target_include_directories(fracvol_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_render PUBLIC fracvol_cl fracvol_kernels fracvol_image fracvol_scene
                      Imath::Imath nlohmann_json::nlohmann_json Threads::Threads)
# The twin compiles kernels/shared/*.h: same evaluation order as the device.
target_compile_options(fracvol_render PRIVATE ${FRACVOL_WARNINGS} ${FRACVOL_FP})
add_subdirectory(distrib)

# One render of a scene, on one node or many (host/distrib/cluster_render.h).
add_library(fracvol_job STATIC render/render_job.cpp distrib/cluster_render.cpp distrib/frame_plan.cpp)
target_include_directories(fracvol_job PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_job PUBLIC fracvol_render fracvol_distrib fracvol_volume_render)
target_compile_options(fracvol_job PRIVATE ${FRACVOL_WARNINGS})

if(FRACVOL_HAVE_MPI)
  add_subdirectory(mpi)
endif()
