# Device code only. Each .cl file becomes a C++ string in fracvol_kernels, with
# the shared headers inlined, so the binary runs from any directory.
# volume.cl includes fractal, gradient, brick, macro_grid and kernel_path.cl
set(FRACVOL_KERNEL_SOURCES volume raycast layout_probe kernel_path lod)
file(GLOB FRACVOL_SHARED_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shared/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cl)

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

# Compile-time check of every kernel for each target of the ISA matrix (x86-64
# SSE2, AVX2, AVX-512) through code generation, and for a generic device
# (spir64), with warnings as errors: see cmake/check_kernel.cmake. Optional
# only where clang is missing; tools/packages.txt installs it.
find_program(FRACVOL_CLANG NAMES clang-14 clang)
find_program(FRACVOL_NM NAMES nm llvm-nm)
# the option sets each kernel is built with at run time, and its A/B knobs
set(FRACVOL_KERNEL_VARIANTS_volume "-DFV_LANES=16 -DFV_LATTICE_PAIRS=1|-DFV_LANES=8|-DFV_PORTABLE")
set(FRACVOL_KERNEL_VARIANTS_lod " |-DFV_PORTABLE")
set(FRACVOL_KERNEL_VARIANTS_raycast
    " |-DFV_MARCH=1|-DFV_MARCH=2|-DFV_MARCH=3|-DFV_MARCH=4|-DFV_PORTABLE -DFV_MARCH=1|-DFV_NO_SUB_CELLS -DFV_MARCH=1")
if(FRACVOL_CLANG AND FRACVOL_NM)
  foreach(name IN LISTS FRACVOL_KERNEL_SOURCES)
    set(stamp ${CMAKE_CURRENT_BINARY_DIR}/${name}.checked)
    add_custom_command(
      OUTPUT ${stamp}
      COMMAND ${CMAKE_COMMAND} -DCLANG=${FRACVOL_CLANG} -DNM=${FRACVOL_NM}
              -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/${name}.cl -DINCLUDE=${CMAKE_CURRENT_SOURCE_DIR}
              -DSTAMP=${stamp} "-DVARIANTS=${FRACVOL_KERNEL_VARIANTS_${name}}"
              -P ${PROJECT_SOURCE_DIR}/cmake/check_kernel.cmake
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cl ${FRACVOL_SHARED_HEADERS}
              ${PROJECT_SOURCE_DIR}/cmake/check_kernel.cmake
      COMMENT "Checking kernel ${name}.cl for x86-64, haswell, skylake-avx512 and spir64"
      VERBATIM)
    list(APPEND stamps ${stamp})
  endforeach()
  add_custom_target(fracvol_kernel_check ALL DEPENDS ${stamps})
  add_dependencies(fracvol_kernels fracvol_kernel_check)
else()
  message(WARNING "clang or nm not found: the kernels are not checked at build time")
endif()
