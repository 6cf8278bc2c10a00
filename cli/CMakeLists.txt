# The sanitizer preset builds the libraries and their unit tests only: no test there runs the
# executable, so it is not built (nor linked with ASan) there.
if(HOST3R_UNIT_TESTS_ONLY)
  return()
endif()

configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/version.h @ONLY)

# Every command's body is here (cmd_<name>.cpp, the table in commands.cpp); the libraries below
# know nothing of the executable.
add_executable(host3r
  main.cpp
  commands.cpp
  cmd_convert.cpp
  cmd_datagen.cpp
  cmd_eval.cpp
  cmd_infer.cpp
  cmd_info.cpp
  cmd_inspect.cpp
  cmd_recon.cpp
  cmd_render.cpp
  cmd_train.cpp
  subcommands.cpp)
target_include_directories(host3r PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Same -march as the libraries: Eigen's fixed-size types must have one layout across the link.
target_compile_options(host3r PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(host3r PRIVATE host3r::core_util host3r::core_io host3r::render host3r::datagen host3r::datagen_mv host3r::eval host3r::nn_model host3r::train host3r::recon host3r::infer_run
                      CLI11::CLI11 Eigen3::Eigen OpenMP::OpenMP_CXX)

if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_test(NAME cli_help COMMAND ${CMAKE_COMMAND} -DHOST3R=$<TARGET_FILE:host3r> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
           -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
  set_tests_properties(cli_help PROPERTIES LABELS "cli")
  add_test(NAME render_cli COMMAND ${CMAKE_COMMAND} -DHOST3R=$<TARGET_FILE:host3r> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
           -P ${CMAKE_CURRENT_SOURCE_DIR}/cmd_render_test.cmake)
  set_tests_properties(render_cli PROPERTIES LABELS "render;cli" TIMEOUT 60)
  add_test(NAME infer_cli COMMAND ${CMAKE_COMMAND} -DHOST3R=$<TARGET_FILE:host3r> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
           -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmd_infer_test.cmake)
  set_tests_properties(infer_cli PROPERTIES LABELS "infer;cli" TIMEOUT 120)
endif()
