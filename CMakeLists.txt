cmake_minimum_required(VERSION 3.25)
project(calmride VERSION 0.1.0 LANGUAGES CXX)

option(CALMRIDE_WERROR "Treat compiler warnings as errors" OFF)
option(CALMRIDE_BUILD_TESTS "Build the GoogleTest suites" ON)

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

if(CALMRIDE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
