host3r_add_library(datagen
  SOURCES
    hand_model.cpp
    open_hand.cpp
    mano_model.cpp
    mesh_checks.cpp
    objects.cpp
    mesh_sdf.cpp
    grasp.cpp
    grasp_set.cpp
    grasp_preview.cpp
    user_objects.cpp
  DEPS host3r::core_util host3r::core_io host3r::render Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(host3r_datagen PRIVATE HOST3R_DATAGEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

host3r_add_test(datagen
  SOURCES
    hand_model_test.cpp
    open_hand_test.cpp
    mano_model_test.cpp
    objects_test.cpp
    mesh_sdf_test.cpp
    user_objects_test.cpp
  DEPS host3r::datagen
  TIMEOUT 120)

# Grasp synthesis, including the acceptance check on the procedural set (a few seconds).
host3r_add_test(datagen_grasp
  SOURCES grasp_test.cpp
  DEPS host3r::datagen
  LABELS slow
  TIMEOUT 300)

# Renders a contact sheet off-screen (needs EGL: label "render", like render's own tests).
host3r_add_test(datagen_preview
  SOURCES grasp_preview_test.cpp
  DEPS host3r::datagen
  LABELS render
  TIMEOUT 120)
# --- Multi-View ObMan generator (scenes, shards, sequences): a separate library because it
# --- needs the renderer and the poses file, which the hand/object/grasp code does not.
host3r_add_library(datagen_mv
  SOURCES
    mv_obman.cpp
    mv_shard.cpp
    mv_generate.cpp
    mv_sequence.cpp
  DEPS host3r::datagen host3r::render host3r::core_io host3r::core_geometry Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

host3r_add_test(datagen_mv_config
  SOURCES mv_obman_config_test.cpp
  DEPS host3r::datagen_mv)

host3r_add_test(datagen_mv
  SOURCES mv_obman_test.cpp
  DEPS host3r::datagen_mv
  LABELS render
  TIMEOUT 300)
if(TARGET test_datagen_mv_config)
  target_compile_definitions(test_datagen_mv_config PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TARGET test_datagen_mv)
  target_compile_definitions(test_datagen_mv PRIVATE HOST3R_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# GCC 12 false (maybe-)uninitialized warnings inside Eigen's AVX-512 kernels (GCC bug 105593,
# fixed in GCC 13), as in infer/, train/ and eval/.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(host3r_datagen_mv PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
