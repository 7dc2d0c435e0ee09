add_subdirectory(storage)
# stsculpt_api: the JSON encoders shared by the batch CLI and the REST handlers, so that
# `stsculpt ... --json` prints exactly what the corresponding route returns.
file(GLOB STSCULPT_API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp)
add_library(stsculpt_api STATIC ${STSCULPT_API_SOURCES})
target_include_directories(stsculpt_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stsculpt_api PUBLIC stsculpt_core nlohmann_json::nlohmann_json PRIVATE stsculpt_warnings)
# Draco frames (api/draco_frame.cpp): Debian's libdraco-dev ships the shared draco::draco target.
find_package(draco REQUIRED)
target_link_libraries(stsculpt_api PRIVATE draco::draco)

# The batch CLI as a library (tests call cli::run in-process) plus a one-line main.
file(GLOB STSCULPT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_library(stsculpt_cli STATIC ${STSCULPT_CLI_SOURCES})
target_link_libraries(stsculpt_cli PUBLIC stsculpt_api stsculpt_gl stsculpt_images PRIVATE stsculpt_warnings)

add_executable(stsculpt app/stsculpt_main.cpp)
target_link_libraries(stsculpt PRIVATE stsculpt_cli)

# stsculpt_service: the server's resources without HTTP types (service/): animations, detection,
# clips, pastes, jobs, the library and durable sessions over stsculpt_storage.
file(GLOB STSCULPT_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/service/*.cpp)
add_library(stsculpt_service STATIC ${STSCULPT_SERVICE_SOURCES})
target_include_directories(stsculpt_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stsculpt_service PUBLIC stsculpt_api stsculpt_core stsculpt_gl stsculpt_images stsculpt_storage Threads::Threads
                                       PRIVATE ZLIB::ZLIB stsculpt_warnings)

# stsculpt_http: the cpp-httplib application (http/) over the services; stsculpt-server is its
# tiny main, tests link it directly. The batch CLI links neither.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
file(GLOB STSCULPT_HTTP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cpp)
add_library(stsculpt_http STATIC ${STSCULPT_HTTP_SOURCES})
target_link_libraries(stsculpt_http PUBLIC stsculpt_service PkgConfig::CPPHTTPLIB PRIVATE stsculpt_warnings)
target_compile_definitions(stsculpt_http PRIVATE STSCULPT_VERSION="${PROJECT_VERSION}"
                                                 STSCULPT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(stsculpt-server app/server_main.cpp)
target_link_libraries(stsculpt-server PRIVATE stsculpt_http stsculpt_warnings)
