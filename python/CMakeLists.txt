# host3r_data (the shards from Python / PyTorch): its tests against the C++ reader and trainer,
# label "python" (they run with the Debian interpreter /usr/bin/python3 and its python3-h5py,
# python3-numpy, python3-torch, python3-yaml; a missing package fails the tests, it does not
# skip them). Not built in the sanitizer preset: the C++ side is a dump tool, nothing to check.
if(NOT HOST3R_BUILD_TESTS OR HOST3R_UNIT_TESTS_ONLY)
  return()
endif()
add_subdirectory(${PROJECT_SOURCE_DIR}/tests/tools/host3r_data_dump ${CMAKE_BINARY_DIR}/tests/tools/host3r_data_dump)

set(_fixture ${CMAKE_CURRENT_BINARY_DIR}/fixture)
set(_env "PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}:${CMAKE_CURRENT_SOURCE_DIR}/tests"
         "HOST3R_DATA_FIXTURE=${_fixture}" "HOST3R_DATA_DUMP=$<TARGET_FILE:host3r_data_dump>"
         "OMP_NUM_THREADS=1" "PYTHONDONTWRITEBYTECODE=1")
# Shards and the C++ side's dumps, rewritten on every run (a few seconds).
add_test(NAME host3r_data_fixture
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/fixture.py $<TARGET_FILE:host3r_data_dump> ${_fixture})
set_tests_properties(host3r_data_fixture PROPERTIES FIXTURES_SETUP host3r_data LABELS "python" TIMEOUT 120)
foreach(t rng reader pairs loader examples)
  add_test(NAME host3r_data_${t}
    COMMAND /usr/bin/python3 -m unittest -v test_${t}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(host3r_data_${t} PROPERTIES FIXTURES_REQUIRED host3r_data LABELS "python" TIMEOUT 120
    ENVIRONMENT "${_env}")
endforeach()
