# Libraries, one per layer; the gpusim binary links them all.

add_library(gpusim_common STATIC
  common/bytes.cpp
  common/half.cpp
)
target_include_directories(gpusim_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gpusim_common PUBLIC fmt::fmt)
target_compile_options(gpusim_common PUBLIC -Wall -Wextra -Wno-unused-parameter)

add_library(gpusim_trace STATIC
  trace/value.cpp
  trace/snappy_file.cpp
  trace/parser.cpp
  trace/writer.cpp
  trace/callset.cpp
)
target_link_libraries(gpusim_trace PUBLIC gpusim_common Snappy::snappy)

add_library(gpusim_shader STATIC
  shader/glsl_tokens.cpp
  shader/upgrade.cpp
  shader/compat_builtins.cpp
  shader/glsl_words.cpp
  shader/frontend.cpp
  shader/program_cache.cpp
)
target_link_libraries(gpusim_shader PUBLIC gpusim_common
  glslang::glslang glslang::SPIRV glslang::glslang-default-resource-limits SPIRV-Tools-opt)

add_library(gpusim_gcs STATIC
  gcs/formats.cpp
  gcs/layout.cpp
  gcs/registers.cpp
  gcs/packets.cpp
  gcs/stream.cpp
)
target_link_libraries(gpusim_gcs PUBLIC gpusim_common)

# The GL registry's entry-point aliases (Debian's khronos-api gl.xml), for
# the driver: glActiveTextureARB is glActiveTexture.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(GPUSIM_GL_XML /usr/share/khronos-api/gl.xml CACHE FILEPATH "the GL registry (gl.xml)")
if(NOT EXISTS ${GPUSIM_GL_XML})
  message(FATAL_ERROR "${GPUSIM_GL_XML}: the GL registry is missing (./setup.sh installs khronos-api)")
