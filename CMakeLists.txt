# sluice: CFD-DEM (Euler-Lagrange) solver for liquid-solid flows with hard-sphere collisions.
cmake_minimum_required(VERSION 3.25)
project(sluice VERSION 0.1.0 LANGUAGES C CXX)   # C is needed by find_package(HDF5)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SLUICE_NATIVE "Compile with -march=native (needed for wide xsimd batches)" ON)
option(SLUICE_BUILD_TESTS "Build the doctest suites" ON)
option(SLUICE_BUILD_PERF "Build the benchmarks in perf/" ON)
option(SLUICE_TSAN "Build with ThreadSanitizer" OFF)
option(SLUICE_WERROR "Treat compiler warnings as errors (the test command sets it)" OFF)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(xsimd REQUIRED)
# Debian 12's xsimd 8.1 exports a link to xtl, which is not packaged and not needed.
set_property(TARGET xsimd PROPERTY INTERFACE_LINK_LIBRARIES "")
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 QUIET)
find_package(fmt REQUIRED)
# CHOLMOD (SuiteSparse) for the sparse direct pressure solve; Debian's package has no CMake config.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
add_library(sluice_cholmod INTERFACE)
target_include_directories(sluice_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(sluice_cholmod INTERFACE ${CHOLMOD_LIBRARY})

add_compile_options(-Wall -Wextra -Wpedantic)
if(SLUICE_WERROR)
  add_compile_options(-Werror)
endif()
# No fused multiply-add contraction: GCC would otherwise fuse a*b + c differently depending on where a
# function is inlined, and the collision engine, its serial reference and 1-vs-N-thread runs must
# agree bit for bit. Explicit fma() calls remain available where a kernel wants them.
add_compile_options(-ffp-contract=off)
if(SLUICE_NATIVE)
  add_compile_options(-march=native)
  # GCC 12 reports its own AVX-512 intrinsics (the `__Y = __Y` idiom of avx512fintrin.h, inlined into
  # Eigen's and xsimd's reductions) as (maybe-)uninitialized: GCC bug 105593, fixed in GCC 13.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()
if(SLUICE_TSAN)
  add_compile_options(-fsanitize=thread -g)
  add_link_options(-fsanitize=thread)
endif()

# kernels/: header-only and pure. Links only xsimd, so it cannot reach solver/ code.
add_library(sluice_kernels INTERFACE)
target_include_directories(sluice_kernels INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sluice_kernels INTERFACE xsimd)

add_subdirectory(solver)

if(SLUICE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SLUICE_BUILD_PERF)
  add_subdirectory(perf)
endif()
