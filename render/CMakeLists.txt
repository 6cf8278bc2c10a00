host3r_add_library(render
  SOURCES
    egl_context.cpp
    gl_objects.cpp
    lighting.cpp
    preview.cpp
    projection.cpp
    renderer.cpp
    shaders.cpp
    shapes.cpp
  DEPS host3r::core_util host3r::core_geometry Eigen3::Eigen
  PRIVATE_DEPS host3r::core_io nlohmann_json::nlohmann_json PkgConfig::EPOXY PkgConfig::EGL)

host3r_add_test(render_projection
  SOURCES projection_test.cpp lighting_test.cpp shapes_test.cpp
  DEPS host3r::render)

host3r_add_test(render
  SOURCES
    testing/reference_raycaster.cpp
    renderer_test.cpp
  DEPS host3r::render
  LABELS render
  TIMEOUT 120)

if(HOST3R_BUILD_TESTS AND NOT HOST3R_UNIT_TESTS_ONLY)
  add_test(NAME render_cli COMMAND ${CMAKE_COMMAND} -DHOST3R=$<TARGET_FILE:host3r> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
           -P ${CMAKE_CURRENT_SOURCE_DIR}/cmd_render_test.cmake)
  set_tests_properties(render_cli PROPERTIES LABELS "render;cli" TIMEOUT 60)
endif()
