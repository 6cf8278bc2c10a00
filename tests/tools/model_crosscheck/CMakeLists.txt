# Cross-check of the pointmap network against an independent PyTorch implementation (label
# "torch"; skips with code 77 where /usr/bin/python3 has no torch).
add_executable(model_crosscheck model_crosscheck.cpp)
target_compile_options(model_crosscheck PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(model_crosscheck PRIVATE host3r::nn_model host3r::core_io nlohmann_json::nlohmann_json)

set(_cfg ${PROJECT_SOURCE_DIR}/configs/model)
set(_run ${CMAKE_CURRENT_SOURCE_DIR}/run_crosscheck.sh $<TARGET_FILE:model_crosscheck>
         ${CMAKE_CURRENT_SOURCE_DIR}/model_crosscheck.py)
# tiny, DPT head, odd token rows (5 x 8 tokens).
add_test(NAME model_torch_tiny_dpt
  COMMAND ${_run} ${CMAKE_CURRENT_BINARY_DIR}/tiny_dpt ${_cfg}/tiny.yaml 128 80)
# tiny trunk with the linear head, different grid (3 x 4 tokens).
add_test(NAME model_torch_tiny_linear
  COMMAND ${_run} ${CMAKE_CURRENT_BINARY_DIR}/tiny_linear ${_cfg}/tiny.yaml 64 48 head=linear)
# ViT-Large widths (1024 / 768, 16 / 12 heads), reduced depth, DPT head at 512x336 (21 x 32
# tokens: the odd row count exercises the path4 crop). The reference runs in float32 here to keep
# CI time modest (see GRAD_TOL_F32 in model_crosscheck.py; precision_study.py, run by hand,
# shows against a float64 torch run that both float32 implementations are ~2e-3 off there).
add_test(NAME model_torch_vitl_reduced
  COMMAND ${_run} ${CMAKE_CURRENT_BINARY_DIR}/vitl_reduced ${_cfg}/dust3r_vitl_512_dpt.yaml 512 336
          enc_depth=1 dec_depth=2)
set_tests_properties(model_torch_tiny_dpt model_torch_tiny_linear model_torch_vitl_reduced
  PROPERTIES LABELS "torch" SKIP_RETURN_CODE 77 TIMEOUT 300)
set_tests_properties(model_torch_vitl_reduced PROPERTIES ENVIRONMENT "REFERENCE_DTYPE=float32" TIMEOUT 900)
