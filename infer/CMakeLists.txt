host3r_add_library(infer
  SOURCES
    block_system.cpp
    focal.cpp
    global_poses.cpp
    match_pose.cpp
    matching.cpp
    pair_graph.cpp
    pair_measurement.cpp
    photometric.cpp
    pnp.cpp
    procrustes.cpp
    robust_kernel.cpp
    rotation_averaging.cpp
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
  PRIVATE_DEPS nlohmann_json::nlohmann_json PkgConfig::HOST3R_LIBAV)

# Test fixture: synthetic scenes with exact pointmaps and pair graphs (tests and bench/infer;
# the product does not link it).
if(HOST3R_BUILD_TESTS OR HOST3R_BUILD_BENCH)
  host3r_add_library(infer_testing
    SOURCES testing/synthetic_scene.cpp
    DEPS host3r::infer host3r::core_util Eigen3::Eigen)
endif()

host3r_add_test(infer
  SOURCES
    block_system_test.cpp
    focal_test.cpp
    global_poses_test.cpp
    match_pose_test.cpp
    matching_test.cpp
    pair_graph_test.cpp
    photometric_test.cpp
    pnp_test.cpp
    procrustes_test.cpp
    rotation_averaging_test.cpp
    translation_averaging_test.cpp
  DEPS host3r::infer host3r::infer_testing
  TIMEOUT 300)  # ~3 s here; 120+ s under ASan + UBSan on a loaded machine

host3r_add_test(infer_run
  SOURCES run_infer_test.cpp
  DEPS host3r::infer_run host3r::infer_testing host3r::eval nlohmann_json::nlohmann_json PkgConfig::HOST3R_LIBAV
  TIMEOUT 300)  # ~10 s here; 100+ s under ASan + UBSan on a loaded machine
if(TARGET test_infer_run)
  target_compile_definitions(test_infer_run PRIVATE HOST3R_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# GCC 12 reports false (maybe-)uninitialized warnings inside Eigen's AVX-512 kernels
# (_mm512_undefined_pd, GCC bug 105593, fixed in GCC 13) for dynamic-size products and
# reductions, which this folder uses throughout.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(host3r_infer PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  target_compile_options(host3r_infer_run PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  if(TARGET host3r_infer_testing)
    target_compile_options(host3r_infer_testing PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
  if(TARGET test_infer)
    target_compile_options(test_infer PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
    target_compile_options(test_infer_run PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()