endif()
set(GPUSIM_GL_ALIASES ${CMAKE_BINARY_DIR}/generated/gl_aliases.inc)
add_custom_command(OUTPUT ${GPUSIM_GL_ALIASES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/generated
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/gl_aliases.py ${GPUSIM_GL_XML} ${GPUSIM_GL_ALIASES}
  DEPENDS ${PROJECT_SOURCE_DIR}/cmake/gl_aliases.py ${GPUSIM_GL_XML}
  COMMENT "GL entry-point aliases from the registry")

add_library(gpusim_driver STATIC
  ${GPUSIM_GL_ALIASES}
  driver/gpu_heap.cpp
  driver/texel_convert.cpp
  driver/driver.cpp
  driver/window_system.cpp
  driver/buffers.cpp
  driver/textures.cpp
  driver/framebuffers.cpp
  driver/programs.cpp
  driver/fixed_state.cpp
  driver/draws.cpp
  driver/compat.cpp
  driver/immediate.cpp
  driver/pixels.cpp
  driver/fixed_function.cpp
  driver/queries.cpp
)
target_link_libraries(gpusim_driver PUBLIC gpusim_gcs gpusim_trace gpusim_shader gpusim_func)
target_include_directories(gpusim_driver PRIVATE ${CMAKE_BINARY_DIR}/generated)

add_library(gpusim_func STATIC
  func/memory.cpp
  func/texel.cpp
  func/compressed.cpp
  func/bptc.cpp
  func/tessellator.cpp
  func/png.cpp
  func/texture_unit.cpp
  func/geometry.cpp
  func/raster.cpp
  func/rop.cpp
  func/surface_ops.cpp
  func/pipeline.cpp
  func/workers.cpp
  func/draw_run.cpp
  func/draw_geometry.cpp
  func/draw_tessellation.cpp
  func/draw_fragments.cpp
)
target_link_libraries(gpusim_func PUBLIC gpusim_gcs gpusim_shader gpusim_isa PkgConfig::LIBPNG)
target_compile_options(gpusim_func PRIVATE -fno-strict-aliasing)

add_library(gpusim_mem STATIC mem/cache.cpp)
target_link_libraries(gpusim_mem PUBLIC gpusim_common)

# The timing model: SystemC modules that call the functional model.
add_library(gpusim_gpu STATIC
  gpu/common/sim.cpp
  gpu/common/stats.cpp
  gpu/common/interval.cpp
  gpu/common/ports.cpp
  gpu/common/shade_ahead.cpp
  gpu/common/topology.cpp
  gpu/common/timeline_windows.cpp
  gpu/cache/cache_module.cpp
  gpu/memory/approximate_dram.cpp
  gpu/memory/detailed_dram.cpp
  gpu/memory/memory_controller.cpp
  gpu/texture/texture_unit.cpp
  gpu/shader_core/shader_core.cpp
  gpu/vertex_fetch/vertex_fetch.cpp
  gpu/clip/primitive_assembly.cpp
  gpu/geometry/geometry.cpp
  gpu/tessellator/tessellator.cpp
  gpu/raster/rasterizer.cpp
  gpu/rop/rop.cpp
  gpu/cp/host.cpp
  gpu/cp/copy_engine.cpp
  gpu/cp/command_processor.cpp
  gpu/policy/clustering.cpp
  gpu/policy/draw_policy.cpp
  gpu/policy/adaptive.cpp
  gpu/policy/draw_sampling.cpp
  gpu/policy/frame_sampling.cpp
  gpu/policy/frame_dependencies.cpp
  gpu/gpu.cpp
  gpu/timeline.cpp
)
target_link_libraries(gpusim_gpu PUBLIC gpusim_func gpusim_mem gpusim_dram gpusim_config PkgConfig::SYSTEMC)
# Compiled into each program that links the timing model.
target_sources(gpusim_gpu INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/gpu/sc_main.cpp)

add_library(gpusim_app STATIC
  app/frames.cpp
  app/report.cpp
  app/sweep.cpp
  app/jobs.cpp
  app/simulation.cpp
)
target_link_libraries(gpusim_app PUBLIC gpusim_func gpusim_gpu gpusim_driver gpusim_config nlohmann_json::nlohmann_json yaml-cpp)

add_executable(gpusim
  app/main.cpp
  app/cmd_info.cpp
  app/cmd_convert.cpp
  app/cmd_shader.cpp
  app/cmd_run.cpp
  app/cmd_config.cpp
  app/cmd_dram.cpp
  app/cmd_sweep.cpp
  app/cmd_regress.cpp
)
target_link_libraries(gpusim PRIVATE gpusim_app CLI11::CLI11)
set_target_properties(gpusim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_library(gpusim_isa STATIC
  isa/isa.cpp
  isa/interpreter.cpp
)
target_link_libraries(gpusim_isa PUBLIC gpusim_common)
# The interpreter views float registers through their 32-bit storage.
target_compile_options(gpusim_isa PRIVATE -fno-strict-aliasing -O3)

target_sources(gpusim_shader PRIVATE shader/spirv_module.cpp shader/lower.cpp shader/lower_io.cpp
  shader/lower_memory.cpp shader/lower_control.cpp shader/lower_alu.cpp shader/lower_texture.cpp
  shader/lower_glsl450.cpp shader/regalloc.cpp)
target_link_libraries(gpusim_shader PUBLIC gpusim_isa)

# The configs/ presets are compiled in, so `--config tiny` works anywhere.
file(GLOB_RECURSE GPUSIM_CONFIG_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/*.yaml)
set(GPUSIM_EMBEDDED ${CMAKE_BINARY_DIR}/generated/embedded_configs.cpp)
add_custom_command(OUTPUT ${GPUSIM_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/configs -DOUT=${GPUSIM_EMBEDDED}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_configs.cmake
  DEPENDS ${GPUSIM_CONFIG_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_configs.cmake
  COMMENT "Embedding configs/*.yaml")

add_library(gpusim_dram STATIC dram/dram.cpp)
target_link_libraries(gpusim_dram PUBLIC gpusim_common)

add_library(gpusim_config STATIC config/config.cpp config/gpu_params.cpp ${GPUSIM_EMBEDDED})
target_link_libraries(gpusim_config PUBLIC gpusim_common gpusim_dram gpusim_gcs yaml-cpp)
