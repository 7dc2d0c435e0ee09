# Fuzz targets: one program per decoder and per request-body parser, each defining
# LLVMFuzzerTestOneInput. With clang they link libFuzzer (-fsanitize=fuzzer; tests/fuzz/run.sh
# fuzzes them); with another compiler they link replay_main.cpp, which runs each given input once.
# Either way CTest replays each target's seed corpus (tests/fuzz/corpus/<target>), so a sanitizer
# build checks them all. Each finding's input is a unit test of its own (tests/core, tests/server).
set(STSCULPT_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_library(stsculpt_fuzz_driver INTERFACE)
  target_link_options(stsculpt_fuzz_driver INTERFACE -fsanitize=fuzzer)
  set(STSCULPT_FUZZ_REPLAY_FLAGS -runs=0)  # libFuzzer: run the given inputs only, do not mutate
else()
  add_library(stsculpt_fuzz_driver STATIC replay_main.cpp)
  set(STSCULPT_FUZZ_REPLAY_FLAGS)
endif()

# stsculpt_add_fuzzer(NAME SOURCE LIBRARIES [DEFINITIONS...]); STSCULPT_FUZZ_EXTRA_SEEDS_<NAME>
# names seed folders kept elsewhere (the committed clip test vector).
set(STSCULPT_FUZZ_EXTRA_SEEDS_fuzz_clip_file ${STSCULPT_TEST_DATA}/clips)
function(stsculpt_add_fuzzer name source libraries)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  target_link_libraries(${name} PRIVATE ${libraries} stsculpt_fuzz_driver stsculpt_warnings)
  target_compile_definitions(${name} PRIVATE ${ARGN} STSCULPT_TEST_DATA="${STSCULPT_TEST_DATA}")
  set(inputs)
  foreach(folder ${STSCULPT_FUZZ_CORPUS}/${name} ${STSCULPT_FUZZ_EXTRA_SEEDS_${name}})
    if(IS_DIRECTORY ${folder})
      list(APPEND inputs ${folder})
    endif()
  endforeach()
  add_test(NAME ${name}_corpus COMMAND ${name} ${STSCULPT_FUZZ_REPLAY_FLAGS} ${inputs})
  set_tests_properties(${name}_corpus PROPERTIES LABELS fuzz)
endfunction()

foreach(format obj ply off stl bobj)
  stsculpt_add_fuzzer(fuzz_mesh_${format} mesh_reader_fuzz.cpp "stsculpt_core;ZLIB::ZLIB" STSCULPT_FUZZ_FORMAT=${format})
endforeach()
stsculpt_add_fuzzer(fuzz_clip_file clip_file_fuzz.cpp "stsculpt_core;ZLIB::ZLIB")
stsculpt_add_fuzzer(fuzz_project_file project_file_fuzz.cpp stsculpt_api)
foreach(route detection users animations paint pick clips pastes export library)
  stsculpt_add_fuzzer(fuzz_${route}_body request_body_fuzz.cpp stsculpt_http STSCULPT_FUZZ_ROUTE_${route})
endforeach()
