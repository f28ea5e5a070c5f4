# Build-time check of one kernel source for every CPU target of the ISA matrix
# and for a generic OpenCL device, so that a kernel that warns or fails on any
# of them fails `cmake --build`, not a user's first render on another machine.
#
#   cmake -DCLANG=<clang> -DNM=<nm> -DSOURCE=<file.cl> -DINCLUDE=<kernels dir> -DSTAMP=<file>
#         [-DVARIANTS=<opts|opts|...>] -P check_kernel.cmake
#
# Each x86-64 target (-march: the SSE2 baseline, AVX2, AVX-512) is compiled
# through code generation to an object with -Werror at -O0, where nothing is
# inlined unless the source forces it; the object must then define no function
# but the file's kernels and call nothing but OpenCL builtins (mangled _Z
# names) and memcpy/memset. That proves that no shared helper survives as a
# call passing vectors, whatever the optimiser does. spir64 stands for every
# non-x86 device (GPUs, ARM through PoCL): no x86 builtin may reach it.
# VARIANTS: '|'-separated sets of extra options, each checked on every target.
set(x86_targets x86-64 haswell skylake-avx512)
if(NOT DEFINED VARIANTS OR VARIANTS STREQUAL "")
  set(VARIANTS " ")
endif()
string(REPLACE "|" ";" variants "${VARIANTS}")
get_filename_component(name "${SOURCE}" NAME_WE)
set(object "${STAMP}.o")
# the file's kernels, and those of the .cl files it includes (volume.cl)
file(STRINGS "${SOURCE}" kernel_lines REGEX "__kernel void [a-zA-Z_0-9]+")
file(STRINGS "${SOURCE}" included REGEX "^#include \"[a-z_0-9]+\\.cl\"")
get_filename_component(source_dir "${SOURCE}" DIRECTORY)
foreach(line IN LISTS included)
  string(REGEX REPLACE "^#include \"([a-z_0-9]+\\.cl)\".*" "\\1" file "${line}")
  file(STRINGS "${source_dir}/${file}" more REGEX "__kernel void [a-zA-Z_0-9]+")
  list(APPEND kernel_lines ${more})
endforeach()
set(kernels "")
foreach(line IN LISTS kernel_lines)
  string(REGEX REPLACE ".*__kernel void ([a-zA-Z_0-9]+).*" "\\1" k "${line}")
  list(APPEND kernels "${k}")
endforeach()

set(common -x cl -cl-std=CL1.2 -Xclang -finclude-default-header -Werror -I${INCLUDE})
foreach(variant IN LISTS variants)
  separate_arguments(extra UNIX_COMMAND "${variant}")
  foreach(target IN LISTS x86_targets spir64)
    if(target STREQUAL "spir64")
      set(cmd ${CLANG} ${common} -target spir64-unknown-unknown -O0 -emit-llvm -c ${extra} -o ${object} ${SOURCE})
    else()
      set(cmd ${CLANG} ${common} -target x86_64-unknown-linux-gnu -march=${target} -O0 -c ${extra} -o ${object}
              ${SOURCE})
    endif()
    execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(NOT rc EQUAL 0 OR NOT err STREQUAL "")
      message(FATAL_ERROR "kernel ${name}.cl for target ${target} (options '${variant}') does not compile "
                          "cleanly:\n${err}${out}")
    endif()
    if(target STREQUAL "spir64")
      continue()
    endif()
    execute_process(COMMAND ${NM} ${object} RESULT_VARIABLE rc OUTPUT_VARIABLE symbols ERROR_VARIABLE err)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "${NM} ${object} failed: ${err}")
    endif()
    string(REPLACE "\n" ";" symbols "${symbols}")
    foreach(line IN LISTS symbols)
      if(line MATCHES "^[0-9a-f]* *[Tt] (.+)$")
        list(FIND kernels "${CMAKE_MATCH_1}" found)
        if(found EQUAL -1)
          message(FATAL_ERROR "kernel ${name}.cl for target ${target} (options '${variant}'): function "
                              "${CMAKE_MATCH_1} is left out of line; shared helpers must be FV_INLINE, so that "
                              "no call passes vectors by value")
        endif()
      elseif(line MATCHES "^ *U (.+)$")
        set(callee "${CMAKE_MATCH_1}")
        if(NOT callee MATCHES "^_Z" AND NOT callee MATCHES "^(memcpy|memset|memmove)$")
          message(FATAL_ERROR "kernel ${name}.cl for target ${target} (options '${variant}'): calls ${callee}, "
                              "which is neither a kernel nor an OpenCL builtin; shared helpers must be FV_INLINE")
        endif()
      endif()
    endforeach()
  endforeach()
endforeach()
file(REMOVE "${object}")
file(TOUCH "${STAMP}")
