cmake_minimum_required(VERSION 3.25)
project(calmride VERSION 0.1.0 LANGUAGES CXX)

option(CALMRIDE_WERROR "Treat compiler warnings as errors" OFF)
option(CALMRIDE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CALMRIDE_PYTHON "Build the Python module (python/) where Python 3 and pybind11 are found" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

if(CALMRIDE_PYTHON)
  # Debian's interpreter (the one python3-numpy and python3-pytest belong to), not a shim earlier on PATH.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the libraries link into a shared module
  else()
    message(STATUS "calmride: Python module not built (Python 3 development files or pybind11 missing)")
    set(CALMRIDE_PYTHON OFF)
  endif()
endif()

# Warnings for every calmride target.
add_library(calmride_warnings INTERFACE)
target_compile_options(calmride_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion $<$<BOOL:${CALMRIDE_WERROR}>:-Werror>)
target_compile_features(calmride_warnings INTERFACE cxx_std_17)

add_subdirectory(core)
add_subdirectory(scenarios)
add_subdirectory(planner)
add_subdirectory(vehicle)
add_subdirectory(tracking)
add_subdirectory(drives)
add_subdirectory(output)
add_subdirectory(render)
add_subdirectory(app)
add_subdirectory(bench)
if(CALMRIDE_PYTHON)
  add_subdirectory(python)
endif()

if(CALMRIDE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
