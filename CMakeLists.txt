cmake_minimum_required(VERSION 3.25)
project(gpusim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g")

option(GPUSIM_ASAN "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GPUSIM_TSAN "Build with ThreadSanitizer (for thread_tests: --threads)" OFF)
option(GPUSIM_TESTS "Build the tests" ON)
option(GPUSIM_BENCHMARKS "Build the Google Benchmark programs" ON)
if(GPUSIM_ASAN)
  # glslang is built without RTTI, so UBSan's vptr check cannot link against it.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()
if(GPUSIM_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# Bit-identical results on every x86-64 machine: never fuse a*b+c behind the
# model's back (the shader ISA has explicit FMAD and FFMA).
add_compile_options(-ffp-contract=off)

# Debian's SystemC 2.3.4 is built for C++17; its API version symbol must match.
add_compile_definitions(SC_CPLUSPLUS=201703L)

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMC REQUIRED IMPORTED_TARGET systemc)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
find_package(fmt REQUIRED)
find_package(glm REQUIRED)
find_package(Snappy REQUIRED)
find_package(glslang REQUIRED)
find_package(SPIRV-Tools-opt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(model)
add_subdirectory(traces/scenes)

if(GPUSIM_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
