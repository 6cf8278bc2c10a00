# Cross-check of the nn ops and a full ViT block against PyTorch (label "torch"; skips with
# code 77 where /usr/bin/python3 has no torch).
add_executable(nn_crosscheck nn_crosscheck.cpp)
target_compile_options(nn_crosscheck PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(nn_crosscheck PRIVATE host3r::nn host3r::nn_testing host3r::core_util nlohmann_json::nlohmann_json)
add_test(NAME nn_torch_crosscheck
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_crosscheck.sh $<TARGET_FILE:nn_crosscheck>
          ${CMAKE_CURRENT_SOURCE_DIR}/nn_crosscheck.py ${CMAKE_CURRENT_BINARY_DIR}/cases)
set_tests_properties(nn_torch_crosscheck PROPERTIES LABELS "torch" SKIP_RETURN_CODE 77 TIMEOUT 300)
