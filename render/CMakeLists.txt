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
