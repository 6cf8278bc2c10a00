#pragma once
// `host3r infer` as a library call (cli/cmd_infer.cpp parses the flags into InferCommand):
// frames (folder or video) -> preprocessing -> pointmaps (network, or ground-truth depth with
// --pointmaps-from-depth) -> run_inference (infer/pipeline.h) -> the output folder
// (infer/infer_outputs.h) + OUT/infer.json (resolved options, source, timings per stage in
// seconds, peak RSS, failed frame ids, rotation certificate, edge counts).
//
// Weights: a safetensors file loadable by nn/model/weight_io.h. Its model config comes from
// the metadata key "host3r.model_config" (YAML text of nn::PointmapNetConfig) unless
// model_config names a YAML file (which then wins); nn::read_model_config_metadata reads it.
//
// Ground-truth mode (depth_dir set, weights unused): depth_dir is a datagen sequence folder
// (depth/, intrinsics.json, poses.json) or its depth/ subfolder (the two json files then sit
// in its parent). The frames keep their size (the depth's), pointmaps are computed from depth,
// intrinsics and GT poses (infer/pointmap_source.h DepthPointmaps) and the principal point is
// the GT one; everything else is the network pipeline unchanged.
//
// Hand-object crop (network mode, crop = "hand-object", the default, with masks): every frame is
// cropped to one rectangle centred on the image centre - so the principal point stays at the
// centre, the network's convention - just large enough that the union of all frames' masks
// lies in its inner (1 - crop_margin) part, with the network input's aspect; the crop then goes
// through nn::prepare_image as a whole frame would. The hand-object thus covers many more
// patches (the trainer's data.crop = hand_object draws the same kind of crop), and poses are
// unchanged by it (a centred crop and a rescale change only the focal). OUT/infer.json records
// the rectangle; the output images and intrinsics are those of the network input.
//
// Known focal (focal_px > 0): the calibrated focal of the input frames, scaled by the
// preprocessing resize (x axis: resized width / frame width after the crop) into
// options.known_focal; the principal point stays the image centre.
#include "core/util/fs.h"
#include "infer/pipeline.h"
#include "nn/model/pointmap_config.h"

#include <optional>
#include <string>

namespace host3r::infer {

struct InferCommand {
  core::fs::path frames;        // image folder or video file
  core::fs::path masks;         // optional mask folder
  core::fs::path weights;       // safetensors (network mode)
  core::fs::path model_config;  // optional YAML overriding the metadata
  core::fs::path depth_dir;     // ground-truth mode
  core::fs::path out;
  int num_frames = 60;
  // "auto": similar:10 with the network (encoder features choose the pairs before the pair
  // forwards; chosen on the tuning sequences, infer/README.md), all with --pointmaps-from-depth
  // (no features); or all | window:K | knn:K | similar:K | ladder:K.
  std::string pairs = "auto";
  std::string crop = "hand-object";  // "hand-object" (used when masks are given) or "full"
  double crop_margin = 0.1;
  double focal_px = 0.0;  // > 0: the camera's known focal in pixels of the input frames (no
                          // estimation; carried through the crop and resize to the network input)
  bool encoder_reuse = true;  // network mode: each frame encoded once (infer/pointmap_source.h)
  // GEMM backend of the network (nn/autograd/gemm.h): auto (HOST3R_GEMM, else float32 AVX-512) |
  // avx512 | avx512_bf16 (inputs rounded to bfloat16, float32 accumulation) | openblas.
  std::string gemm = "auto";
  // Direct photometric refinement of the close pairs (infer/photometric.h, options.photometric):
  // "auto" = on with the network (chosen on the tuning sequences, infer/README.md), off with
  // --pointmaps-from-depth (exact already); "on" | "off".
  std::string photometric = "auto";
  InferOptions options;
};

// The hand-object crop rectangle of a frames x (W x H) sequence (source pixels).
struct CropRect {
  int x = 0, y = 0, width = 0, height = 0;
  bool full = true;      // the whole frame: no crop applies
  bool clipped = false;  // the masks' union reaches past the rectangle (it is the largest that fits)
};
// Union of the masks' non-zero pixels about (W/2, H/2) -> the smallest centred rectangle with
// the aspect net_w : net_h that keeps it in the inner (1 - margin) part; its sides are whole
// multiples of net_w / g and net_h / g (g = gcd) and W - width, H - height are even, so the
// rectangle is exactly centred and nn::prepare_image brings it to the network size without a
// further crop. When no such rectangle fits, the largest centred one inside the frame, with
// clipped = true (training's crops are cut the same way: train/pair_data.cpp). full = true when
// no mask pixel exists or the rectangle is the whole frame. `host3r infer` passes the training
// crops' aspect (4:3, or 3:4 for portrait frames), not the frame's.
CropRect hand_object_crop(const std::vector<const core::ImageU8*>& masks, int width, int height, int net_w,
                          int net_h, double margin);

// Runs the whole command; returns the pipeline result (also written to command.out).
InferResult run_infer_command(const InferCommand& command);

}  // namespace host3r::infer
