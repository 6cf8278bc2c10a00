host3r_add_library(eval
  SOURCES
    convex_hull.cpp
    ho3d.cpp
    icp.cpp
    mesh_sampling.cpp
    nearest_neighbors.cpp
    oriented_box.cpp
    pose_file.cpp
    pose_metrics.cpp
    recon_metrics.cpp
    showme.cpp
    similarity.cpp
  DEPS host3r::core_util Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS nanoflann::nanoflann OpenMP::OpenMP_CXX)

host3r_add_test(eval
  SOURCES
    pose_metrics_test.cpp
    readers_test.cpp
    recon_metrics_test.cpp
  DEPS host3r::eval)
