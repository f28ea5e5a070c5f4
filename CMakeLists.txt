cmake_minimum_required(VERSION 3.20)
project(fracvol VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FRACVOL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FRACVOL_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(FRACVOL_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)

# Our code: warnings as errors; FP contraction off so the C++ twin and the
# OpenCL kernels evaluate the shared math in the same order.
# -Wno-restrict: GCC 12 reports false positives on std::string concatenation (GCC bug 105651).
set(FRACVOL_WARNINGS -Wall -Wextra -Wpedantic -Werror -Wno-unused-parameter -Wno-restrict)
set(FRACVOL_FP -ffp-contract=off)
if(FRACVOL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(OpenCL REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(Imath CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_subdirectory(topology)
add_subdirectory(kernels)
add_subdirectory(host)
add_subdirectory(tools)

if(FRACVOL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(FRACVOL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
