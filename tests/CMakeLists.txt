add_executable(tracecat /tmp/t/main.cpp)
target_link_libraries(tracecat gpusim_trace)
add_executable(shaders /tmp/t/shaders.cpp)
target_link_libraries(shaders gpusim_trace gpusim_shader)
