cmake_minimum_required(VERSION 3.25)
project(stsculpt VERSION 0.1.0 LANGUAGES CXX)

option(STSCULPT_BUILD_TESTS "Build the unit and integration tests" ON)
option(STSCULPT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(STSCULPT_WERROR "Treat compiler warnings as errors" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_library(stsculpt_warnings INTERFACE)
target_compile_options(stsculpt_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  # Designated initializers that rely on default member initializers are the intended style.
  -Wno-missing-field-initializers)
if(STSCULPT_WERROR)
  target_compile_options(stsculpt_warnings INTERFACE -Werror)
endif()

find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json REQUIRED)

add_subdirectory(core)
add_subdirectory(server)

if(STSCULPT_BUILD_TESTS OR STSCULPT_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()
