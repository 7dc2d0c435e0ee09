# The stsculpt core library: mesh sequences, the paper's algorithms, the edit model.
# No HTTP, JSON or GL types appear in its public headers.
file(GLOB_RECURSE STSCULPT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(stsculpt_core STATIC ${STSCULPT_CORE_SOURCES})
target_include_directories(stsculpt_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(Eigen3 REQUIRED NO_MODULE)
target_link_libraries(stsculpt_core PUBLIC Threads::Threads
                                    PRIVATE ZLIB::ZLIB Eigen3::Eigen stsculpt_warnings)
# OpenMesh serves as the independent reference (bridge header, tests, benchmarks); the frame store
# keeps its own compact indexed mesh (see README, "Mesh representation").
target_link_libraries(stsculpt_core PUBLIC OpenMeshCore)
# meshoptimizer's simplifier makes the browser's level-of-detail proxies (geometry/level_of_detail.h).
target_link_libraries(stsculpt_core PRIVATE meshoptimizer::meshoptimizer)
target_compile_definitions(stsculpt_core PUBLIC _USE_MATH_DEFINES)
add_subdirectory(gl)
add_subdirectory(images)
# FFTW (single precision) for the Tessendorf ocean in src/procedural/ocean.cpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3f)
target_link_libraries(stsculpt_core PRIVATE PkgConfig::FFTW3)
