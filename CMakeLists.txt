cmake_minimum_required(VERSION 3.25)
project(wq VERSION 0.1.0 DESCRIPTION "Dynamic load balancing of embarrassingly parallel work over MPI" LANGUAGES C CXX)

# The Fortran module (bindings/fortran) and its examples, if a Fortran compiler is found (gfortran).
option(WQ_WITH_FORTRAN "Build the Fortran module wq when a Fortran compiler is found" ON)
set(WQ_FORTRAN_ENABLED OFF)
if(WQ_WITH_FORTRAN)
  include(CheckLanguage)
  check_language(Fortran)
  if(CMAKE_Fortran_COMPILER)
    enable_language(Fortran)
    set(WQ_FORTRAN_ENABLED ON)
  else()
    message(STATUS "No Fortran compiler: the Fortran module wq and its examples are not built")
  endif()
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(WQ_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(WQ_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(WQ_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(WQ_BUILD_PATHTRACER "Build the path tracer" ${PROJECT_IS_TOP_LEVEL})
option(WQ_WERROR "Treat warnings as errors" OFF)
# Unity builds (CMake's UNITY_BUILD: the sources of a target compiled 8 to a file) for libwq and the
# path tracer's instruction-set variants (PT_ARCH_VARIANTS): each of their sources spends most of its
# compile time parsing the same headers (Boost.MPI, nlohmann/json), and the unity build takes 38 %
# off libwq's compile time and 48 % off a variant's (CPU-s, measured). The code compiled is the
# same. A source whose file-local names clash with another's in its batch can be left out with the
# source property SKIP_UNITY_BUILD_INCLUSION; -DWQ_UNITY_BUILD=OFF compiles every source alone (as
# scripts/lint's compile database does, and so each source's own #includes are still checked there).
option(WQ_UNITY_BUILD "Unity builds of libwq and the path tracer's instruction-set variants" ON)
# libFuzzer targets (fuzz/, scripts/fuzz): clang only; everything built is instrumented for them.
option(WQ_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang; instruments every target)" OFF)
include(${CMAKE_CURRENT_SOURCE_DIR}/python/WqPythonProbe.cmake)  # WQ_PYTHON_FOUND: pybind11 and mpi4py
option(WQ_BUILD_PYTHON "Build the Python module wq (default: ON if pybind11 and mpi4py are found)" ${WQ_PYTHON_FOUND})

# Warnings for our own targets only; never -ffast-math: the determinism contract forbids it.
# -Wno-restrict: GCC 12 reports false overlaps in std::string concatenation (GCC bug 105651).
add_library(wq_warnings INTERFACE)
target_compile_options(wq_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
                                             $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
                                             $<$<BOOL:${WQ_WERROR}>:-Werror>)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

# Before any target: the libraries the fuzz targets link must carry the fuzzer's coverage
# instrumentation and the sanitizers too, or bugs inside them go unseen.
if(WQ_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "WQ_BUILD_FUZZERS needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz does)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

include(WqSanitizers)  # WQ_SANITIZE, before any target
include(WqSimGrid)     # WQ_WITH_SIMGRID -> WQ_SIMGRID_ENABLED

if(WQ_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(libwq)
add_subdirectory(bindings)
if(WQ_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(WQ_BUILD_PATHTRACER)
  add_subdirectory(pathtracer)
endif()
if(WQ_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
add_subdirectory(tools/wq-farm)
if(WQ_SIMGRID_ENABLED)
  add_subdirectory(tools/wq_simulate)
endif()
if(WQ_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(WQ_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(WQ_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
