#pragma once
// ITK 5.2's headers as host/volume/itk_reader.cpp uses them. Debian's ITK accepts only the compiler
// it was built with (GCC: itk_compiler_detection.h stops on any other), so for clang, which the
// libFuzzer targets need (tests/fuzz), the headers are read as if by GCC 12: the standard headers
// first, as themselves, then ITK's with clang's identity hidden. Nothing else changes, and the
// libraries are the same GCC-built ones either way.
#include <algorithm>
#include <array>
#include <atomic>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <fstream>
#include <iostream>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include <wchar.h>

#if defined(__clang__)
#define FRACVOL_ITK_AS_GCC 1
#pragma clang diagnostic push
#pragma clang diagnostic ignored "-Wbuiltin-macro-redefined"
#pragma push_macro("__clang__")
#pragma push_macro("__GNUC__")
#pragma push_macro("__GNUC_MINOR__")
#undef __clang__
#undef __GNUC__
#undef __GNUC_MINOR__
#define __GNUC__ 12
#define __GNUC_MINOR__ 2
#endif

#include <itkMacro.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkVTKImageIO.h>
#include <metaImage.h>

#ifdef FRACVOL_ITK_AS_GCC
#pragma pop_macro("__GNUC_MINOR__")
#pragma pop_macro("__GNUC__")
#pragma pop_macro("__clang__")
#pragma clang diagnostic pop
#undef FRACVOL_ITK_AS_GCC
#endif
