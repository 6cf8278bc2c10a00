host3r_add_library(eval
  SOURCES
    colmap_model.cpp
    colmap_peer.cpp
    convex_hull.cpp
    ho3d.cpp
    icp.cpp
    mesh_sampling.cpp
    oriented_box.cpp
    pose_eval_run.cpp
    pose_metrics.cpp
    recon_eval_run.cpp
    recon_metrics.cpp
    report.cpp
    showme.cpp
    synthetic.cpp
  DEPS host3r::core_util host3r::core_geometry host3r::core_io Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS OpenMP::OpenMP_CXX)

host3r_add_test(eval
  SOURCES
    colmap_model_test.cpp
    eval_run_test.cpp
    ho3d_test.cpp
    pose_metrics_test.cpp
    readers_test.cpp
    recon_metrics_test.cpp
    report_test.cpp
    synthetic_test.cpp
  DEPS host3r::eval)
if(TARGET test_eval)
  # ho3d_test.cpp writes its meta pickles with tools/make_ho3d_fixture.py (/usr/bin/python3 + numpy).
  target_compile_definitions(test_eval PRIVATE HOST3R_EVAL_TOOLS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tools")
endif()

# Cross-check of `host3r eval poses` against an independent numpy implementation of the protocol.
if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_test(NAME eval_pose_crosscheck
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/showme_pose_crosscheck.py
                   $<TARGET_FILE:host3r> ${CMAKE_CURRENT_BINARY_DIR}/pose_crosscheck)
  set_tests_properties(eval_pose_crosscheck PROPERTIES LABELS "crosscheck" TIMEOUT 120)
  # The HTML report rendered in headless Chromium (Debian's chromium, in scripts/deps); label
  # "browser" keeps it out of the fast unit set (about 10 s alone, more on a loaded machine).
  add_test(NAME eval_report_chromium
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/report_chromium_check.py
                   $<TARGET_FILE:host3r> ${CMAKE_CURRENT_BINARY_DIR}/report_chromium)
  set_tests_properties(eval_report_chromium PROPERTIES LABELS "browser" TIMEOUT 300)
  # The COLMAP peer end to end on EGL renders (a speckled box with known poses, then a datagen
  # sequence in bench/e2e's SHOWMe-like appearance): Debian's colmap (scripts/deps) on the CPU,
  # about 1-2 minutes on 2 cores.
  add_test(NAME eval_colmap_peer
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/colmap_peer_check.py
                   $<TARGET_FILE:host3r> ${CMAKE_CURRENT_BINARY_DIR}/colmap_peer
                   ${PROJECT_SOURCE_DIR}/configs/demo/sequence_showme.yaml)
  set_tests_properties(eval_colmap_peer PROPERTIES LABELS "colmap;render;slow" TIMEOUT 900)
endif()

# GCC 12 false (maybe-)uninitialized warnings inside Eigen's AVX-512 kernels (GCC bug 105593,
# fixed in GCC 13), as in infer/ and train/.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(host3r_eval PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
