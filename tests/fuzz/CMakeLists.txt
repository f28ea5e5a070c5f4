# libFuzzer targets (clang, -DFRACVOL_FUZZ=ON; see tests/fuzz/README.md). The
# whole build gets -fsanitize=fuzzer-no-link,address,undefined from the top
# CMakeLists; only these link libFuzzer's main.
foreach(target scene_file_fuzz scene_set_fuzz scene_render_fuzz)
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${FRACVOL_WARNINGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(scene_file_fuzz PRIVATE fracvol_scene)
target_link_libraries(scene_set_fuzz PRIVATE fracvol_scene)
target_link_libraries(scene_render_fuzz PRIVATE fracvol_job fracvol_scene)
