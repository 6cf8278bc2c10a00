# DUSt3R-like transformer blocks: host3r::nn vs PyTorch side by side (run_transformer_bench.sh).
add_executable(bench_nn_transformer transformer_bench.cpp)
target_compile_options(bench_nn_transformer PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(bench_nn_transformer PRIVATE host3r::nn host3r::nn_testing host3r::core_util nlohmann_json::nlohmann_json)

# GFLOP/s of nn::gemm per backend on the transformer's shapes (run_gemm_bench.sh).
add_executable(bench_nn_gemm gemm_bench.cpp)
target_compile_options(bench_nn_gemm PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(bench_nn_gemm PRIVATE host3r::nn host3r::core_util nlohmann_json::nlohmann_json fmt::fmt)
