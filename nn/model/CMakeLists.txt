host3r_add_library(nn_model
  SOURCES
    grow.cpp
    pointmap_config.cpp
    pointmap_net.cpp
    preprocess.cpp
    weight_io.cpp
  DEPS host3r::nn host3r::core_io host3r::core_util)

host3r_add_test(nn_model
  SOURCES
    pointmap_net_test.cpp
  DEPS host3r::nn_model
  TIMEOUT 120)
if(TARGET test_nn_model)
  target_compile_definitions(test_nn_model PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# PyTorch cross-check of the whole network (label "torch").
if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/tools/model_crosscheck ${CMAKE_BINARY_DIR}/tests/tools/model_crosscheck)
endif()
