# Tests: every tests/unit/*_test.cpp is its own GoogleTest program; every tests/bench/*_bench.cpp a
# Google Benchmark program. Real data is read from ../shared/data beside the checkout
# (STSCULPT_SHARED_DATA overrides it).
set(STSCULPT_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder with the real sequences")
set(STSCULPT_TEST_DATA "${CMAKE_SOURCE_DIR}/tests/data")

if(STSCULPT_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB STSCULPT_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
  foreach(test_source ${STSCULPT_UNIT_TESTS})
    get_filename_component(test_name ${test_source} NAME_WE)
    add_executable(${test_name} ${test_source})
    set_target_properties(${test_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    target_include_directories(${test_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit)
    target_link_libraries(${test_name} PRIVATE stsculpt_core stsculpt_gl stsculpt_images stsculpt_cli stsculpt_storage stsculpt_http GTest::gtest_main GTest::gmock
                                               ZLIB::ZLIB OpenMeshCore stsculpt_warnings)
    target_compile_definitions(${test_name} PRIVATE
      STSCULPT_SHARED_DATA="${STSCULPT_SHARED_DATA}"
      STSCULPT_TEST_DATA="${STSCULPT_TEST_DATA}"
      STSCULPT_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
    gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60)
  endforeach()
  # server_postgres_test runs the built server binary itself.
  add_dependencies(server_postgres_test stsculpt-server)
  # server_crash_test starts (and kills -9) the real stsculpt-server binary.
  add_dependencies(server_crash_test stsculpt-server)
endif()

if(STSCULPT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB STSCULPT_BENCHMARKS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
  foreach(bench_source ${STSCULPT_BENCHMARKS})
    get_filename_component(bench_name ${bench_source} NAME_WE)
    add_executable(${bench_name} ${bench_source})
    set_target_properties(${bench_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
    target_include_directories(${bench_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit)
    target_link_libraries(${bench_name} PRIVATE stsculpt_core stsculpt_gl stsculpt_http benchmark::benchmark ZLIB::ZLIB OpenMeshCore)
    target_compile_definitions(${bench_name} PRIVATE STSCULPT_SHARED_DATA="${STSCULPT_SHARED_DATA}")
  endforeach()
  # draco_bench times server/api/draco_frame.cpp, which lives in stsculpt_api.
  target_link_libraries(draco_bench PRIVATE stsculpt_api)
endif()

# The REST contract: proto/openapi.yaml is valid OpenAPI 3 and lists exactly the server's routes
# (node's test runner, packages pinned in tests/contract/package-lock.json).
if(STSCULPT_BUILD_TESTS)
  find_program(STSCULPT_NPM npm)
  if(NOT STSCULPT_NPM)
    message(FATAL_ERROR "npm is needed for the contract tests: run deploy/install-deps.sh")
  endif()
  add_test(NAME openapi_contract COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/contract/run.sh)
  set_tests_properties(openapi_contract PROPERTIES ENVIRONMENT "STSCULPT_SERVER_BIN=$<TARGET_FILE:stsculpt-server>")
endif()

# deploy/: the farm job's frame split, the systemd units, the reverse proxy in front of two
# replicas, the container recipe's runtime packages (tests/deploy/*_test.sh|py, self-contained).
if(STSCULPT_BUILD_TESTS)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  file(GLOB STSCULPT_DEPLOY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/deploy/*_test.sh ${CMAKE_CURRENT_SOURCE_DIR}/deploy/*_test.py)
  foreach(test_script ${STSCULPT_DEPLOY_TESTS})
    get_filename_component(test_name ${test_script} NAME_WE)
    string(REGEX REPLACE "_test$" "" test_name ${test_name})
    # The container test checks the runtime image's packages against the release executables'
    # libraries: a sanitizer build links its runtime (libasan, libtsan), which the image rightly
    # lacks. The main stage runs it.
    if(STSCULPT_SANITIZE AND test_name STREQUAL "container_packages")
      continue()
    endif()
    if(test_script MATCHES "\\.py$")
      add_test(NAME deploy_${test_name} COMMAND ${Python3_EXECUTABLE} ${test_script})
    else()
      add_test(NAME deploy_${test_name} COMMAND bash ${test_script})
    endif()
    set_tests_properties(deploy_${test_name} PROPERTIES ENVIRONMENT "STSCULPT_BIN_DIR=$<TARGET_FILE_DIR:stsculpt-server>")
  endforeach()
endif()

# The browser editor (web_client/): node's test runner on its pure modules, and end to end in
# Debian's chromium headless against a real server with the demo (playwright-core pinned in
# tests/e2e/package-lock.json, three in web_client/package-lock.json).
if(STSCULPT_BUILD_TESTS)
  add_test(NAME web_unit COMMAND node --test ${CMAKE_SOURCE_DIR}/web_client/test/)
  add_test(NAME web_e2e COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/run.sh)
  set_tests_properties(web_e2e PROPERTIES TIMEOUT 900
    ENVIRONMENT "STSCULPT_SERVER_BIN=$<TARGET_FILE:stsculpt-server>")
endif()

# Fuzz targets (tests/fuzz; tests/fuzz/run.sh builds and runs them): -DSTSCULPT_BUILD_FUZZERS=ON.
if(STSCULPT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
