host3r_add_library(core_util
  SOURCES
    util/check.cpp
    util/fs.cpp
    util/log.cpp
    util/progress.cpp
    util/rng.cpp
    util/timer.cpp
  DEPS fmt::fmt spdlog::spdlog Threads::Threads)

host3r_add_test(core_util
  SOURCES
    util/check_test.cpp
    util/fs_test.cpp
    util/progress_test.cpp
    util/rng_test.cpp
  DEPS host3r::core_util)

add_subdirectory(io)
