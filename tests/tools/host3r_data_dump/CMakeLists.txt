# C++ side of the host3r_data cross-check (python/tests): analytic shards, and the C++ reader's
# arrays and the trainer's pairs dumped as .npy.
add_executable(host3r_data_dump host3r_data_dump.cpp)
target_compile_options(host3r_data_dump PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
target_link_libraries(host3r_data_dump PRIVATE host3r::train host3r::train_testing host3r::datagen_mv host3r::core_io
                      nlohmann_json::nlohmann_json)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(host3r_data_dump PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
