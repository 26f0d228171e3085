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
# The fuzz tree (tools/fuzz.sh): only the offline libraries the readers need and the libFuzzer targets of
# tests/fuzz, everything instrumented for libFuzzer + ASan + UBSan. Clang only.
option(DENSEHEAD_FUZZ "Build only the libFuzzer targets of tests/fuzz (clang)" OFF)

if(DENSEHEAD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DENSEHEAD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DENSEHEAD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only; imported (system) headers stay quiet.
function(dh_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow)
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
find_package(SDL2 REQUIRED CONFIG)  # libsdl2-dev: the player's audio (player/audio_playback.h)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(stb REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(espeak REQUIRED IMPORTED_TARGET espeak-ng)  # libespeak-ng-dev: `densehead say`

enable_testing()

if(DENSEHEAD_FUZZ)
  # The offline libraries are built only as far as the fuzz targets link them.
  add_subdirectory(offline EXCLUDE_FROM_ALL)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(offline)
add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(player)
add_subdirectory(tests)
