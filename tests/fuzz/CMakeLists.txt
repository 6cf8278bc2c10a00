# Fuzz targets of the readers (README.md here). Two builds of the same sources:
#  - HOST3R_FUZZ=ON (preset `fuzz`, clang): fuzz_<target> linked with libFuzzer, ASan and UBSan,
#    run by tests/fuzz/run.sh for a bounded time each on the corpus;
#  - otherwise (default and sanitizer presets): fuzz_<target>_replay runs every file of
#    corpus/<target> through the target once, as ctest fuzz_replay_<target> (label unit, so the
#    sanitizer pass replays them under ASan + UBSan too).
set(HOST3R_FUZZ_TARGETS safetensors pickle torch npy npz poses_json config hdf5 shard image exr mesh)
# Sources a target needs beyond core_io: the shard reader (and the lighting defaults of the
# scene struct it fills) compiled into its target alone, as its library datagen_mv would bring
# the renderer and EGL into the fuzz build.
set(HOST3R_FUZZ_SOURCES_shard ${PROJECT_SOURCE_DIR}/datagen/mv_shard.cpp ${PROJECT_SOURCE_DIR}/render/lighting.cpp)
if(HOST3R_FUZZ)
  add_custom_target(fuzz_targets)
endif()
foreach(t IN LISTS HOST3R_FUZZ_TARGETS)
  if(HOST3R_FUZZ)
    set(exe fuzz_${t})
    add_executable(${exe} ${t}.cpp ${HOST3R_FUZZ_SOURCES_${t}})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_targets ${exe})
  else()
    set(exe fuzz_${t}_replay)
    add_executable(${exe} ${t}.cpp ${HOST3R_FUZZ_SOURCES_${t}} replay_main.cpp)
    add_test(NAME fuzz_replay_${t} COMMAND ${exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    # Under ASan as in production: a malloc of an impossible size returns null (libhdf5 asks for
    # sizes read from corrupt files and reports the failure), and the third-party leaks of
    # lsan.supp are not ours.
    set_tests_properties(fuzz_replay_${t} PROPERTIES LABELS "unit;fuzz" TIMEOUT 120 ENVIRONMENT
      "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=1;LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
  target_compile_options(${exe} PRIVATE ${HOST3R_WARNINGS} ${HOST3R_ARCH_FLAGS})
  target_link_libraries(${exe} PRIVATE host3r::core_io)
endforeach()
