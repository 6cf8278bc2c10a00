add_executable(bench_mv_obman mv_obman_bench.cpp)
target_compile_options(bench_mv_obman PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(bench_mv_obman PRIVATE host3r::datagen_mv host3r::core_io host3r::core_util)
