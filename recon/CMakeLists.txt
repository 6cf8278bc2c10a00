host3r_add_library(recon
  SOURCES
    frame_ops.cpp
    marching_cubes.cpp
    mesh_export.cpp
    neural_sdf.cpp
    pose_refine.cpp
    recon_input.cpp
    recon_run.cpp
    tsdf.cpp
    visual_hull.cpp
  DEPS host3r::core_util host3r::core_geometry host3r::core_io host3r::nn Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
target_compile_options(host3r_recon PRIVATE -O3)

if(HOST3R_BUILD_TESTS)
  add_library(host3r_recon_testing STATIC testing/sphere_scene.cpp)
  target_link_libraries(host3r_recon_testing PUBLIC host3r::recon PRIVATE host3r::render nlohmann_json::nlohmann_json)
  target_compile_options(host3r_recon_testing PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
endif()

host3r_add_test(recon
  SOURCES recon_test.cpp
  DEPS host3r_recon_testing host3r::eval
  TIMEOUT 900)  # ~3 s optimised; the sanitizer build needs minutes

# Depth-based multi-view pose refinement: the perturbation ladder on an analytic scene (~40 s
# optimised: label "slow", so the sanitizer pass skips it).
host3r_add_test(recon_pose_refine
  SOURCES pose_refine_test.cpp
  DEPS host3r_recon_testing
  LABELS slow
  TIMEOUT 900)

# A rendered Multi-View ObMan sequence (needs EGL, like render's own tests).
host3r_add_test(recon_sequence
  SOURCES recon_sequence_test.cpp
  DEPS host3r_recon_testing host3r::datagen_mv host3r::eval
  LABELS render
  TIMEOUT 300)
if(TARGET test_recon_sequence)
  target_compile_definitions(test_recon_sequence PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Neural SDF with pose refinement on the sphere scene (about a minute: label "slow").
host3r_add_test(recon_neural
  SOURCES neural_sdf_test.cpp
  DEPS host3r_recon_testing host3r::eval
  LABELS slow
  TIMEOUT 600)
