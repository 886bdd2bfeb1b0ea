cmake_minimum_required(VERSION 3.25)
project(wetsep VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(WETSEP_WERROR "Treat warnings as errors" OFF)
option(WETSEP_NATIVE "Optimise for the build machine (-march=native)" ON)
option(WETSEP_BUILD_TESTS "Build the GoogleTest suites" ON)

add_compile_options(-Wall -Wextra)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # gcc 12 reports -Wrestrict falsely on std::string operator+ at -O2/-O3 (GCC bug 105329).
  add_compile_options(-Wno-restrict)
endif()
if(WETSEP_WERROR)
  add_compile_options(-Werror)
endif()
if(WETSEP_NATIVE AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-march=native)
endif()
# sqrt() need not set errno: lets the compiler drop the branch around every square root.
# Floating-point exceptions are never trapped (no fenv use): a square root or division may be
# computed in every lane of a vector and the result selected (the DEM contact batch). Neither
# option changes a computed value.
add_compile_options(-fno-math-errno -fno-trapping-math)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)  # Open MPI 4.1: runs across processes (parallel/)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
find_package(CGAL REQUIRED)
find_package(OpenCASCADE REQUIRED)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOXMLParser IOCore)

# Where the shared reference data lives (tests read it from there; see tests/README.md).
set(WETSEP_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Shared reference data directory")

add_subdirectory(lib/wetsep)
add_subdirectory(tools)
if(WETSEP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
