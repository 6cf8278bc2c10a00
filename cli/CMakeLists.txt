configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/version.h @ONLY)

add_executable(host3r
  main.cpp
  cmd_info.cpp
  ${PROJECT_SOURCE_DIR}/core/io/cmd_inspect.cpp
  ${PROJECT_SOURCE_DIR}/eval/cmd_eval.cpp
  ${PROJECT_SOURCE_DIR}/datagen/cmd_datagen.cpp
  ${PROJECT_SOURCE_DIR}/render/cmd_render.cpp
  ${PROJECT_SOURCE_DIR}/nn/model/cmd_convert.cpp
  ${PROJECT_SOURCE_DIR}/train/cmd_train.cpp
  ${PROJECT_SOURCE_DIR}/recon/cmd_recon.cpp
  ${PROJECT_SOURCE_DIR}/infer/cmd_infer.cpp)
target_include_directories(host3r PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Same -march as the libraries: Eigen's fixed-size types must have one layout across the link.
target_compile_options(host3r PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(host3r PRIVATE host3r::core_util host3r::core_io host3r::render host3r::datagen host3r::datagen_mv host3r::eval host3r::nn_model host3r::train host3r::recon host3r::infer_run
                      CLI11::CLI11 Eigen3::Eigen OpenMP::OpenMP_CXX)

if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_test(NAME cli_help COMMAND ${CMAKE_COMMAND} -DHOST3R=$<TARGET_FILE:host3r>
           -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
  set_tests_properties(cli_help PROPERTIES LABELS "cli")
endif()
