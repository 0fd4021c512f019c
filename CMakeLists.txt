cmake_minimum_required(VERSION 3.22)
project(dpslam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DPSLAM_WERROR "Treat compiler warnings as errors" OFF)
option(DPSLAM_BUILD_TESTS "Build the test suite" ON)
option(DPSLAM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
set(DPSLAM_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. address,undefined (empty: none); see .ci/run")
option(DPSLAM_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
# mimalloc (Debian's libmimalloc-dev) replaces the C library's malloc in the dpslam program: on
# a 1,000-particle sonar run the resident size then follows the heap in use instead of growing
# with the holes glibc's heap keeps (docs/robustness.md, "How it is tested"). The sanitizers bring
# their own allocator, so it is off with them.
option(DPSLAM_MIMALLOC "Link the dpslam program with mimalloc" ON)

# Warnings are attached per target through this interface library (no global flags).
add_library(dpslam_warnings INTERFACE)
target_compile_options(dpslam_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                 -Wnon-virtual-dtor -Wconversion-null)
if(DPSLAM_WERROR)
  target_compile_options(dpslam_warnings INTERFACE -Werror)
endif()

if(DPSLAM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DPSLAM_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation for libFuzzer in every library; the fuzz programs link its main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(DPSLAM_SANITIZE)
  # Every report is fatal (no recovery), and stacks are readable.
  add_compile_options(-fsanitize=${DPSLAM_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${DPSLAM_SANITIZE})
  if(DPSLAM_SANITIZE MATCHES "undefined")
    # Not in GCC's "undefined" group: a double out of the range of float/int is UB.
    add_compile_options(-fsanitize=float-cast-overflow)
    add_link_options(-fsanitize=float-cast-overflow)
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC's sanitizer instrumentation defeats its flow analysis: -Wmaybe-uninitialized then
    # fires inside libstdc++ (<regex>, std::function), see GCC's -fsanitize=address docs.
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(mrpt-obs REQUIRED)
find_package(mrpt-maps REQUIRED)
find_package(mrpt-bayes REQUIRED)
find_package(mrpt-slam REQUIRED)
find_package(mrpt-config REQUIRED)
find_package(mrpt-io REQUIRED)
find_package(mrpt-poses REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs plot)
find_package(octomap REQUIRED)
set(DPSLAM_USE_MIMALLOC OFF)
if(DPSLAM_MIMALLOC AND NOT DPSLAM_SANITIZE)
  find_package(mimalloc 2.0 REQUIRED)
  set(DPSLAM_USE_MIMALLOC ON)
endif()

add_subdirectory(dpmap)
add_subdirectory(models)
add_subdirectory(app)

if(DPSLAM_BUILD_TESTS OR DPSLAM_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(DPSLAM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DPSLAM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests/bench)
endif()
