#include "infer/run_infer.h"

#include "core/io/json.h"
#include "core/io/config.h"
#include "core/io/exr.h"
#include "core/io/image.h"
#include "core/io/safetensors.h"
#include "core/util/check.h"
#include "core/util/log.h"
#include "core/util/timer.h"
#include "core/io/pose_file.h"
#include "infer/frame_source.h"
#include "infer/infer_outputs.h"
#include "nn/autograd/gemm.h"
#include "nn/model/preprocess.h"
#include "nn/model/weight_io.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <numeric>

namespace host3r::infer {

namespace fs = core::fs;

using nlohmann::json;

namespace {
// The mask through the geometry of nn::prepare_image (resize, centre crop), sampled nearest so
// it stays binary.
core::ImageU8 prepare_mask(const core::ImageU8& mask, const nn::PointmapNetConfig& config) {
  const nn::PrepareGeometry g = nn::prepare_geometry(mask.width, mask.height, config);
  core::ImageU8 out(g.width, g.height, 1);
  for (int y = 0; y < g.height; ++y) {
    const int sy = std::min(mask.height - 1, static_cast<int>((y + g.top + 0.5) * mask.height / g.resized_height));
    for (int x = 0; x < g.width; ++x) {
      const int sx = std::min(mask.width - 1, static_cast<int>((x + g.left + 0.5) * mask.width / g.resized_width));
      out.at(x, y) = mask.at(sx, sy) ? 255 : 0;
    }
  }
  return out;
}

struct GroundTruth {
  std::vector<std::vector<float>> depths;
  std::vector<core::PinholeCamera> cameras;
  std::vector<core::Rigid3d> cam_from_world;
};

GroundTruth load_ground_truth(const fs::path& dir_in, const std::vector<InputFrame>& frames) {
  fs::path depth_dir = dir_in, root = dir_in;
  if (fs::is_directory(dir_in / "depth")) depth_dir = dir_in / "depth";
  else root = dir_in.parent_path();
  const fs::path intr_path = root / "intrinsics.json", poses_path = root / "poses.json";
  if (!fs::exists(intr_path)) core::throw_input_error("{}: missing (needed by --pointmaps-from-depth)", intr_path.string());
  if (!fs::exists(poses_path)) core::throw_input_error("{}: missing (needed by --pointmaps-from-depth)", poses_path.string());
  const json intr = core::read_json_file(intr_path);
  core::PinholeCamera cam;
  try {
    cam.width = intr.at("width").get<int>();
    cam.height = intr.at("height").get<int>();
    cam.fx = intr.at("fx").get<double>();
    cam.fy = intr.at("fy").get<double>();
    cam.cx = intr.at("cx").get<double>();
    cam.cy = intr.at("cy").get<double>();
  } catch (const json::exception& e) {
    core::throw_input_error("{}: expected width, height, fx, fy, cx, cy: {}", intr_path.string(), e.what());
  }
  cam.check(intr_path.string());
  std::map<int64_t, Eigen::Matrix4d> poses;
  for (const core::FramePose& p : core::read_poses_json(poses_path)) poses[p.id] = p.world_from_cam;
  std::map<int64_t, fs::path> depth_files;
  for (auto& [id, p] : list_numbered_files(depth_dir)) depth_files.emplace(id, p);
  GroundTruth gt;
  for (const InputFrame& f : frames) {
    auto d = depth_files.find(f.id);
    if (d == depth_files.end()) core::throw_input_error("{}: no depth for frame {}", depth_dir.string(), f.id);
    auto p = poses.find(f.id);
    if (p == poses.end()) core::throw_input_error("{}: no pose for frame {}", poses_path.string(), f.id);
    int w = 0, h = 0;
    gt.depths.push_back(core::read_depth_exr(d->second, &w, &h));
    if (w != cam.width || h != cam.height || f.rgb.width != w || f.rgb.height != h)
      core::throw_input_error("{}: depth is {}x{}, intrinsics {}x{}, frame {} is {}x{}", d->second.string(), w, h,
                              cam.width, cam.height, f.id, f.rgb.width, f.rgb.height);
    gt.cameras.push_back(cam);
    const Eigen::Matrix4d wc = p->second;
    gt.cam_from_world.push_back(core::Rigid3d(wc.topLeftCorner<3, 3>(), wc.topRightCorner<3, 1>()).inverse());
  }
  return gt;
}

const char* selection_name(PairSelection s) {
  switch (s) {
    case PairSelection::kComplete: return "all";
    case PairSelection::kWindow: return "window";
    case PairSelection::kNearest: return "knn";
    case PairSelection::kSimilar: return "similar";
    case PairSelection::kLadder: return "ladder";
  }
  return "?";
}
}  // namespace

CropRect hand_object_crop(const std::vector<const core::ImageU8*>& masks, int width, int height, int net_w,
                          int net_h, double margin) {
  CropRect r{0, 0, width, height, true};
  HOST3R_CHECK(width > 0 && height > 0 && net_w > 0 && net_h > 0 && margin >= 0 && margin < 1);
  double ex = 0, ey = 0;
  bool any = false;
  for (const core::ImageU8* m : masks) {
    if (m == nullptr || m->empty()) continue;
    if (m->width != width || m->height != height)
      core::throw_input_error("mask is {}x{}, frames are {}x{}", m->width, m->height, width, height);
    const core::PixelExtent e =
        core::pixel_extent_about(width, height, 0.5 * width, 0.5 * height, [&](int x, int y) { return m->at(x, y) != 0; });
    any = any || e.any;
    ex = std::max(ex, e.x);
    ey = std::max(ey, e.y);
  }
  if (!any) return r;
  const int g = std::gcd(net_w, net_h);
  const int uw = net_w / g, uh = net_h / g;
  const double need_w = 2.0 * ex / (1.0 - margin), need_h = 2.0 * ey / (1.0 - margin);
  const int m_fit = std::min(width / uw, height / uh);  // the largest rectangle inside the frame
  const int m_need = std::max(1, int(std::ceil(std::max(need_w / uw, need_h / uh))));
  const auto centred = [&](int m) {
    const int w = m * uw, h = m * uh;
    return (width - w) % 2 == 0 && (height - h) % 2 == 0;
  };
  // The smallest rectangle that holds the union; when none fits, the largest inside the frame
  // (the hand-object is then cut at the frame's short sides, as training's crops cut it).
  const auto rect = [&](int m, bool clipped) {
    if (m * uw == width && m * uh == height) return CropRect{0, 0, width, height, true, clipped};
    return CropRect{(width - m * uw) / 2, (height - m * uh) / 2, m * uw, m * uh, false, clipped};
  };
  for (int m = m_need; m <= m_fit; ++m)
    if (centred(m)) return rect(m, false);
  for (int m = std::min(m_need - 1, m_fit); m >= 1; --m)
    if (centred(m)) return rect(m, true);
  r.clipped = true;
  return r;
}

namespace {

void check_command(const InferCommand& command) {
  nn::parse_crop_mode(command.crop, "--crop");
  if (!(command.crop_margin >= 0.0 && command.crop_margin < 0.9))
    core::throw_input_error("--crop-margin must be in [0, 0.9), got {}", command.crop_margin);
  if (!(command.focal_px >= 0.0 && std::isfinite(command.focal_px)))
    core::throw_input_error("--focal must be a focal in pixels > 0 (or 0 to estimate it), got {}", command.focal_px);
}

// The frames as the pointmap source sees them, and the source.
struct Prepared {
  std::vector<int64_t> ids;
  std::vector<core::ImageU8> images, masks_img;
  std::unique_ptr<nn::PointmapNet> net;
  std::unique_ptr<PointmapSource> source;
  json source_json;
  CropRect crop;
  double net_from_frame = 1.0;  // pixel scale of the preprocessing (input frame -> network input)
};

// --pointmaps-from-depth: the frames as they are, pointmaps from the sequence's GT depth.
Prepared prepare_ground_truth(const InferCommand& command, std::vector<InputFrame>& frames) {
  Prepared p;
  GroundTruth gt = load_ground_truth(command.depth_dir, frames);
  for (InputFrame& f : frames) {
    p.ids.push_back(f.id);
    p.images.push_back(f.rgb);
    p.masks_img.push_back(f.mask);
  }
  p.source = std::make_unique<DepthPointmaps>(std::move(gt.depths), std::move(gt.cameras), std::move(gt.cam_from_world));
  p.source_json = {{"kind", "ground-truth depth"}, {"dir", command.depth_dir.string()}};
  return p;
}

// The network: its config and weights, the hand-object crop, each frame preprocessed.
Prepared prepare_network(const InferCommand& command, std::vector<InputFrame>& frames) {
  Prepared p;
  if (command.weights.empty()) core::throw_input_error("--weights is required (or --pointmaps-from-depth)");
  nn::PointmapNetConfig config;
  std::string config_from;
  if (!command.model_config.empty()) {
    config = core::load_config<nn::PointmapNetConfig>(command.model_config);
    config_from = command.model_config.string();
  } else if (auto meta = nn::read_model_config_metadata(command.weights)) {
    config = *meta;
    config_from = command.weights.string() + " (metadata host3r.model_config)";
  } else {
    core::throw_input_error("{}: no 'host3r.model_config' metadata; pass --model-config YAML",
                            command.weights.string());
  }
  p.net = std::make_unique<nn::PointmapNet>(config);
  nn::load_weights(*p.net, command.weights);
  if (nn::parse_crop_mode(command.crop, "--crop") == nn::CropMode::kHandObject) {
    std::vector<const core::ImageU8*> mask_ptrs;
    for (const InputFrame& f : frames) {
      if (f.rgb.width != frames.front().rgb.width || f.rgb.height != frames.front().rgb.height)
        core::throw_input_error("{}: frame {} is {}x{}, frame {} {}x{}: frames must share one size",
                                command.frames.string(), f.id, f.rgb.width, f.rgb.height, frames.front().id,
                                frames.front().rgb.width, frames.front().rgb.height);
      mask_ptrs.push_back(&f.mask);
    }
    // The crop has the aspect of the training crops (data.resolutions 4:3 landscape, 3:4
    // portrait), whatever the frames' own (a 16:9 video would otherwise reach the network at
    // 2:1, a token grid it never saw).
    const int fw = frames.front().rgb.width, fh = frames.front().rgb.height;
    p.crop = hand_object_crop(mask_ptrs, fw, fh, fw >= fh ? 4 : 3, fw >= fh ? 3 : 4, command.crop_margin);
    const std::string clipped = p.crop.clipped ? "; the masks' union reaches past it, cut as in training" : "";
    if (p.crop.full)
      HOST3R_LOG_INFO("infer: no hand-object crop ({}{})", command.masks.empty() ? "no masks" : "the whole frame",
                      clipped);
    else
      HOST3R_LOG_INFO("infer: hand-object crop {}x{} at ({}, {}) of {}x{}{}", p.crop.width, p.crop.height, p.crop.x,
                      p.crop.y, fw, fh, clipped);
  }
  const int input_w = p.crop.full ? frames.front().rgb.width : p.crop.width;
  const int input_h = p.crop.full ? frames.front().rgb.height : p.crop.height;
  p.net_from_frame = double(nn::prepare_geometry(input_w, input_h, config).resized_width) / input_w;
  for (InputFrame& f : frames) {
    p.ids.push_back(f.id);
    if (!p.crop.full) {
      f.rgb = core::crop_image(f.rgb, p.crop.x, p.crop.y, p.crop.width, p.crop.height);
      if (!f.mask.empty()) f.mask = core::crop_image(f.mask, p.crop.x, p.crop.y, p.crop.width, p.crop.height);
    }
    p.images.push_back(nn::prepare_image(f.rgb, config));
    if (p.images.back().width != p.images.front().width || p.images.back().height != p.images.front().height)
      core::throw_input_error("frame {} is {}x{} after preprocessing, frame {} {}x{}: frames must share one size",
                              f.id, p.images.back().width, p.images.back().height, p.ids.front(), p.images.front().width,
                              p.images.front().height);
    p.masks_img.push_back(f.mask.empty() ? core::ImageU8() : prepare_mask(f.mask, config));
  }
  p.source = std::make_unique<NetworkPointmaps>(*p.net, p.images, command.encoder_reuse);
  p.source_json = {{"kind", "network"}, {"weights", command.weights.string()}, {"model_config", config_from},
                 {"model", core::config_to_yaml(config)}};
  return p;
}

json infer_json(const InferCommand& command, const InferOptions& options, const Prepared& prepared,
                const InferResult& result, const std::vector<std::pair<std::string, double>>& timings) {
  const std::vector<int64_t>& ids = prepared.ids;
  const CropRect& crop = prepared.crop;
  json timing = json::object();
  for (auto& [name, s] : timings) timing[name] = s;
  json failed = json::array();
  for (int f : result.failed) failed.push_back(ids[f]);
  int kept = 0;
  for (const EdgeRecord& e : result.edges) kept += e.kept;
  const GlobalPoseResult& g = result.global;
  return {
      {"format", "host3r.infer"},
      {"options",
       {{"frames", command.frames.string()},
        {"masks", command.masks.string()},
        {"num_frames", command.num_frames},
        {"pairs", command.pairs},
        {"crop", command.crop},
        {"crop_margin", command.crop_margin},
        {"pair_selection", selection_name(options.pairs)},
        {"pair_k", options.pair_k},
        {"direction", edge_direction_name(options.direction)},
        {"relative_pose", relative_pose_name(options.relative_pose)},
        {"rotation_gain", options.rotation_gain},
        {"photometric", options.photometric},
        {"photometric_max_deg", options.photometric_max_deg},
        {"encoder_reuse", command.encoder_reuse},
        {"gemm", nn::gemm_backend_name(nn::gemm_backend())},
        {"shared_focal", options.shared_focal},
        {"focal_px", command.focal_px},
        {"known_focal_network_px", options.known_focal},
        {"batch_size", options.batch_size},
        {"pnp", {{"confidence_threshold", options.pnp.confidence_threshold},
                 {"confidence_quantile", options.pnp.confidence_quantile},
                 {"reprojection_px", options.pnp.reprojection_px},
                 {"max_iterations", options.pnp.max_iterations},
                 {"ransac_confidence", options.pnp.ransac_confidence},
                 {"max_correspondences", options.pnp.max_correspondences},
                 {"seed", options.pnp.seed}}},
        {"edge_filter", {{"min_inliers", options.filter.min_inliers},
                         {"min_inlier_ratio", options.filter.min_inlier_ratio},
                         {"min_mean_confidence", options.filter.min_mean_confidence},
                         {"relative_confidence", options.relative_confidence}}},
        {"rotation", {{"robust", robust_kernel_name(options.global.rotation.robust)},
                      {"shonan", options.global.rotation.shonan}}},
        {"translation", {{"scale", translation_scale_name(options.global.translation.scale)},
                         {"robust", robust_kernel_name(options.global.translation.robust)}}}}},
      {"source", prepared.source_json},
      {"crop", crop.full ? json(nullptr)
                         : json{{"x", crop.x}, {"y", crop.y}, {"width", crop.width}, {"height", crop.height},
                                {"clipped", crop.clipped}}},
      {"size", {result.width, result.height}},
      {"frames", ids.size()},
      {"posed_frames", ids.size() - result.failed.size()},
      {"failed", failed},
      {"edges", {{"measured", result.edges.size()}, {"kept", kept}}},
      {"translation_fallback", result.global.translation_fallback},
      {"rotation_certificate",
       {{"run", g.rotation.shonan_run},
        {"certified", g.rotation.shonan.certified},
        {"lambda_min", g.rotation.shonan.lambda_min},
        {"p", g.rotation.shonan.p}}},
      {"timings_s", timing},
      {"peak_rss_bytes", core::peak_rss_bytes()}};
}

}  // namespace

InferResult run_infer_command(const InferCommand& command) {
  core::Timer total;
  InferOptions options = command.options;
  const std::string pairs = command.pairs != "auto" ? command.pairs : command.depth_dir.empty() ? "similar:10" : "all";
  parse_pair_selection(pairs, options.pairs, options.pair_k);
  if (command.photometric != "auto" && command.photometric != "on" && command.photometric != "off")
    core::throw_input_error("--photometric: expected auto, on or off, got '{}'", command.photometric);
  options.photometric = command.photometric == "auto" ? command.depth_dir.empty() : command.photometric == "on";
  options.check();
  check_command(command);
  // The backend for the whole command, restored at exit (the process may run further work).
  std::optional<nn::ScopedGemmBackend> gemm;
  if (command.gemm != "auto") gemm.emplace(nn::parse_gemm_backend(command.gemm, "--gemm"));
  std::vector<std::pair<std::string, double>> timings;
  core::Timer t;
  std::vector<InputFrame> frames = load_frames(command.frames, command.masks, command.num_frames);
  if (frames.empty()) core::throw_input_error("{}: no frames", command.frames.string());
  if (frames.size() < 2)
    core::throw_input_error("{}: 1 frame; relative poses need at least 2 (--num-frames {})", command.frames.string(),
                            command.num_frames);
  timings.emplace_back("load_frames", t.seconds());
  HOST3R_LOG_INFO("infer: {} frames from {}", frames.size(), command.frames.string());

  t.reset();
  Prepared prepared =
      command.depth_dir.empty() ? prepare_network(command, frames) : prepare_ground_truth(command, frames);
  std::vector<std::vector<uint8_t>> masks(frames.size());
  for (size_t f = 0; f < frames.size(); ++f)
    if (!prepared.masks_img[f].empty()) masks[f] = prepared.masks_img[f].data;
  frames.clear();
  timings.emplace_back("prepare", t.seconds());

  if (command.focal_px > 0.0) {
    options.known_focal = command.focal_px * prepared.net_from_frame;
    HOST3R_LOG_INFO("infer: known focal {:.2f} px ({:.2f} px of the network input)", command.focal_px,
                    options.known_focal);
  }
  InferResult result = run_inference(*prepared.source, masks, options, prepared.images);
  timings.insert(timings.end(), result.timings.begin(), result.timings.end());
  t.reset();
  bool any_mask = false;
  for (const auto& m : prepared.masks_img) any_mask = any_mask || !m.empty();
  write_infer_outputs(command.out, prepared.ids, prepared.images,
                      any_mask ? prepared.masks_img : std::vector<core::ImageU8>{}, result);
  timings.emplace_back("write_outputs", t.seconds());
  timings.emplace_back("total", total.seconds());
  const json info = infer_json(command, options, prepared, result, timings);
  core::write_file_atomic(command.out / "infer.json", std::string_view(info.dump(2)));
  int kept = 0;
  for (const EdgeRecord& e : result.edges) kept += e.kept;
  const size_t n = prepared.ids.size();
  HOST3R_LOG_INFO("infer: {} of {} frames posed, {} of {} edges kept, {:.1f} s -> {}", n - result.failed.size(), n,
                  kept, result.edges.size(), total.seconds(), command.out.string());
  return result;
}

}  // namespace host3r::infer
