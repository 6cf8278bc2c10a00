# Every external dependency is found here, once. Packages: scripts/deps.
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(assimp REQUIRED)
find_package(nanoflann REQUIRED)
if(HOST3R_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(HOST3R_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# HDF5 ships no imported target on Debian 12: make one.
if(NOT TARGET host3r_hdf5)
  add_library(host3r_hdf5 INTERFACE)
  target_include_directories(host3r_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(host3r_hdf5 INTERFACE ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
  target_compile_definitions(host3r_hdf5 INTERFACE ${HDF5_DEFINITIONS})
endif()

# Headless OpenGL for render/: EGL + libepoxy (GL entry points), via pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)

# OpenBLAS (cblas + openblas_set_num_threads) for the nn module's GEMMs.
pkg_check_modules(HOST3R_OPENBLAS REQUIRED IMPORTED_TARGET openblas)
if(NOT TARGET host3r_openblas)
  add_library(host3r_openblas INTERFACE)
  target_link_libraries(host3r_openblas INTERFACE PkgConfig::HOST3R_OPENBLAS)
endif()
# infer/: PnP RANSAC (OpenCV calib3d) and the Shonan certificate's eigenvalue (Spectra).
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
find_package(Spectra 1.0 REQUIRED NO_MODULE)
# train/: data-parallel training (`mpirun -np K host3r train`); optional, OpenMPI on Debian.
find_package(MPI COMPONENTS C)
# infer/: video input through Debian's FFmpeg libraries.
pkg_check_modules(HOST3R_LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
