# One fuzz target per reader of offline/ (fuzz_<name>.cpp; the contract they check is in fuzz_input.h).
#   DENSEHEAD_FUZZ=ON (clang, its own tree, see tools/fuzz.sh): libFuzzer executables fuzz_<name>, and one
#     CTest test per target (run_target.sh) that runs its committed inputs and fuzzes for
#     DENSEHEAD_FUZZ_SECONDS.
#   Otherwise (gcc: the Release and sanitizer trees of tools/test.sh): fuzz_replay_<name>, the same target
#     with a main that runs the committed inputs, one CTest test per target.
# Inputs: corpus/<name>/ (seeds, small) and regressions/<name>/ (inputs that found a bug, named after it;
# the reader's test file reads the same file and checks the message).
set(fuzz_targets c3d trc marker_csv ply obj gltf_mesh dense_model_glb image textgrid htk_lab mbrola_pho
    phoneme_csv track_csv viseme_table wav sparse_json)
# What each target links: the readers (offline_formats, and offline_track for the track CSV and the viseme
# table; in the fuzz tree their sources compiled instrumented, below).
set(fuzz_libraries offline_formats offline_track)
set(DENSEHEAD_FUZZ_SECONDS 15 CACHE STRING "Seconds each fuzz target fuzzes in the fuzz tree's CTest tests")
# The largest single allocation (MB) allowed for one input of at most 64 KiB (run_target.sh): 64 MB is
# 1000× that, more than any reader needs for what such a file can hold. Images are the exception: deflate
# legitimately expands ~1000× (a 64 KiB PNG of one colour can be 8192 × 8192 RGBA, 256 MB, the largest
# image the reader accepts).
set(fuzz_malloc_limit_mb 64)
set(fuzz_malloc_limit_mb_image 300)
# Seconds one input may take (run_target.sh). Images: a 314-byte JPEG (stb decodes missing data as 0) may
# declare 63249 × 244 pixels, which stb decodes in 0.33 s in the Release build and in over 15 s instrumented
# on a loaded machine; the decoded size is capped (256 MB), so that is work in proportion, not a hang.
set(fuzz_timeout_s 10)
set(fuzz_timeout_s_image 60)

add_library(fuzz_input STATIC fuzz_input.cpp)
target_include_directories(fuzz_input PUBLIC ${PROJECT_SOURCE_DIR}/offline)
dh_warnings(fuzz_input)
if(DENSEHEAD_FUZZ)
  # In the fuzz tree only the sources the readers need are compiled (with clang, instrumented), not all of
  # offline_common, offline_formats and offline_track: about half the compile time of the fuzz build.
  set(offline ${PROJECT_SOURCE_DIR}/offline)
  file(GLOB format_sources CONFIGURE_DEPENDS ${offline}/formats/*.cpp)
  # stb, tinyobjloader and tinygltf come from third_party_parsers.cpp, instrumented, not from Debian's
  # shared libraries (their headers only: include folders, no link).
  add_library(fuzz_readers STATIC ${format_sources} ${offline}/common/atomic_file.cpp
              ${offline}/common/mesh_normals.cpp ${offline}/track/track.cpp ${offline}/track/track_csv.cpp
              ${offline}/track/viseme_table.cpp ${offline}/track/phoneme_symbol.cpp third_party_parsers.cpp)
  target_include_directories(fuzz_readers PUBLIC ${offline} ${stb_INCLUDE_DIRS})
  target_link_libraries(fuzz_readers PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenEXR::OpenEXR)
  set(fuzz_libraries fuzz_readers)
else()
  add_library(fuzz_replay_main STATIC fuzz_replay.cpp)
  target_link_libraries(fuzz_replay_main PUBLIC offline_common)
  dh_warnings(fuzz_replay_main)
endif()

foreach(name ${fuzz_targets})
  set(libraries fuzz_input ${fuzz_libraries})
  if(DEFINED fuzz_libraries_${name})
    set(libraries fuzz_input ${fuzz_libraries_${name}})
  endif()
  if(DENSEHEAD_FUZZ)
    set(target fuzz_${name})
    add_executable(${target} fuzz_${name}.cpp)
    target_link_libraries(${target} PRIVATE ${libraries})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    foreach(setting malloc_limit_mb timeout_s)
      set(${setting} ${fuzz_${setting}})
      if(DEFINED fuzz_${setting}_${name})
        set(${setting} ${fuzz_${setting}_${name}})
      endif()
    endforeach()
    add_test(NAME "fuzz: ${name}"
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_target.sh $<TARGET_FILE:${target}> ${name}
                     ${DENSEHEAD_FUZZ_SECONDS} ${CMAKE_CURRENT_BINARY_DIR}/work/${name} ${malloc_limit_mb} ${timeout_s})
  else()
    set(target fuzz_replay_${name})
    add_executable(${target} fuzz_${name}.cpp)
    target_link_libraries(${target} PRIVATE fuzz_replay_main ${libraries})
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    file(GLOB regressions CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}/*)
    if(regressions)  # a target that has found nothing has no folder (git keeps no empty ones)
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    endif()
    add_test(NAME "fuzz replay: ${name}" COMMAND ${target} ${inputs})
  endif()
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  dh_warnings(${target})
endforeach()
