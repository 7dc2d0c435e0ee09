# stsculpt_api: the JSON encoders shared by the batch CLI and the REST handlers, so that
# `stsculpt ... --json` prints exactly what the corresponding route returns.
file(GLOB STSCULPT_API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp)
add_library(stsculpt_api STATIC ${STSCULPT_API_SOURCES})
target_include_directories(stsculpt_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stsculpt_api PUBLIC stsculpt_core nlohmann_json::nlohmann_json PRIVATE stsculpt_warnings)

# The batch CLI as a library (tests call cli::run in-process) plus a one-line main.
file(GLOB STSCULPT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_library(stsculpt_cli STATIC ${STSCULPT_CLI_SOURCES})
target_link_libraries(stsculpt_cli PUBLIC stsculpt_api stsculpt_gl stsculpt_images PRIVATE stsculpt_warnings)

add_executable(stsculpt app/stsculpt_main.cpp)
target_link_libraries(stsculpt PRIVATE stsculpt_cli)

add_executable(stsculpt-server app/server_main.cpp)
target_link_libraries(stsculpt-server PRIVATE stsculpt_warnings)
