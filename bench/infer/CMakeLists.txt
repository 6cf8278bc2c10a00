# infer/: rotation + translation averaging at 1,000 frames (complete graph) and PnP RANSAC at
# 50k correspondences (README.md in this folder has the commands and the numbers).
add_executable(bench_infer infer_bench.cpp)
target_compile_options(bench_infer PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(bench_infer PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
target_link_libraries(bench_infer PRIVATE host3r::infer host3r::infer_testing host3r::core_util CLI11::CLI11 nlohmann_json::nlohmann_json)
