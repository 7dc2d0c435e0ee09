# stsculpt_images: stamp images as EXR and clip thumbnails as PNG through OpenImageIO. A target of
# its own because OpenImageIO is heavy: only the CLI, the server and the tests that write images
# link it, and no OpenImageIO type appears in its header.
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO target names /usr/include/opencv4, which does not exist (OpenCV is not a
# dependency of the package), and CMake stops at generate time on a missing include directory.
foreach(property INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(oiio_dirs OpenImageIO::OpenImageIO ${property})
  if(oiio_dirs)
    list(REMOVE_ITEM oiio_dirs /usr/include/opencv4)
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${property} "${oiio_dirs}")
  endif()
endforeach()

add_library(stsculpt_images STATIC ${CMAKE_CURRENT_SOURCE_DIR}/stamp_images.cpp)
target_include_directories(stsculpt_images PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stsculpt_images PUBLIC stsculpt_core
                                      PRIVATE OpenImageIO::OpenImageIO stsculpt_warnings)
