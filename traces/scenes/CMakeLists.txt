# Scene programs of our own, captured by traces/capture.sh (they are not part
# of the simulator). OpenGL ES 2.0 on an X11 window through EGL.
find_package(X11)
pkg_check_modules(SCENE_EGL IMPORTED_TARGET egl glesv2)
if(X11_FOUND AND SCENE_EGL_FOUND)
  add_executable(texture_filtering texture_filtering.c)
  target_link_libraries(texture_filtering PRIVATE PkgConfig::SCENE_EGL ${X11_LIBRARIES} m)
  set_target_properties(texture_filtering PROPERTIES C_STANDARD 11 RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/scenes)
else()
  message(STATUS "scene programs: X11, EGL or GLESv2 development files missing; not built")
endif()
