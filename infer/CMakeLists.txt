host3r_add_library(infer
  SOURCES
    block_system.cpp
    focal.cpp
    global_poses.cpp
    pair_graph.cpp
    pnp.cpp
    procrustes.cpp
    robust_kernel.cpp
    rotation_averaging.cpp
    synthetic_scene.cpp
    translation_averaging.cpp
  DEPS host3r::core_geometry Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_calib3d Spectra::Spectra)

# The `host3r infer` pipeline: frames (images / video), pointmap sources (network, GT depth),
# PnP per directed pair, averaging, output folder.
host3r_add_library(infer_run
  SOURCES
    frame_source.cpp
    infer_outputs.cpp
    pipeline.cpp
    pointmap_source.cpp
    run_infer.cpp
  DEPS host3r::infer host3r::nn_model host3r::core_io
  PRIVATE_DEPS host3r::eval nlohmann_json::nlohmann_json PkgConfig::HOST3R_LIBAV)

host3r_add_test(infer
  SOURCES
    block_system_test.cpp
    focal_test.cpp
    global_poses_test.cpp
    pair_graph_test.cpp
    pnp_test.cpp
    procrustes_test.cpp
    rotation_averaging_test.cpp
    translation_averaging_test.cpp
  DEPS host3r::infer
  TIMEOUT 300)  # ~3 s here; 120+ s under ASan + UBSan on a loaded machine

host3r_add_test(infer_run
  SOURCES run_infer_test.cpp
  DEPS host3r::infer_run host3r::eval nlohmann_json::nlohmann_json PkgConfig::HOST3R_LIBAV
  TIMEOUT 300)  # ~10 s here; 100+ s under ASan + UBSan on a loaded machine
if(TARGET test_infer_run)
  target_compile_definitions(test_infer_run PRIVATE HOST3R_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_test(NAME infer_cli COMMAND ${CMAKE_COMMAND} -DHOST3R=$<TARGET_FILE:host3r> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
           -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmd_infer_test.cmake)
  set_tests_properties(infer_cli PROPERTIES LABELS "infer;cli" TIMEOUT 120)
endif()

# GCC 12 reports false (maybe-)uninitialized warnings inside Eigen's AVX-512 kernels
# (_mm512_undefined_pd, GCC bug 105593, fixed in GCC 13) for dynamic-size products and
# reductions, which this folder uses throughout.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(host3r_infer PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  target_compile_options(host3r_infer_run PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  if(TARGET test_infer)
    target_compile_options(test_infer PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
    target_compile_options(test_infer_run PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()
