# One folder per module's benchmarks.
foreach(sub render nn nn_model datagen infer eval train recon)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
