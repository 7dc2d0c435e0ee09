cmake_minimum_required(VERSION 3.25)
project(stsculpt VERSION 0.1.0 LANGUAGES CXX)

option(STSCULPT_BUILD_TESTS "Build the unit and integration tests" ON)
option(STSCULPT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(STSCULPT_WERROR "Treat compiler warnings as errors" OFF)
# tests/fuzz: with clang, libFuzzer programs; with another compiler, the same targets over a replay
# driver that runs each given file once (the sanitizer stage of tests/run.sh replays the corpora).
option(STSCULPT_BUILD_FUZZERS "Build the fuzz targets in tests/fuzz" OFF)
# Sanitizers for every target of this build, e.g. "address,undefined" or "thread" (tests/run.sh builds
# them in build-asan and build-tsan). Any report stops the program (halt on error).
set(STSCULPT_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for every target (empty: none)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

if(STSCULPT_SANITIZE)
  add_compile_options(-fsanitize=${STSCULPT_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${STSCULPT_SANITIZE})
endif()
if(STSCULPT_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # Coverage feedback for libFuzzer in every library the targets call.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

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
find_package(meshoptimizer REQUIRED)

add_subdirectory(core)
add_subdirectory(server)

if(STSCULPT_BUILD_TESTS OR STSCULPT_BUILD_BENCHMARKS OR STSCULPT_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests)
endif()
