# One folder per module's benchmarks.
foreach(sub render nn nn_model datagen infer eval train recon)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# The recipe study's paired comparison (bench/recipes/paired_pairs.py: standard library only).
if(HOST3R_BUILD_TESTS)
  add_test(NAME bench_paired_pairs COMMAND /usr/bin/python3 -m unittest -v paired_pairs_test
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/recipes)
  set_tests_properties(bench_paired_pairs PROPERTIES LABELS "unit" TIMEOUT 60 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
