host3r_add_library(eval
  SOURCES
    pose_file.cpp
    pose_metrics.cpp
    similarity.cpp
  DEPS host3r::core_util Eigen3::Eigen nlohmann_json::nlohmann_json)

host3r_add_test(eval
  SOURCES
    pose_metrics_test.cpp
  DEPS host3r::eval)
