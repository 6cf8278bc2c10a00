#pragma once
// Where the pairwise pointmaps of `host3r infer` come from:
//  - NetworkPointmaps: the pointmap network (nn::PointmapNet::infer), directed pairs batched;
//  - DepthPointmaps: ground truth (a datagen sequence's depth + intrinsics + poses), the
//    "upper bound of the geometry": the same pipeline fed exact pointmaps.
// A directed pair (a, b) gives view a's points in camera a and view b's points in camera a,
// each with a per-pixel confidence (>= 1, the network's 1 + exp(raw)).
#include "core/geometry/camera.h"
#include "core/geometry/pointmap.h"
#include "core/geometry/rigid3.h"
#include "core/io/image.h"
#include "infer/pair_pointmaps.h"
#include "nn/model/pointmap_net.h"

#include <Eigen/Core>

#include <optional>
#include <utility>
#include <vector>

namespace host3r::infer {

class PointmapSource {
 public:
  virtual ~PointmapSource() = default;
  virtual int width() const = 0;
  virtual int height() const = 0;
  // One result per directed pair (frame indices).
  virtual std::vector<PairPointmaps> predict(const std::vector<std::pair<int, int>>& pairs) = 0;
  // Principal point used for focal estimation and PnP: the network's convention is the image
  // centre (W/2, H/2) (infer/focal.h); ground truth supplies its own.
  virtual Eigen::Vector2d principal_point() const { return {0.5 * width(), 0.5 * height()}; }
  // Mask of the pixels a view's own pointmap may use for focal estimation (empty = all).
  virtual std::vector<uint8_t> focal_mask(int /*frame*/) const { return {}; }
  // A cheap per-frame feature for pair selection (--pairs similar:K), one vector per frame;
  // empty when the source has none.
  virtual std::vector<std::vector<float>> frame_features() { return {}; }
  // Whether the pipeline should keep the adjacent pairs' predictions from the focal stage for
  // the later stages (true: predicting again costs a network forward) or predict them again
  // when needed (false: ground-truth depth, cheap to recompute and 29 MB a directed pair at
  // 1280x720, 3.5 GB for the 118 adjacent directions of 60 frames).
  virtual bool keep_predictions() const { return true; }
  virtual const char* name() const = 0;
};

// Network pointmaps. `images` are the preprocessed frames (nn::prepare_image), all one size.
// With reuse_encoder (the default) each frame goes through the encoder once, the first time a
// pair needs it, and its encoder output serves every later pair (the decoders and heads are the
// pair-dependent part); the pointmaps are bit-identical to the per-pair forward. Memory: one
// [N, enc_dim] float tensor per frame (tiny at 128x96: 24 KB; ViT-L at 512x384: 3 MB).
class NetworkPointmaps final : public PointmapSource {
 public:
  NetworkPointmaps(const nn::PointmapNet& net, const std::vector<core::ImageU8>& images, bool reuse_encoder = true);
  int width() const override { return width_; }
  int height() const override { return height_; }
  std::vector<PairPointmaps> predict(const std::vector<std::pair<int, int>>& pairs) override;
  // Each frame's encoder output averaged over its tokens (the encoder runs once per frame; with
  // reuse_encoder those outputs then serve the pairs).
  std::vector<std::vector<float>> frame_features() override;
  const char* name() const override { return "network"; }

 private:
  const nn::PointmapNet& net_;
  std::vector<nn::Tensor> tensors_;  // [1, 3, H, W] per frame
  bool reuse_encoder_ = true;
  std::vector<nn::Tensor> encoded_;  // [1, N, E] per frame once encoded (reuse_encoder)
  int64_t grid_h_ = 0, grid_w_ = 0;
  int width_ = 0, height_ = 0;
  // Encodes the frames of `frames` not encoded yet, in one batch.
  void encode_missing(const std::vector<int>& frames);
};

// Ground-truth pointmaps from depth (metres, 0 = none), one camera and cam_from_world per
// frame: pts_a = depth_to_pointmap(a), pts_b_in_a = view b's points moved into camera a.
// Confidence: 10 where the depth is valid, 1 elsewhere (below any sensible threshold).
class DepthPointmaps final : public PointmapSource {
 public:
  DepthPointmaps(std::vector<std::vector<float>> depths, std::vector<core::PinholeCamera> cameras,
                 std::vector<core::Rigid3d> cam_from_world);
  int width() const override { return cameras_.front().width; }
  int height() const override { return cameras_.front().height; }
  std::vector<PairPointmaps> predict(const std::vector<std::pair<int, int>>& pairs) override;
  Eigen::Vector2d principal_point() const override { return {cameras_.front().cx, cameras_.front().cy}; }
  std::vector<uint8_t> focal_mask(int frame) const override { return valid_[frame]; }
  bool keep_predictions() const override { return false; }
  const char* name() const override { return "ground-truth depth"; }

 private:
  std::vector<core::Pointmap> own_;
  std::vector<std::vector<uint8_t>> valid_;
  std::vector<core::PinholeCamera> cameras_;
  std::vector<core::Rigid3d> cam_from_world_;
};

}  // namespace host3r::infer
