# skirt: portable OpenCL library for SkiRT clothed-avatar learning. Top-level build.
cmake_minimum_required(VERSION 3.18)
project(skirt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_C_STANDARD 99)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_C_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SKIRT_BUILD_TESTS "Build the test suite" ON)
option(SKIRT_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(SKIRT_BUILD_EXAMPLES "Build the CLI and the examples" ON)
# Sanitizer and fuzzing builds (clang; scripts/test_sanitize.sh and scripts/fuzz.sh make build-san).
option(SKIRT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer (clang)" OFF)
option(SKIRT_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz (needs SKIRT_SANITIZE and clang)" OFF)
if(SKIRT_SANITIZE)
  # -O1 -g come after the build type's flags, so they win; every target (library, tests, C tests) gets them.
  set(SKIRT_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1 -g)
  add_compile_options(${SKIRT_SAN_FLAGS})
  add_link_options(-fsanitize=address,undefined)
endif()
if(SKIRT_BUILD_FUZZ AND NOT (SKIRT_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "Clang"))
  message(FATAL_ERROR "SKIRT_BUILD_FUZZ needs SKIRT_SANITIZE=ON and clang (CXX=clang++-14)")
endif()

# Host code does not fuse a*b+c into FMA: gcc (-ffp-contract=fast) and clang (=on) contract differently,
# which changes RNG-driven results (initial weights, samples) between compilers. Baseline x86-64 has no
# FMA, so only targets that have it (aarch64, or -march/-mfma flags) need the switch.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND
   (NOT CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64|i.86" OR CMAKE_CXX_FLAGS MATCHES "-march|-mfma"))
  add_compile_options(-ffp-contract=off)
endif()

set(CL_TARGET_OPENCL_VERSION 120)
find_package(OpenCL REQUIRED)
find_package(CLBlast REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP)
# flann.pc / flann-config pull in hdf5; the kd-tree is header-only, so use its headers plus lz4.
find_path(FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)

add_subdirectory(lib)
if(SKIRT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(SKIRT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SKIRT_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(SKIRT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
