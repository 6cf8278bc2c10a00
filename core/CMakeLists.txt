host3r_add_library(core_util
  SOURCES
    util/check.cpp
    util/fs.cpp
    util/log.cpp
    util/progress.cpp
    util/rng.cpp
    util/stats.cpp
    util/svg_plot.cpp
    util/timer.cpp
  DEPS fmt::fmt spdlog::spdlog Threads::Threads)

host3r_add_test(core_util
  SOURCES
    util/check_test.cpp
    util/fs_test.cpp
    util/progress_test.cpp
    util/rng_test.cpp
    util/stats_test.cpp
  DEPS host3r::core_util)

host3r_add_library(core_geometry
  SOURCES
    geometry/camera.cpp
    geometry/nearest_neighbors.cpp
    geometry/pointmap.cpp
    geometry/rigid3.cpp
    geometry/so3.cpp
    geometry/umeyama.cpp
  DEPS host3r::core_util Eigen3::Eigen
  PRIVATE_DEPS nanoflann::nanoflann OpenMP::OpenMP_CXX)

host3r_add_test(core_geometry
  SOURCES
    geometry/camera_test.cpp
    geometry/pointmap_test.cpp
    geometry/rigid3_test.cpp
    geometry/so3_test.cpp
    geometry/umeyama_test.cpp
  DEPS host3r::core_geometry)

add_subdirectory(io)
