cmake_minimum_required(VERSION 3.25)
project(densehead VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DENSEHEAD_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(DENSEHEAD_BENCHMARKS "Build the benchmark executables" ON)

if(DENSEHEAD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only; imported (system) headers stay quiet.
function(dh_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow)
endfunction()

# Precompiled headers: every translation unit parses Eigen, the standard library and nlohmann::json (and
# the tests doctest) before its own code; on 2 cores that parsing was a third of the build. Two precompiled
# headers are built once per build directory and reused by every target (REUSE_FROM): `lib` for libraries and
# programs, `test` for the test executables. The compile flags that matter to GCC (-O, -g, sanitizers) are the
# same for all targets of a build directory, so the reuse is valid (-Winvalid-pch would say otherwise).
set(DENSEHEAD_PCH_LIB_HEADERS
    <algorithm> <array> <chrono> <cmath> <cstdint> <cstdio> <cstring> <filesystem> <fstream> <functional>
    <limits> <map> <memory> <optional> <random> <span> <sstream> <string> <string_view> <vector>
    <Eigen/Core> <Eigen/Geometry> <Eigen/Eigenvalues> <Eigen/SVD> <Eigen/Cholesky> <Eigen/LU>
    <nlohmann/json.hpp>)

option(DENSEHEAD_PCH "Precompile the common headers" OFF)

# Targets call this to reuse the precompiled header of their kind (`lib` or `test`).
function(dh_precompiled_headers target kind)
  if(DENSEHEAD_PCH)
    target_precompile_headers(${target} REUSE_FROM dh_pch_${kind})
  endif()
endfunction()

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(doctest REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(TinyGLTF REQUIRED CONFIG)
find_package(tinyobjloader REQUIRED CONFIG)
find_package(nanoflann REQUIRED CONFIG)
find_package(embree 3 REQUIRED CONFIG)
find_package(OpenEXR REQUIRED CONFIG)
find_package(Vulkan REQUIRED)
find_package(glfw3 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(stb REQUIRED IMPORTED_TARGET stb)

enable_testing()

file(WRITE ${CMAKE_BINARY_DIR}/pch_anchor.cpp "// translation unit that builds the precompiled headers\n")
add_library(dh_pch_lib STATIC ${CMAKE_BINARY_DIR}/pch_anchor.cpp)
target_link_libraries(dh_pch_lib PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
if(DENSEHEAD_PCH)
  target_precompile_headers(dh_pch_lib PRIVATE ${DENSEHEAD_PCH_LIB_HEADERS})
endif()
add_library(dh_pch_test STATIC ${CMAKE_BINARY_DIR}/pch_anchor.cpp)
target_link_libraries(dh_pch_test PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json doctest::doctest)
if(DENSEHEAD_PCH)
  target_precompile_headers(dh_pch_test PRIVATE ${DENSEHEAD_PCH_LIB_HEADERS} <doctest/doctest.h>)
endif()

add_subdirectory(offline)
add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(player)
add_subdirectory(tests)
