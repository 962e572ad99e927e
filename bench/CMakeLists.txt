# Google Benchmark binaries, one per module, and comparison tools against peers (STYLE.md 7).
add_library(terranav_bench_common STATIC bench_common.cc)
target_include_directories(terranav_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(terranav_bench_common PUBLIC terranav_core terranav_gpu benchmark::benchmark)

terranav_add_bench(bench_census SOURCES bench_census.cc DEPS terranav_stereo terranav_bench_common terranav_shaders)
target_include_directories(bench_census PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
