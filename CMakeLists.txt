cmake_minimum_required(VERSION 3.25)
project(host3r VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(HOST3R_BUILD_TESTS "Build the test suite" ON)
option(HOST3R_BUILD_BENCH "Build the benchmarks" ON)
option(HOST3R_UNIT_TESTS_ONLY "Build only the libraries and unit tests (sanitizer preset)" OFF)
option(HOST3R_NATIVE "Compile for this machine's CPU (-march=native)" ON)
option(HOST3R_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; preset fuzz)" OFF)

# ccache (in scripts/deps) makes rebuilds of unchanged sources cheap, also across clean clones.
find_program(HOST3R_CCACHE ccache)
if(HOST3R_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${HOST3R_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${HOST3R_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(host3r_helpers)
include(host3r_dependencies)
include(host3r_layers)

if(HOST3R_BUILD_TESTS)
  enable_testing()
endif()

# Modules in dependency order; links point downward only.
set(HOST3R_MODULES core render datagen nn infer train recon eval cli python bench)
foreach(module IN LISTS HOST3R_MODULES)
  if(module STREQUAL "bench" AND NOT HOST3R_BUILD_BENCH)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(HOST3R_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()

# Fails the configure step when a library links or includes upward (cmake/host3r_layers.cmake).
host3r_check_layers()
if(HOST3R_BUILD_TESTS)
  add_test(NAME layers_check COMMAND ${CMAKE_COMMAND} -DWORK_DIR=${CMAKE_BINARY_DIR}
           -P ${PROJECT_SOURCE_DIR}/cmake/host3r_layers_test.cmake)
  set_tests_properties(layers_check PROPERTIES LABELS "unit")
endif()
