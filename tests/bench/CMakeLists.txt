# Benchmarks: their own executables (never timed tests). See README "Benchmarks".

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE engine offline_formats)
target_compile_definitions(bench_render PRIVATE DENSEHEAD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
dh_warnings(bench_render)
