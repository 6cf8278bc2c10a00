#pragma once
// Input frames of `host3r infer`: an image folder (any format OpenImageIO reads) or a video
// file (Debian's libavformat/libavcodec/libswscale), reduced to `num_frames` evenly spaced
// frames, plus optional hand-object masks from a folder.
//  - Image folder: the files whose stem ends in a decimal number (e.g. 0000000012.png,
//    frame_12.jpg) sorted by that number; the number is the frame id. Files without a number
//    are ignored; two files with the same number are an InputError.
//  - Video: frames in decoding order, id = 0-based frame index; pass 1 counts the video
//    stream's packets (no decoding), pass 2 decodes and keeps the selected indices.
//  - Selection: k = 0..n-1 -> index round(k (count - 1) / (n - 1)) (n = 1: the first frame);
//    n <= 0 or n >= count keeps every frame.
//  - Masks: the file in the mask folder with the same frame number (any extension), first
//    channel, non-zero = foreground; a selected frame without a mask file is an InputError.
#include "core/io/image.h"
#include "core/util/fs.h"

#include <cstdint>
#include <vector>

namespace host3r::infer {

struct InputFrame {
  int64_t id = 0;
  core::ImageU8 rgb;   // RGB, original size
  core::ImageU8 mask;  // 1 channel, 255 / 0; empty without masks
};

// Indices kept from `count` frames (ascending, unique).
std::vector<int> evenly_spaced_indices(int count, int num_frames);

// (id, path) of the numbered image files of a folder, sorted by id.
std::vector<std::pair<int64_t, core::fs::path>> list_numbered_files(const core::fs::path& dir);

bool is_video_file(const core::fs::path& path);

// Frames from a folder or a video file; masks from mask_dir when not empty.
std::vector<InputFrame> load_frames(const core::fs::path& frames, const core::fs::path& mask_dir, int num_frames);

// Video decoding (exposed for tests): the frames at the given 0-based indices, as RGB.
// `count` (optional) receives the number of frames in the video.
std::vector<core::ImageU8> read_video_frames(const core::fs::path& path, int num_frames,
                                             std::vector<int64_t>* ids = nullptr, int* count = nullptr);

}  // namespace host3r::infer
