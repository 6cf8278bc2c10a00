host3r_add_library(train
  SOURCES
    checkpoint.cpp
    correspondences.cpp
    dist.cpp
    loss.cpp
    matching_loss.cpp
    online_scenes.cpp
    optimizer.cpp
    pair_data.cpp
    trainer.cpp
    validation.cpp
  DEPS host3r::nn_model host3r::nn host3r::datagen_mv host3r::infer host3r::core_io host3r::core_util
       Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS Threads::Threads)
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
    correspondences_test.cpp
    loss_test.cpp
    matching_loss_test.cpp
    pair_data_test.cpp
    trainer_test.cpp
  DEPS host3r::train host3r::train_testing nlohmann_json::nlohmann_json
  TIMEOUT 300)
# Pairs rendered on the fly (needs EGL: label "render", like the renderer's own tests).
host3r_add_test(train_online
  SOURCES online_scenes_test.cpp
  DEPS host3r::train host3r::train_testing
  LABELS render
  TIMEOUT 120)
if(TARGET test_train_online)
  target_compile_definitions(test_train_online PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TARGET test_train)
  target_compile_definitions(test_train PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(test_train PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()

host3r_add_test(train_torch
  SOURCES loss_torch_test.cpp
  DEPS host3r::train nlohmann_json::nlohmann_json Eigen3::Eigen
  LABELS torch)
if(TARGET test_train_torch)
  target_compile_definitions(test_train_torch PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# mpirun -np 2 training == one process with the doubled batch (label "mpi", a few seconds).
if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY AND MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
  add_executable(test_train_mpi dist_mpi_test.cpp)
  target_compile_options(test_train_mpi PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
  target_link_libraries(test_train_mpi PRIVATE host3r::train host3r::train_testing GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_train_mpi PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME train_mpi
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:test_train_mpi> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(train_mpi PROPERTIES LABELS "mpi" TIMEOUT 120
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
endif()

# SIGKILL at arbitrary instants + resume until done == an uninterrupted run, byte for byte
# (kill_loop_test.sh; label "slow", ~30 s). host3r_data_dump (python/) writes its shards.
if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_test(NAME train_kill_loop
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/kill_loop_test.sh $<TARGET_FILE:host3r> $<TARGET_FILE:host3r_data_dump>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/kill_loop)
  set_tests_properties(train_kill_loop PROPERTIES LABELS "slow" TIMEOUT 300)
endif()
