# Scientific volumes from files: the readers (one file per format) and the dispatch, with no
# OpenCL. ITK's headers are included as system headers (their warnings are not ours).
add_library(fracvol_volume STATIC
  volume.cpp
  file_bytes.cpp
  read_volume.cpp
  raw_reader.cpp
  nrrd_reader.cpp
  itk_reader.cpp
  itk_support.cpp
  nifti_reader.cpp
  dicom_reader.cpp
  tiff_reader.cpp
  slc_reader.cpp
  den_reader.cpp
  volume_stats.cpp
  presets.cpp
  volume_writers.cpp)
target_include_directories(fracvol_volume PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(fracvol_volume SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(fracvol_volume PUBLIC fracvol_common nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB TIFF::TIFF ${ITK_LIBRARIES}
                      gdcmMSFF)  # GDCM itself for DICOM (ITK's find_package imports it; system headers)
target_compile_options(fracvol_volume PRIVATE ${FRACVOL_WARNINGS})

# A file's volume rendered: its bricks for the nodes (through the backends' interface) and its scene.
add_library(fracvol_volume_render STATIC file_brick_source.cpp volume_scene.cpp fractal_slabs.cpp)
target_include_directories(fracvol_volume_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_volume_render PUBLIC fracvol_volume fracvol_render)
# the twin's shared code (kernels/shared) compiled as the backends compile it
target_compile_options(fracvol_volume_render PRIVATE ${FRACVOL_WARNINGS} ${FRACVOL_FP})
