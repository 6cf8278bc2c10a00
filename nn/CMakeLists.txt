include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-mavx512f HOST3R_HAVE_MAVX512F)
option(HOST3R_NN_AVX512_SGEMM "nn: host3r's AVX-512 sgemm kernel (run-time dispatch, OpenBLAS fallback)"
       ${HOST3R_HAVE_MAVX512F})
host3r_add_library(nn
  SOURCES
    autograd/buffer_pool.cpp
    autograd/dims.cpp
    autograd/gemm.cpp
    autograd/gradcheck.cpp
    autograd/graph.cpp
    autograd/kernels.cpp
    autograd/op_kind.cpp
    $<$<BOOL:${HOST3R_NN_AVX512_SGEMM}>:autograd/sgemm_avx512.cpp>
    autograd/tensor.cpp
    autograd/threads.cpp
    autograd/ops/attention.cpp
    autograd/ops/binary.cpp
    autograd/ops/concat.cpp
    autograd/ops/conv2d.cpp
    autograd/ops/conv_transpose2d.cpp
    autograd/ops/im2col.cpp
    autograd/ops/layer_norm.cpp
    autograd/ops/linear.cpp
    autograd/ops/matmul.cpp
    autograd/ops/pad.cpp
    autograd/ops/polar.cpp
    autograd/ops/reduce.cpp
    autograd/ops/rope2d.cpp
    autograd/ops/select.cpp
    autograd/ops/softmax.cpp
    autograd/ops/unary.cpp
    autograd/ops/upsample.cpp
    autograd/ops/views.cpp
    optim/adamw.cpp
    optim/grad_norm.cpp
  DEPS host3r::core_util
  PRIVATE_DEPS host3r_openblas Threads::Threads Eigen3::Eigen)
# host3r's own AVX-512 sgemm (autograd/sgemm_avx512.h says why): only that file is compiled with
# AVX-512 flags; nn::gemm checks the CPU with cpuid before calling it, so the library still runs
# (on OpenBLAS) on a CPU without AVX-512. OFF builds OpenBLAS-only.
if(HOST3R_NN_AVX512_SGEMM)
  set_source_files_properties(autograd/sgemm_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma")
  target_compile_definitions(host3r_nn PRIVATE HOST3R_NN_AVX512_SGEMM)
endif()
# Kernels use `omp simd` vectorisation hints only; threading is the library's own pool
# (autograd/threads.h says why), so no OpenMP runtime is linked.
target_compile_options(host3r_nn PRIVATE -O3 -fopenmp-simd)

# Test fixtures the product does not link (shared/design/ARCHITECTURE.md): the ViT block that
# vit_block_test, the PyTorch cross-check (tests/tools/nn_crosscheck) and bench/nn run.
if(HOST3R_BUILD_TESTS OR HOST3R_BUILD_BENCH)
  host3r_add_library(nn_testing
    SOURCES autograd/testing/vit_block.cpp
    DEPS host3r::nn
    PRIVATE_DEPS host3r::core_util)
  target_compile_options(host3r_nn_testing PRIVATE -O3)
endif()

host3r_add_test(nn
  SOURCES
    autograd/gemm_test.cpp
    autograd/tensor_test.cpp
    autograd/testing/vit_block_test.cpp
    autograd/ops_test.cpp
    optim/adamw_test.cpp
  DEPS host3r::nn host3r::nn_testing
  TIMEOUT 120)
if(HOST3R_NN_AVX512_SGEMM AND TARGET test_nn)
  target_compile_definitions(test_nn PRIVATE HOST3R_NN_AVX512_SGEMM)  # gemm_test calls the kernel directly
endif()

# Every OpKind against a float64 reference and central differences, under every GEMM backend
# this CPU runs (ggml's test-backend-ops design). 0.6 s optimised, 6.5 s under ASan + UBSan
# (Debug) on the shared 2-core machine.
host3r_add_test(nn_ops
  SOURCES autograd/op_table_test.cpp
  DEPS host3r::nn Eigen3::Eigen
  TIMEOUT 120)

# The PyTorch cross-check tool lives under tests/tools (layout in shared/design/ARCHITECTURE.md).
if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/tools/nn_crosscheck ${CMAKE_BINARY_DIR}/tests/tools/nn_crosscheck)
endif()
add_subdirectory(model)
