# stsculpt_storage: users, tokens and the feature library (SQLite or PostgreSQL) plus the
# content-addressed clip files in the state directory.
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)
find_package(OpenSSL REQUIRED)

file(GLOB STSCULPT_STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(stsculpt_storage STATIC ${STSCULPT_STORAGE_SOURCES})
target_include_directories(stsculpt_storage PUBLIC ${CMAKE_SOURCE_DIR}/server)
target_link_libraries(stsculpt_storage PUBLIC stsculpt_core
                                       PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL OpenSSL::Crypto stsculpt_warnings)
