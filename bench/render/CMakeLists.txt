add_executable(bench_render render_bench.cpp)
target_compile_options(bench_render PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(bench_render PRIVATE host3r::render host3r::core_util)
