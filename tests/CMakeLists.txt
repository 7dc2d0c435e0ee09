# The tests by layer (tests/README.md). One GoogleTest program per layer, each linking only the
# libraries of its layer, every test labelled so that `ctest -L <label>` runs one layer's suite:
#   core/    core_tests      stsculpt_core                 label core
#            core_gl_tests   stsculpt_gl, stsculpt_images  label core (EGL stamps, EXR and PNG images)
#   server/  server_tests    the server's libraries        label server
#   cli/     cli_tests       stsculpt_cli                  label cli
#   web/     web_unit        node's test runner            label web
#   e2e/     web_e2e         headless chromium             label e2e
#   contract/, deploy/, fuzz/: labels contract, deploy, fuzz; bench/: benchmarks, run by hand.
# Data: the sequences committed with the repository (deploy/demo, tests/data) and, for the tests
# that need the full real data, ../shared/data beside the checkout (STSCULPT_SHARED_DATA overrides
# it); those tests skip, naming the folder, when it is absent (support/test_data.h).
set(STSCULPT_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder with the full real sequences")
set(STSCULPT_TEST_DATA "${CMAKE_SOURCE_DIR}/tests/data")

if(STSCULPT_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # stsculpt_add_test_program(NAME LABEL FOLDER LIBRARIES... [PCH headers...]): every
  # FOLDER/*_test.cpp in one program. Tests are listed when CTest runs (PRE_TEST), so a build never
  # runs a test program, and the sanitizer builds compile without running anything.
  function(stsculpt_add_test_program name label folder)
    cmake_parse_arguments(ARG "" "" "LIBRARIES;PCH" ${ARGN})
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
    add_executable(${name} ${sources})
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_link_libraries(${name} PRIVATE ${ARG_LIBRARIES} GTest::gtest_main GTest::gmock stsculpt_warnings)
    target_compile_definitions(${name} PRIVATE
      STSCULPT_SHARED_DATA="${STSCULPT_SHARED_DATA}"
      STSCULPT_TEST_DATA="${STSCULPT_TEST_DATA}"
      STSCULPT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      STSCULPT_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
    # gtest (and the layer's heavy headers) parsed once per program instead of once per file.
    target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <gmock/gmock.h> <filesystem> <string> <vector> ${ARG_PCH})
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${label})
  endfunction()

  stsculpt_add_test_program(core_tests core core LIBRARIES stsculpt_core ZLIB::ZLIB OpenMeshCore)
  stsculpt_add_test_program(core_gl_tests core core/gl LIBRARIES stsculpt_gl stsculpt_images)
  stsculpt_add_test_program(server_tests server server LIBRARIES stsculpt_http
    PCH <nlohmann/json.hpp> <httplib.h>)
  stsculpt_add_test_program(cli_tests cli cli LIBRARIES stsculpt_cli PCH <nlohmann/json.hpp>)
  # server_postgres_test and server_crash_test run (and kill -9) the built server binary.
  add_dependencies(server_tests stsculpt-server)
endif()

if(STSCULPT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB STSCULPT_BENCHMARKS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
  foreach(bench_source ${STSCULPT_BENCHMARKS})
    get_filename_component(bench_name ${bench_source} NAME_WE)
    add_executable(${bench_name} ${bench_source})
    set_target_properties(${bench_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
    target_include_directories(${bench_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_link_libraries(${bench_name} PRIVATE stsculpt_core stsculpt_gl stsculpt_http benchmark::benchmark ZLIB::ZLIB OpenMeshCore)
    target_compile_definitions(${bench_name} PRIVATE STSCULPT_SHARED_DATA="${STSCULPT_SHARED_DATA}"
      STSCULPT_TEST_DATA="${STSCULPT_TEST_DATA}" STSCULPT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
  # draco_bench times server/api/draco_frame.cpp, which lives in stsculpt_api.
  target_link_libraries(draco_bench PRIVATE stsculpt_api)
  target_link_libraries(level_of_detail_bench PRIVATE stsculpt_api)
endif()

# The REST contract: proto/openapi.yaml is valid OpenAPI 3, lint-clean and lists exactly the server's routes,
# and a real server's answers on a full workflow match its statuses, schemas and headers
# (node's test runner, packages pinned in tests/contract/package-lock.json).
if(STSCULPT_BUILD_TESTS)
  find_program(STSCULPT_NPM npm)
  if(NOT STSCULPT_NPM)
    message(FATAL_ERROR "npm is needed for the contract tests: run deploy/install-deps.sh")
  endif()
  add_test(NAME openapi_contract COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/contract/run.sh)
  set_tests_properties(openapi_contract PROPERTIES LABELS "contract;server"
    ENVIRONMENT "STSCULPT_SERVER_BIN=$<TARGET_FILE:stsculpt-server>")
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
    set_tests_properties(deploy_${test_name} PROPERTIES LABELS deploy ENVIRONMENT "STSCULPT_BIN_DIR=$<TARGET_FILE_DIR:stsculpt-server>")
  endforeach()
endif()

# The browser editor (web_client/): node's test runner on its pure modules, and end to end in
# Debian's chromium headless against a real server with the demo (playwright-core pinned in
# tests/e2e/package-lock.json, three in web_client/package-lock.json).
if(STSCULPT_BUILD_TESTS)
  add_test(NAME web_unit COMMAND node --test ${CMAKE_CURRENT_SOURCE_DIR}/web/)
  set_tests_properties(web_unit PROPERTIES LABELS web)
  add_test(NAME web_e2e COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/run.sh)
  set_tests_properties(web_e2e PROPERTIES TIMEOUT 900 LABELS e2e
    ENVIRONMENT "STSCULPT_SERVER_BIN=$<TARGET_FILE:stsculpt-server>")
endif()

# Fuzz targets (tests/fuzz; tests/fuzz/run.sh builds and runs them): -DSTSCULPT_BUILD_FUZZERS=ON.
if(STSCULPT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
