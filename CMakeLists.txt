cmake_minimum_required(VERSION 3.25)
project(fbpf VERSION 0.1.0 DESCRIPTION "Feature Based Potential Field flight-control daemon" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FBPF_BUILD_TESTS "Build the test suite" ON)
option(FBPF_BUILD_BENCH "Build the benchmarks" ON)
option(FBPF_WERROR "Treat warnings in fbpf's own code as errors" ON)
option(FBPF_FUZZ "Build the libFuzzer targets (clang)" OFF)
set(FBPF_SANITIZE "" CACHE STRING "Sanitizers to build with: '', 'address,undefined' or 'thread'")

find_program(FBPF_CCACHE ccache)
if(FBPF_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${FBPF_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${FBPF_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(FbpfHelpers)
include(FbpfDependencies)

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(daemon)
include(FbpfInstall)

if(FBPF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FBPF_BUILD_BENCH)
  add_subdirectory(bench)
endif()

fbpf_finish_test_targets()
