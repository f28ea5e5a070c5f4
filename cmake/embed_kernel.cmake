# Embeds one OpenCL C source in the binary.
#
#   cmake -DINPUT=<file.cl> -DROOT=<kernels dir> -DOUTPUT=<file.cpp> -DSYMBOL=<name> -P embed_kernel.cmake
#
# Local includes (#include "shared/x.h") are inlined once each, with #line
# markers so that build errors point at the real file and line; the text is
# then written as one C++ raw string. Content is handled as a single string,
# never as a CMake list, because OpenCL C is full of semicolons.

set(_fv_inlined "")

function(_fv_line_of content position out_var)
  string(SUBSTRING "${content}" 0 ${position} _before)
  string(REGEX MATCHALL "\n" _newlines "${_before}")
  list(LENGTH _newlines _count)
  math(EXPR _line "${_count} + 1")
  set(${out_var} ${_line} PARENT_SCOPE)
endfunction()

function(_fv_inline path display out_var)
  file(READ "${path}" content)
  # lines are counted in the file as written, not in the text with the
  # earlier includes already inlined
  set(original "${content}")
  get_filename_component(dir "${path}" DIRECTORY)
  string(REGEX MATCHALL "#include \"[^\"]+\"" includes "${content}")
  foreach(directive IN LISTS includes)
    string(REGEX REPLACE "#include \"([^\"]+)\"" "\\1" name "${directive}")
    if(EXISTS "${dir}/${name}")
      set(target "${dir}/${name}")
    else()
      set(target "${ROOT}/${name}")
    endif()
    if(NOT EXISTS "${target}")
      message(FATAL_ERROR "${display}: cannot find included file '${name}'")
    endif()
    get_filename_component(target "${target}" REALPATH)
    file(RELATIVE_PATH target_display "${ROOT}" "${target}")
    string(FIND "${original}" "${directive}" position)
    _fv_line_of("${original}" ${position} line)
    math(EXPR next_line "${line} + 1")
    list(FIND _fv_inlined "${target}" seen)
    if(seen EQUAL -1)
      list(APPEND _fv_inlined "${target}")
      set(_fv_inlined "${_fv_inlined}" PARENT_SCOPE)
      _fv_inline("${target}" "${target_display}" body)
      set(_fv_inlined "${_fv_inlined}" PARENT_SCOPE)
      set(replacement "#line 1 \"${target_display}\"\n${body}\n#line ${next_line} \"${display}\"")
    else()
      set(replacement "#line ${next_line} \"${display}\"")
    endif()
    string(REPLACE "${directive}" "${replacement}" content "${content}")
  endforeach()
  set(${out_var} "${content}" PARENT_SCOPE)
endfunction()

get_filename_component(_input "${INPUT}" REALPATH)
file(RELATIVE_PATH _display "${ROOT}" "${_input}")
_fv_inline("${_input}" "${_display}" source)
string(FIND "${source}" ")fvcl\"" _clash)
if(NOT _clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter )fvcl\"")
endif()
file(WRITE "${OUTPUT}.tmp"
  "// Generated from ${_display} by cmake/embed_kernel.cmake. Do not edit.\n"
  "namespace fracvol::kernels {\n"
  "extern const char* const ${SYMBOL};\n"
  "const char* const ${SYMBOL} = R\"fvcl(#line 1 \"${_display}\"\n${source})fvcl\";\n"
  "}\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
