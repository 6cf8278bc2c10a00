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
  DEPS host3r::core_util host3r::core_io Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(host3r_datagen PRIVATE HOST3R_DATAGEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

host3r_add_test(datagen
  SOURCES
    hand_model_test.cpp
    open_hand_test.cpp
    mano_model_test.cpp
    objects_test.cpp
    mesh_sdf_test.cpp
  DEPS host3r::datagen
  TIMEOUT 120)

# Grasp synthesis, including the acceptance check on the procedural set (a few seconds).
host3r_add_test(datagen_grasp
  SOURCES grasp_test.cpp
  DEPS host3r::datagen
  LABELS slow
  TIMEOUT 300)
