# Pointmap network: host3r vs PyTorch side by side (run_pointmap_bench.sh).
add_executable(bench_nn_model pointmap_bench.cpp)
target_compile_options(bench_nn_model PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(bench_nn_model PRIVATE host3r::nn_model nlohmann_json::nlohmann_json)
