# Benchmarks: their own executables (never timed tests). See README "Benchmarks".

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE engine offline_formats)
target_compile_definitions(bench_render PRIVATE DENSEHEAD_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_include_directories(bench_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)  # engine/fxaa_harness.h
dh_warnings(bench_render)

add_executable(bench_marker_io bench_marker_io.cpp)
target_link_libraries(bench_marker_io PRIVATE offline_formats)
dh_warnings(bench_marker_io)

add_executable(bench_sparse bench_sparse.cpp)
target_link_libraries(bench_sparse PRIVATE offline_sparse test_synthetic_capture)
dh_warnings(bench_sparse)

add_executable(bench_build bench_build.cpp)
target_link_libraries(bench_build PRIVATE offline_synth offline_formats)
target_include_directories(bench_build PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(bench_build PRIVATE DENSEHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               DENSEHEAD_BINARY="$<TARGET_FILE:densehead>")
add_dependencies(bench_build densehead)
dh_warnings(bench_build)

add_executable(bench_track bench_track.cpp)
target_link_libraries(bench_track PRIVATE offline_track offline_speech test_synthetic_capture)
target_compile_definitions(bench_track PRIVATE DENSEHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dh_warnings(bench_track)

add_executable(bench_play bench_play.cpp)
target_link_libraries(bench_play PRIVATE engine offline_formats)
target_include_directories(bench_play PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(bench_play PRIVATE DENSEHEAD_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                              DENSEHEAD_BINARY="$<TARGET_FILE:densehead>")
add_dependencies(bench_play densehead)
dh_warnings(bench_play)

# Our side of the three.js peer benchmark (tests/bench/peer/run_peer.mjs).
add_executable(bench_peer_ours peer/bench_peer_ours.cpp)
target_link_libraries(bench_peer_ours PRIVATE engine offline_formats)
target_compile_definitions(bench_peer_ours PRIVATE DENSEHEAD_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_include_directories(bench_peer_ours PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
dh_warnings(bench_peer_ours)
