# The headless EGL rasteriser: the only target that touches GL. It implements the core's
# Rasterizer interface (representation/rasterizer.h), so no GL type reaches stsculpt_core.
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)

add_library(stsculpt_gl STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/egl_rasterizer.cpp)
target_include_directories(stsculpt_gl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stsculpt_gl PUBLIC stsculpt_core
                                  PRIVATE OpenGL::EGL OpenGL::OpenGL stsculpt_warnings)
# libOpenGL exports every GL 3.3 core entry point: prototypes instead of a loader.
target_compile_definitions(stsculpt_gl PRIVATE GL_GLEXT_PROTOTYPES)
