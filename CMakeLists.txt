cmake_minimum_required(VERSION 3.25)
project(spmtrack VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# ccache, when installed, shares compiled objects between build trees and clones (base_dir makes
# the paths below the source tree relative, so a fresh clone elsewhere hits the same cache).
find_program(SPM_CCACHE ccache)
if(SPM_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1 ${SPM_CCACHE})
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SPM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SPM_SANITIZE)
  # UBSan findings fail the test (no recovery), as ASan's do.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()
# libFuzzer targets (tests/fuzz, `make fuzz`): clang only; every library is instrumented for
# coverage and checked by ASan + UBSan, the fuzz executables link the libFuzzer driver.
option(SPM_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(SPM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPM_FUZZ=ON needs clang++ (-DCMAKE_CXX_COMPILER=clang++), found ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# Opt-in: code for this machine's instruction set (AVX2, FMA, ...): not portable, off by default;
# for benchmarks side by side with the portable build (a separate build tree, e.g. build-native).
option(SPM_NATIVE "Build with -march=native (not portable)" OFF)
if(SPM_NATIVE)
  add_compile_options(-march=native)
endif()
add_compile_options(-Wall -Wextra -Wno-deprecated-declarations)

include(cmake/Dependencies.cmake)
include(cmake/Version.cmake)

add_subdirectory(libsim)
add_subdirectory(libident)
add_subdirectory(libdesign)
add_subdirectory(libplants)
add_subdirectory(pipelines)

enable_testing()
add_subdirectory(tests)
