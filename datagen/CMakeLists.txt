host3r_add_library(datagen
  SOURCES
    hand_model.cpp
    open_hand.cpp
    mano_model.cpp
    npz_lite.cpp
    mesh_checks.cpp
    objects.cpp
  DEPS host3r::core_util Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json ZLIB::ZLIB)
target_compile_definitions(host3r_datagen PRIVATE HOST3R_DATAGEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

host3r_add_test(datagen
  SOURCES
    hand_model_test.cpp
    open_hand_test.cpp
    mano_model_test.cpp
    objects_test.cpp
  DEPS host3r::datagen ZLIB::ZLIB
  TIMEOUT 120)
