# recon/: the pose-refinement perturbation ladder (README.md in this folder has the commands
# and the numbers).
add_executable(bench_refine refine_bench.cpp)
target_compile_options(bench_refine PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(bench_refine PRIVATE host3r::recon host3r::eval host3r::core_io host3r::core_util CLI11::CLI11
                      nlohmann_json::nlohmann_json fmt::fmt)
