host3r_add_library(core_io
  SOURCES
    config.cpp
    dtype.cpp
    exr.cpp
    hdf5.cpp
    image.cpp
    inspect.cpp
    json.cpp
    mapped_file.cpp
    mesh_io.cpp
    npy.cpp
    pickle.cpp
    pose_file.cpp
    safetensors.cpp
    zip.cpp
  DEPS host3r::core_util host3r::core_geometry host3r_hdf5 yaml-cpp nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE_DEPS OpenImageIO::OpenImageIO OpenEXR::OpenEXR assimp::assimp ZLIB::ZLIB)

host3r_add_test(core_io
  SOURCES
    config_test.cpp
    dtype_test.cpp
    hdf5_test.cpp
    image_test.cpp
    json_test.cpp
    inspect_test.cpp
    mesh_io_test.cpp
    npy_test.cpp
    pickle_test.cpp
    safetensors_test.cpp
  DEPS host3r::core_io OpenEXR::OpenEXR ZLIB::ZLIB
  TIMEOUT 120)

host3r_add_test(core_io_torch
  SOURCES torch_interop_test.cpp
  DEPS host3r::core_io
  LABELS torch
  TIMEOUT 300)
