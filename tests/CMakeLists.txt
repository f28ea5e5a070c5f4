include(GoogleTest)

add_library(fracvol_test_support STATIC test_support.cpp)
target_include_directories(fracvol_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_test_support PUBLIC fracvol_render GTest::gtest)
target_compile_options(fracvol_test_support PRIVATE ${FRACVOL_WARNINGS})

# Tests that run OpenCL kernels carry the label "opencl": CI requires the
# device (they fail, never skip, without one).
function(fracvol_test name)
  cmake_parse_arguments(T "OPENCL" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${FRACVOL_WARNINGS})
  target_compile_definitions(${name} PRIVATE FRACVOL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             FRACVOL_BINARY="$<TARGET_FILE:fracvol>")
  set(labels cpu)
  if(T_OPENCL)
    set(labels opencl)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 60)
endfunction()

fracvol_test(image_io_test LIBS fracvol_image)
fracvol_test(scene_json_test LIBS fracvol_scene)
fracvol_test(embed_test LIBS fracvol_kernels)
fracvol_test(fractal_test OPENCL LIBS fracvol_test_support)
fracvol_test(raycast_test OPENCL LIBS fracvol_test_support)
fracvol_test(twin_test OPENCL LIBS fracvol_test_support)
fracvol_test(layout_test OPENCL LIBS fracvol_test_support)
fracvol_test(brick_test OPENCL LIBS fracvol_test_support)
fracvol_test(skipping_test OPENCL LIBS fracvol_test_support)
add_dependencies(skipping_test fracvol)
fracvol_test(cli_test OPENCL LIBS fracvol_test_support)
add_dependencies(cli_test fracvol)

add_subdirectory(topology)
