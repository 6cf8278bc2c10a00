#pragma once
// Human-readable summaries of the files the project reads and writes, for `host3r inspect`:
// .safetensors, .h5/.hdf5, .npy, .npz, .exr, torch zip checkpoints (.pth .pt .ckpt), images (.png .jpg .jpeg .tif .tiff .bmp .hdr),
// meshes (.obj .ply .stl .off .glb .gltf .fbx .dae). Names, shapes, dtypes, attributes and
// metadata; with stats, min/max/mean (and the count of NaN/inf) of every numeric array.
#include <string>

#include "core/util/fs.h"

namespace host3r::core {

struct InspectOptions {
  bool stats = false;
  int max_items = 200;  // per group / file; the rest are counted, not listed
};

// Throws InputError for unknown extensions (listing the known ones) and unreadable files.
std::string inspect_file(const fs::path& path, const InspectOptions& options = {});

}  // namespace host3r::core
