host3r_add_library(core_io
  SOURCES
    config.cpp
    dtype.cpp
    exr.cpp
    hdf5.cpp
    image.cpp
    mapped_file.cpp
    mesh_io.cpp
    npy.cpp
    safetensors.cpp
    zip.cpp
  DEPS host3r::core_util host3r_hdf5 yaml-cpp nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE_DEPS OpenImageIO::OpenImageIO OpenEXR::OpenEXR assimp::assimp ZLIB::ZLIB)
