# Scene programs of our own (C++), captured by traces/capture.sh (they are not
# part of the simulator): OpenGL ES 2.0, or desktop OpenGL 3.3 / 4.5 core, on
# an X11 window through EGL (tessellation also through GLX). Built into
# build/scenes/.
find_package(X11)
pkg_check_modules(SCENE_EGL IMPORTED_TARGET egl glesv2)
pkg_check_modules(SCENE_GL IMPORTED_TARGET egl opengl glx)

function(gpusim_scene name gl)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${gl} ${X11_LIBRARIES} m)
  set_target_properties(${name} PROPERTIES CXX_STANDARD 20 RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/scenes)
endfunction()

if(X11_FOUND AND SCENE_EGL_FOUND)
  foreach(scene texture_filtering normal_mapping raster_stress es100_names)
    gpusim_scene(${scene} PkgConfig::SCENE_EGL)
  endforeach()
else()
  message(STATUS "scene programs: X11, EGL or GLESv2 development files missing; GLES scenes not built")
endif()
if(X11_FOUND AND SCENE_GL_FOUND)
  foreach(scene tessellation postprocess many_lights shadow_maps depth_precision antialiasing gl_aliases microbench compressed_textures queries wireframe accumulation)
    gpusim_scene(${scene} PkgConfig::SCENE_GL)
  endforeach()
else()
  message(STATUS "scene programs: X11, EGL, OpenGL or GLX development files missing; desktop GL scenes not built")
endif()
