# Device code only. Each .cl file becomes a C++ string in fracvol_kernels, with
# the shared headers inlined, so the binary runs from any directory.
set(FRACVOL_KERNEL_SOURCES fractal gradient raycast layout_probe macro_grid brick)
file(GLOB FRACVOL_SHARED_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shared/*.h)

set(generated)
foreach(name IN LISTS FRACVOL_KERNEL_SOURCES)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${name}_cl.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/${name}.cl
            -DROOT=${CMAKE_CURRENT_SOURCE_DIR} -DOUTPUT=${out} -DSYMBOL=k${name}Source
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernel.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cl ${FRACVOL_SHARED_HEADERS}
            ${PROJECT_SOURCE_DIR}/cmake/embed_kernel.cmake
    COMMENT "Embedding kernel ${name}.cl"
    VERBATIM)
  list(APPEND generated ${out})
endforeach()

add_library(fracvol_kernels STATIC ${generated} sources.h)
target_include_directories(fracvol_kernels PUBLIC ${PROJECT_SOURCE_DIR})

# Optional compile-time check of every kernel with clang's OpenCL front end, so
# a kernel typo fails the build instead of a user's first render: once as a
# device without AVX-512 compiles it (the portable gathers and lane tests),
# once with the AVX-512 branches that PoCL takes on this project's machines.
find_program(FRACVOL_CLANG NAMES clang-14 clang)
if(FRACVOL_CLANG)
  foreach(name IN LISTS FRACVOL_KERNEL_SOURCES)
    set(stamp ${CMAKE_CURRENT_BINARY_DIR}/${name}.checked)
    add_custom_command(
      OUTPUT ${stamp}
      COMMAND ${FRACVOL_CLANG} -x cl -cl-std=CL1.2 -Xclang -finclude-default-header -fsyntax-only
              -Werror -I${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cl
      COMMAND ${FRACVOL_CLANG} -x cl -cl-std=CL1.2 -Xclang -finclude-default-header -fsyntax-only
              -Werror -target x86_64-unknown-linux-gnu -mavx512f -mavx512dq -I${CMAKE_CURRENT_SOURCE_DIR}
              ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cl
      COMMAND ${CMAKE_COMMAND} -E touch ${stamp}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cl ${FRACVOL_SHARED_HEADERS}
      COMMENT "Checking kernel ${name}.cl with clang"
      VERBATIM)
    list(APPEND stamps ${stamp})
  endforeach()
  add_custom_target(fracvol_kernel_check ALL DEPENDS ${stamps})
  add_dependencies(fracvol_kernels fracvol_kernel_check)
endif()
