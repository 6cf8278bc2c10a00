host3r_add_library(train
  SOURCES
    checkpoint.cpp
    dist.cpp
    loss.cpp
    optimizer.cpp
    pair_data.cpp
    trainer.cpp
    validation.cpp
  DEPS host3r::nn_model host3r::nn host3r::datagen_mv host3r::infer host3r::eval host3r::core_io host3r::core_util
       Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json Threads::Threads)
# Data parallel training over MPI when it is installed (optional: single process otherwise).
if(MPI_C_FOUND)
  target_link_libraries(host3r_train PRIVATE MPI::MPI_C)
  target_compile_definitions(host3r_train PRIVATE HOST3R_HAVE_MPI=1)
endif()
# GCC 12 false (maybe-)uninitialized warnings inside Eigen's AVX-512 kernels (GCC bug 105593,
# fixed in GCC 13), as in infer/.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(host3r_train PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()

# Analytic Multi-View ObMan shards for the tests (no renderer).
host3r_add_library(train_testing
  SOURCES testing/synthetic_shards.cpp
  DEPS host3r::datagen_mv Eigen3::Eigen)

host3r_add_test(train
  SOURCES
    loss_test.cpp
    pair_data_test.cpp
    trainer_test.cpp
  DEPS host3r::train host3r::train_testing nlohmann_json::nlohmann_json
  TIMEOUT 300)
if(TARGET test_train)
  target_compile_definitions(test_train PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(test_train PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()

host3r_add_test(train_torch
  SOURCES loss_torch_test.cpp
  DEPS host3r::train nlohmann_json::nlohmann_json
  LABELS torch)
if(TARGET test_train_torch)
  target_compile_definitions(test_train_torch PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
