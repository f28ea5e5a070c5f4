# libFuzzer targets (clang, -DFRACVOL_FUZZ=ON; see tests/fuzz/README.md). The
# whole build gets -fsanitize=fuzzer-no-link,address,undefined from the top
# CMakeLists; only these link libFuzzer's main.
foreach(target scene_file_fuzz scene_set_fuzz scene_render_fuzz nrrd_fuzz tiff_fuzz slc_fuzz den_fuzz nifti_fuzz metaimage_fuzz vtk_fuzz)
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${FRACVOL_WARNINGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(scene_file_fuzz PRIVATE fracvol_scene)
target_link_libraries(scene_set_fuzz PRIVATE fracvol_scene)
target_link_libraries(scene_render_fuzz PRIVATE fracvol_job fracvol_scene)
target_link_libraries(nrrd_fuzz PRIVATE fracvol_volume)
target_link_libraries(tiff_fuzz PRIVATE fracvol_volume)
target_link_libraries(slc_fuzz PRIVATE fracvol_volume)
target_link_libraries(den_fuzz PRIVATE fracvol_volume)
target_link_libraries(nifti_fuzz PRIVATE fracvol_volume)
target_link_libraries(metaimage_fuzz PRIVATE fracvol_volume)
target_link_libraries(vtk_fuzz PRIVATE fracvol_volume)
