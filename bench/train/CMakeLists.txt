# Training step: host3r vs PyTorch side by side (run_train_bench.sh).
add_executable(bench_train train_bench.cpp)
target_compile_options(bench_train PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(bench_train PRIVATE host3r::train host3r::train_testing nlohmann_json::nlohmann_json)
