#include "train/pair_data.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "train/correspondences.h"
#include "train/online_scenes.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/geometry/angles.h"
#include "core/geometry/rigid3.h"
#include "core/io/image.h"
#include "core/io/json.h"
#include "core/util/check.h"
#include "datagen/mv_shard.h"
#include "nn/model/preprocess.h"

namespace host3r::train {

namespace fs = std::filesystem;

namespace {
std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

void check_rotation_bin_weights(const std::vector<double>& weights, int rotation_bins, std::string_view key) {
  if (weights.empty()) return;
  if (int(weights.size()) != rotation_bins)
    core::throw_input_error("{} must have one weight per rotation bin ({}), got {}", key, rotation_bins, weights.size());
  double sum = 0.0;
  for (double w : weights) {
    if (!(w >= 0.0 && std::isfinite(w))) core::throw_input_error("{} must be finite and >= 0, got {}", key, w);
    sum += w;
  }
  if (!(sum > 0.0)) core::throw_input_error("{} must not all be 0", key);
}

void DataOptions::check() const {
  if (resolutions.empty()) core::throw_input_error("data.resolutions: at least one size is needed");
  for (const auto& r : resolutions)
    if (r[0] < 16 || r[1] < 16 || r[0] % 16 != 0 || r[1] % 16 != 0)
      core::throw_input_error("data.resolutions: sizes must be multiples of 16 (>= 16), got [{}, {}]", r[0], r[1]);
  if (matches_per_pair < 1) core::throw_input_error("data.matches_per_pair must be >= 1, got {}", matches_per_pair);
  if (match_cell < 0) core::throw_input_error("data.match_cell must be >= 0, got {}", match_cell);
  if (!(max_zoom >= 1.0 && max_zoom <= 4.0)) core::throw_input_error("data.max_zoom must be in [1, 4], got {}", max_zoom);
  nn::parse_crop_mode(crop, "data.crop");
  if (!(crop_margin >= 0.0 && crop_margin < 0.5))
    core::throw_input_error("data.crop_margin must be in [0, 0.5), got {}", crop_margin);
  if (!(min_covisibility >= 0.0 && min_covisibility <= 1.0))
    core::throw_input_error("data.min_covisibility must be in [0, 1], got {}", min_covisibility);
  if (!(covisibility_depth_tolerance > 0.0))
    core::throw_input_error("data.covisibility_depth_tolerance must be > 0, got {}", covisibility_depth_tolerance);
  if (max_pair_draws < 1) core::throw_input_error("data.max_pair_draws must be >= 1, got {}", max_pair_draws);
  if (!(max_rotation_deg > 0.0 && max_rotation_deg <= 180.0))
    core::throw_input_error("data.max_rotation_deg must be in (0, 180], got {}", max_rotation_deg);
  if (rotation_bins < 1 || occlusion_bins < 1)
    core::throw_input_error("data.rotation_bins and data.occlusion_bins must be >= 1, got {} and {}", rotation_bins,
                            occlusion_bins);
  check_rotation_bin_weights(rotation_bin_weights, rotation_bins, "data.rotation_bin_weights");
  for (double x : {brightness, contrast, saturation})
    if (!(x >= 0.0 && x < 1.0)) core::throw_input_error("data: colour jitter factors must be in [0, 1), got {}", x);
  if (!(hue >= 0.0 && hue <= 0.5)) core::throw_input_error("data.hue must be in [0, 0.5], got {}", hue);
  if (prefetch_batches < 1) core::throw_input_error("data.prefetch_batches must be >= 1, got {}", prefetch_batches);
  if (!(online_share >= 0.0 && online_share <= 1.0))
    core::throw_input_error("data.online_share must be in [0, 1], got {}", online_share);
  // data.online_config is checked where it is read (OnlineScenes), so that --set overrides may
  // name the share before the config.
  if (online_share > 0.0 && max_pair_draws > kOnlineScenesPerPair)
    core::throw_input_error("data.max_pair_draws must be <= {} with data.online_share > 0 (scene redraws per pair), got {}",
                            kOnlineScenesPerPair, max_pair_draws);
}

namespace {

// The sidecar of a shard written by `datagen generate` (shard_N.h5 -> shard_N.json), when present.
void check_against_sidecar(const fs::path& shard, bool verify_checksum) {
  fs::path side = shard;
  side.replace_extension(".json");
  if (!fs::exists(side)) return;
  const nlohmann::json j = core::read_json_file(side);
  if (!j.is_object() || !j.contains("bytes") || !j["bytes"].is_number_unsigned() || !j.contains("checksum") ||
      !j["checksum"].is_string())
    core::throw_input_error("{}: expected a shard sidecar with \"bytes\" and \"checksum\"", side.string());
  const uint64_t want = j["bytes"].get<uint64_t>(), got = fs::file_size(shard);
  if (got != want)
    core::throw_input_error("{}: {} bytes, but its sidecar {} records {} (truncated or replaced; `host3r datagen "
                            "generate` with the same --out rewrites it)",
                            shard.string(), got, side.filename().string(), want);
  if (!verify_checksum) return;
  const datagen::MvShardInfo info = datagen::verify_mv_shard(shard);
  const std::string hex = fmt::format("{:016x}", info.checksum);
  if (hex != j["checksum"].get<std::string>())
    core::throw_input_error("{}: content checksum {}, but its sidecar {} records {} (the data changed since it was "
                            "written)",
                            shard.string(), hex, side.filename().string(), j["checksum"].get<std::string>());
}

}  // namespace

SceneIndex::SceneIndex(const fs::path& dir, bool verify_checksums) {
  if (!fs::exists(dir)) core::throw_input_error("shard folder '{}' does not exist", dir.string());
  fs::path shard_dir = dir;
  if (fs::is_directory(dir / "shards")) shard_dir = dir / "shards";
  for (const auto& e : fs::directory_iterator(shard_dir))
    if (e.is_regular_file() && e.path().extension() == ".h5") paths_.push_back(e.path());
  std::sort(paths_.begin(), paths_.end());
  if (paths_.empty()) core::throw_input_error("{}: no shard files (*.h5)", shard_dir.string());
  std::lock_guard<std::mutex> lock(hdf5_mutex());
  for (size_t s = 0; s < paths_.size(); ++s) {
    check_against_sidecar(paths_[s], verify_checksums);
    auto reader = std::make_unique<datagen::MvShardReader>(paths_[s]);
    for (int64_t i = 0; i < reader->num_scenes(); ++i) {
      datagen::MvScene scene;
      try {
        scene = reader->read_scene(i, false);
      } catch (const std::exception& e) {
        core::throw_input_error("{}: scene {}: {}", paths_[s].string(), i, e.what());
      }
      SceneMeta m;
      m.shard = int(s);
      m.local = i;
      m.scene_id = int64_t(scene.spec.index);
      m.width = scene.spec.resolution[0];
      m.height = scene.spec.resolution[1];
      for (const auto& v : scene.views) {
        ViewMeta vm;
        vm.camera = v.camera;
        vm.cam_from_world = v.cam_from_world;
        vm.hand_visibility = v.hand_visibility;
        vm.object_visibility = v.object_visibility;
        m.views.push_back(vm);
      }
      if (m.views.size() >= 2) scenes_.push_back(std::move(m));
    }
    readers_.push_back(std::move(reader));
  }
  if (scenes_.empty()) core::throw_input_error("{}: no scene with at least two views", shard_dir.string());
}

SceneIndex::~SceneIndex() {
  std::lock_guard<std::mutex> lock(hdf5_mutex());
  readers_.clear();
}

int64_t SceneIndex::num_views() const {
  int64_t n = 0;
  for (const auto& s : scenes_) n += int64_t(s.views.size());
  return n;
}

datagen::MvView SceneIndex::read_view(int64_t scene, int view) const {
  HOST3R_CHECK(scene >= 0 && scene < int64_t(scenes_.size()));
  const SceneMeta& m = scenes_[size_t(scene)];
  std::lock_guard<std::mutex> lock(hdf5_mutex());
  datagen::MvView v;
  try {
    v = readers_[size_t(m.shard)]->read_view(m.local, view);
  } catch (const std::exception& e) {
    core::throw_input_error("{}: scene {} view {}: {}", paths_[size_t(m.shard)].string(), m.local, view, e.what());
  }
  const size_t px = size_t(m.width) * size_t(m.height);
  if (v.rgb.size() != 3 * px || v.depth.size() != px || v.mask.size() != px)
    core::throw_input_error("{}: scene {} view {}: image sizes do not match {}x{}", paths_[size_t(m.shard)].string(),
                            m.local, view, m.width, m.height);
  return v;
}

namespace {

void apply_jitter(std::vector<float>& rgb01, const std::vector<uint8_t>& fg, int n, const ColorJitter& j) {
  float* r = rgb01.data();
  float* g = r + n;
  float* b = g + n;
  double mean = 0;
  int count = 0;
  for (int i = 0; i < n; ++i) {
    if (!fg[size_t(i)]) continue;
    r[i] *= float(j.brightness);
    g[i] *= float(j.brightness);
    b[i] *= float(j.brightness);
    mean += 0.299 * r[i] + 0.587 * g[i] + 0.114 * b[i];
    ++count;
  }
  if (count == 0) return;
  const float m = float(mean / count);
  const float ang = float(2.0 * M_PI * j.hue);
  const float ch = std::cos(ang), sh = std::sin(ang);
  for (int i = 0; i < n; ++i) {
    if (!fg[size_t(i)]) continue;
    float c[3] = {r[i], g[i], b[i]};
    for (float& x : c) x = (x - m) * float(j.contrast) + m;
    const float gray = 0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2];
    for (float& x : c) x = (x - gray) * float(j.saturation) + gray;
    // Hue: rotation of the chroma plane in YIQ.
    const float y = 0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2];
    const float ii = 0.596f * c[0] - 0.274f * c[1] - 0.322f * c[2];
    const float q = 0.211f * c[0] - 0.523f * c[1] + 0.312f * c[2];
    const float i2 = ii * ch - q * sh, q2 = ii * sh + q * ch;
    c[0] = y + 0.956f * i2 + 0.621f * q2;
    c[1] = y - 0.272f * i2 - 0.647f * q2;
    c[2] = y - 1.106f * i2 + 1.703f * q2;
    r[i] = std::clamp(c[0], 0.0f, 1.0f);
    g[i] = std::clamp(c[1], 0.0f, 1.0f);
    b[i] = std::clamp(c[2], 0.0f, 1.0f);
  }
}

void transform_points(std::vector<float>& pts, const std::vector<uint8_t>& valid, const core::Rigid3d& t) {
  for (size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i]) continue;
    const Eigen::Vector3d p(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
    const Eigen::Vector3d q = t * p;
    for (int c = 0; c < 3; ++c) pts[3 * i + size_t(c)] = float(q[c]);
  }
}

}  // namespace

AugmentedView augment_view(const datagen::MvView& view, int tw, int th, double s, int x0, int y0,
                           const ColorJitter& jitter) {
  const int w = view.camera.width, h = view.camera.height;
  HOST3R_CHECK(s > 0 && x0 >= 0 && y0 >= 0);
  HOST3R_CHECK_MSG(x0 + tw <= int(std::floor(w * s + 1e-6)) && y0 + th <= int(std::floor(h * s + 1e-6)),
                   "crop outside the scaled image");
  AugmentedView out;
  out.width = tw;
  out.height = th;
  out.camera = core::PinholeCamera{tw,
                                   th,
                                   s * view.camera.fx,
                                   s * view.camera.fy,
                                   s * (view.camera.cx + 0.5) - 0.5 - x0,
                                   s * (view.camera.cy + 0.5) - 0.5 - y0};
  const int n = tw * th;
  std::vector<float> rgb01(size_t(3 * n));
  std::vector<uint8_t> fg(static_cast<size_t>(n));
  out.points.assign(size_t(3 * n), 0.0f);
  out.valid.assign(size_t(n), 0);
  for (int v = 0; v < th; ++v) {
    const double ys = (v + y0 + 0.5) / s - 0.5;
    const int yn = std::clamp(int(std::lround(ys)), 0, h - 1);
    const int yf = std::clamp(int(std::floor(ys)), 0, h - 1), yc = std::min(yf + 1, h - 1);
    const double wy = std::clamp(ys - std::floor(ys), 0.0, 1.0);
    for (int u = 0; u < tw; ++u) {
      const double xs = (u + x0 + 0.5) / s - 0.5;
      const int xn = std::clamp(int(std::lround(xs)), 0, w - 1);
      const int xf = std::clamp(int(std::floor(xs)), 0, w - 1), xc = std::min(xf + 1, w - 1);
      const double wx = std::clamp(xs - std::floor(xs), 0.0, 1.0);
      const int i = v * tw + u;
      for (int c = 0; c < 3; ++c) {
        auto px = [&](int yy, int xx) { return double(view.rgb[size_t(3 * (yy * w + xx) + c)]); };
        const double val = (1 - wy) * ((1 - wx) * px(yf, xf) + wx * px(yf, xc)) + wy * ((1 - wx) * px(yc, xf) + wx * px(yc, xc));
        rgb01[size_t(c * n + i)] = float(val / 255.0);
      }
      const size_t src = size_t(yn * w + xn);
      const uint8_t label = view.mask[src];
      fg[size_t(i)] = label != 0;
      const float d = view.depth[src];
      if (hand_object_label(label) && d > 0.0f && std::isfinite(d)) {
        const Eigen::Vector3d p = view.camera.unproject(Eigen::Vector2d(xn, yn), d);
        out.points[size_t(3 * i)] = float(p.x());
        out.points[size_t(3 * i + 1)] = float(p.y());
        out.points[size_t(3 * i + 2)] = float(p.z());
        out.valid[size_t(i)] = 1;
      }
    }
  }
  if (jitter.brightness != 1 || jitter.contrast != 1 || jitter.saturation != 1 || jitter.hue != 0)
    apply_jitter(rgb01, fg, n, jitter);
  out.rgb.resize(rgb01.size());
  for (size_t k = 0; k < rgb01.size(); ++k) out.rgb[k] = rgb01[k] * 2.0f - 1.0f;
  return out;
}

double covisibility(const datagen::MvView& a, const datagen::MvView& b, double tol, int stride) {
  const int w = a.camera.width, h = a.camera.height;
  const Eigen::Matrix4d b_from_a = b.cam_from_world * core::Rigid3d::from_matrix(a.cam_from_world).inverse().matrix();
  const Eigen::Matrix3d r = b_from_a.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = b_from_a.topRightCorner<3, 1>();
  int64_t total = 0, seen = 0;
  for (int v = 0; v < h; v += stride)
    for (int u = 0; u < w; u += stride) {
      const size_t i = size_t(v * w + u);
      const float d = a.depth[i];
      if (!hand_object_label(a.mask[i]) || !(d > 0.0f && std::isfinite(d))) continue;
      ++total;
      const Eigen::Vector3d q = r * a.camera.unproject(Eigen::Vector2d(u, v), d) + t;
      if (q.z() <= 0) continue;
      const Eigen::Vector2d uv = b.camera.project(q);
      if (!b.camera.in_image(uv)) continue;
      const int ub = std::clamp(int(std::lround(uv.x())), 0, b.camera.width - 1);
      const int vb = std::clamp(int(std::lround(uv.y())), 0, b.camera.height - 1);
      const float db = b.depth[size_t(vb * b.camera.width + ub)];
      if (db > 0.0f && std::abs(double(db) - q.z()) <= tol * q.z()) ++seen;
    }
  return total > 0 ? double(seen) / double(total) : 0.0;
}

namespace {
double rotation_between_deg(const Eigen::Matrix4d& a_cam_from_world, const Eigen::Matrix4d& b_cam_from_world) {
  const Eigen::Matrix3d r = a_cam_from_world.topLeftCorner<3, 3>() * b_cam_from_world.topLeftCorner<3, 3>().transpose();
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  return core::rad_to_deg(std::acos(c));
}

// The sampler's rules, shared by the shard and the rendered draws: a w x h view serves a
// tw x th size when its aspect allows (landscape sizes take w >= h, portrait sizes h >= w);
// a pair's (rotation, occlusion) cell; the pair's co-visibility (the lower of both directions);
// a bin drawn from running weight sums (the first whose sum exceeds u; bins that add nothing
// are never drawn, since u < the total).
bool fits_aspect(int tw, int th, int w, int h) { return !((tw > th && w < h) || (th > tw && h < w)); }
int pair_cell(const DataOptions& o, double rot_deg, double object_visibility) {
  const int rot = std::min(int(rot_deg / o.max_rotation_deg * o.rotation_bins), o.rotation_bins - 1);
  return rot * o.occlusion_bins + std::clamp(int(object_visibility * o.occlusion_bins), 0, o.occlusion_bins - 1);
}
double pair_covisibility(const datagen::MvView& a, const datagen::MvView& b, const DataOptions& o) {
  return std::min(covisibility(a, b, o.covisibility_depth_tolerance), covisibility(b, a, o.covisibility_depth_tolerance));
}
size_t draw_bin(core::Rng& rng, const std::vector<double>& cdf) {
  const double u = rng.uniform() * cdf.back();
  return size_t(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin());
}
}  // namespace

double relative_rotation_deg(const ViewMeta& a, const ViewMeta& b) {
  return rotation_between_deg(a.cam_from_world, b.cam_from_world);
}

PairSample PairSample::swapped() const {
  PairSample s;
  s.width = width;
  s.height = height;
  s.img1 = img2;
  s.img2 = img1;
  s.valid1 = valid2;
  s.valid2 = valid1;
  const core::Rigid3d cam2_from_cam1 = core::Rigid3d::from_matrix(cam1_from_cam2).inverse();
  s.pts1 = pts2;
  s.pts2 = pts1;
  transform_points(s.pts1, s.valid1, cam2_from_cam1);
  transform_points(s.pts2, s.valid2, cam2_from_cam1);
  s.camera1 = camera2;
  s.camera2 = camera1;
  s.cam1_from_cam2 = cam2_from_cam1.matrix();
  s.scene = scene;
  s.online_scene = online_scene;
  s.view1 = view2;
  s.view2 = view1;
  s.covisibility = covisibility;
  s.matches = train::swapped(matches);
  return s;
}

PairSampler::PairSampler(const SceneIndex& index, const DataOptions& options) : index_(index), options_(options) {
  options_.check();
  if (options_.online_share > 0.0) {
    online_ = std::make_shared<const OnlineScenes>(options_.online_config);
    double total = 0.0;
    for (double w : options_.rotation_bin_weights) online_bin_cdf_.push_back(total += w);
  }
  const auto& scenes = index_.scenes();
  const int rb = options_.rotation_bins, ob = options_.occlusion_bins;
  for (size_t s = 0; s < scenes.size(); ++s) {
    const auto& views = scenes[s].views;
    for (size_t a = 0; a < views.size(); ++a)
      for (size_t b = a + 1; b < views.size(); ++b) candidates_.push_back({int32_t(s), uint8_t(a), uint8_t(b)});
  }
  strata_.resize(options_.resolutions.size());
  for (size_t r = 0; r < options_.resolutions.size(); ++r) {
    const int tw = options_.resolutions[r][0], th = options_.resolutions[r][1];
    Stratum& st = strata_[r];
    st.cells.resize(size_t(rb * ob));
    for (size_t c = 0; c < candidates_.size(); ++c) {
      const Candidate& cand = candidates_[c];
      const SceneMeta& m = scenes[size_t(cand.scene)];
      if (!fits_aspect(tw, th, m.width, m.height)) continue;
      const ViewMeta& va = m.views[cand.a];
      const ViewMeta& vb = m.views[cand.b];
      const double rot_deg = relative_rotation_deg(va, vb);
      if (rot_deg > options_.max_rotation_deg) continue;
      st.cells[size_t(pair_cell(options_, rot_deg, std::min(va.object_visibility, vb.object_visibility)))].push_back(
          uint32_t(c));
    }
    for (size_t c = 0; c < st.cells.size(); ++c)
      if (!st.cells[c].empty()) st.nonempty.push_back(int(c));
    if (!options_.rotation_bin_weights.empty()) {
      st.bin_cells.resize(size_t(rb));
      for (int c : st.nonempty) st.bin_cells[size_t(c / ob)].push_back(c);
      double total = 0.0;
      for (int r = 0; r < rb; ++r) {
        if (!st.bin_cells[size_t(r)].empty()) total += options_.rotation_bin_weights[size_t(r)];
        st.bin_cdf.push_back(total);
      }
      if (!(total > 0.0) && !st.nonempty.empty())
        core::throw_input_error("{}: data.rotation_bin_weights gives weight 0 to every rotation bin that has pairs at "
                                "{}x{}",
                                index_.shard_paths().front().parent_path().string(), tw, th);
    }
  }
}

int64_t PairSampler::num_candidates(size_t r) const {
  int64_t n = 0;
  for (const auto& c : strata_.at(r).cells) n += int64_t(c.size());
  return n;
}

namespace {

struct ViewDraw {
  double scale;
  int x0, y0;
  ColorJitter jitter;
};

// Hand-object crop (DataOptions::crop): the scale range of a tw x th crop centred on the
// principal point. lo: the smallest scale at which the centred crop lies inside the scaled image;
// fit: the largest at which every hand-object pixel lies inside the crop's inner (1 - margin)
// part (fit = lo when the hand-object already needs the whole image, or when there is none).
std::pair<double, double> hand_object_scale_range(const datagen::MvView& v, int tw, int th, double margin) {
  const int w = v.camera.width, h = v.camera.height;
  const double cx = v.camera.cx + 0.5, cy = v.camera.cy + 0.5;  // principal point, continuous pixels
  // The centred crop spans [s cx - tw/2, s cx + tw/2] of the scaled image [0, s w] (+1 pixel of
  // slack for the integer offset).
  const double lo = std::max({(0.5 * tw + 1.0) / std::max(cx, 1e-9), (0.5 * tw + 1.0) / std::max(w - cx, 1e-9),
                              (0.5 * th + 1.0) / std::max(cy, 1e-9), (0.5 * th + 1.0) / std::max(h - cy, 1e-9)});
  const core::PixelExtent e = core::pixel_extent_about(
      w, h, cx, cy, [&](int x, int y) { return hand_object_label(v.mask[size_t(y) * size_t(w) + size_t(x)]); });
  double fit = lo;
  if (e.any) fit = std::min(0.5 * tw * (1.0 - margin) / e.x, 0.5 * th * (1.0 - margin) / e.y);
  return {lo, std::max(lo, fit)};
}

ViewDraw draw_view_params(const datagen::MvView& v, int tw, int th, const DataOptions& o, core::Rng* rng) {
  ViewDraw d;
  const bool hand_object = nn::parse_crop_mode(o.crop, "data.crop") == nn::CropMode::kHandObject;
  if (hand_object) {
    const auto [lo, fit] = hand_object_scale_range(v, tw, th, o.crop_margin);
    d.scale = rng ? std::max(lo, fit / rng->uniform(1.0, o.max_zoom)) : fit;
  } else {
    const double s_min = std::max(double(tw) / v.camera.width, double(th) / v.camera.height) * (1.0 + 1e-9);
    d.scale = rng ? s_min * rng->uniform(1.0, o.max_zoom) : s_min;
  }
  const int free_x = int(std::floor(v.camera.width * d.scale + 1e-6)) - tw;
  const int free_y = int(std::floor(v.camera.height * d.scale + 1e-6)) - th;
  HOST3R_CHECK(free_x >= 0 && free_y >= 0);
  if (hand_object) {
    d.x0 = std::clamp(int(std::lround(d.scale * (v.camera.cx + 0.5) - 0.5 * tw)), 0, free_x);
    d.y0 = std::clamp(int(std::lround(d.scale * (v.camera.cy + 0.5) - 0.5 * th)), 0, free_y);
  } else if (rng) {
    d.x0 = int(rng->uniform_int(0, free_x));
    d.y0 = int(rng->uniform_int(0, free_y));
  } else {
    d.x0 = free_x / 2;
    d.y0 = free_y / 2;
  }
  if (rng) {
    d.jitter.brightness = rng->uniform(1.0 - o.brightness, 1.0 + o.brightness);
    d.jitter.contrast = rng->uniform(1.0 - o.contrast, 1.0 + o.contrast);
    d.jitter.saturation = rng->uniform(1.0 - o.saturation, 1.0 + o.saturation);
    d.jitter.hue = rng->uniform(-o.hue, o.hue + 1e-12);
  }
  return d;
}

PairSample build_pair(const datagen::MvView& va, const datagen::MvView& vb, int tw, int th, const DataOptions& o,
                      core::Rng* rng) {
  const ViewDraw da = draw_view_params(va, tw, th, o, rng);
  const ViewDraw db = draw_view_params(vb, tw, th, o, rng);
  AugmentedView a = augment_view(va, tw, th, da.scale, da.x0, da.y0, da.jitter);
  AugmentedView b = augment_view(vb, tw, th, db.scale, db.x0, db.y0, db.jitter);
  PairSample p;
  p.width = tw;
  p.height = th;
  p.cam1_from_cam2 = va.cam_from_world * core::Rigid3d::from_matrix(vb.cam_from_world).inverse().matrix();
  transform_points(b.points, b.valid, core::Rigid3d::from_matrix(p.cam1_from_cam2));
  p.img1 = std::move(a.rgb);
  p.img2 = std::move(b.rgb);
  p.pts1 = std::move(a.points);
  p.pts2 = std::move(b.points);
  p.valid1 = std::move(a.valid);
  p.valid2 = std::move(b.valid);
  p.camera1 = a.camera;
  p.camera2 = b.camera;
  return p;
}

}  // namespace

PairSample PairSampler::make_pair(int64_t scene, int view1, int view2, size_t resolution, core::Rng* rng) const {
  const datagen::MvView va = index_.read_view(scene, view1);
  const datagen::MvView vb = index_.read_view(scene, view2);
  const auto& res = options_.resolutions.at(resolution);
  PairSample p = build_pair(va, vb, res[0], res[1], options_, rng);
  p.scene = scene;
  p.view1 = view1;
  p.view2 = view2;
  p.covisibility = pair_covisibility(va, vb, options_);
  return p;
}

PairSample PairSampler::draw(core::Rng& rng, size_t resolution, bool augment) const {
  const Stratum& st = strata_.at(resolution);
  const auto& res = options_.resolutions[resolution];
  if (st.nonempty.empty())
    core::throw_input_error("{}: no scene fits the training size {}x{} (landscape sizes need scenes with width >= "
                            "height, portrait sizes height >= width)",
                            index_.shard_paths().front().parent_path().string(), res[0], res[1]);
  // Weighted bins: the rotation bin once, the cells (and redraws) inside it.
  const std::vector<int>* cells = &st.nonempty;
  if (!st.bin_cdf.empty()) {
    const size_t bin = draw_bin(rng, st.bin_cdf);  // bins without pairs or weight add nothing
    HOST3R_CHECK(bin < st.bin_cells.size() && !st.bin_cells[bin].empty());
    cells = &st.bin_cells[bin];
  }
  for (int attempt = 0;; ++attempt) {
    const int cell = (*cells)[size_t(rng.uniform_int(0, int64_t(cells->size()) - 1))];
    const auto& ids = st.cells[size_t(cell)];
    const Candidate& c = candidates_[ids[size_t(rng.uniform_int(0, int64_t(ids.size()) - 1))]];
    int a = c.a, b = c.b;
    if (rng.bernoulli(0.5)) std::swap(a, b);
    const datagen::MvView va = index_.read_view(c.scene, a);
    const datagen::MvView vb = index_.read_view(c.scene, b);
    const double cov = pair_covisibility(va, vb, options_);
    if (cov < options_.min_covisibility && attempt + 1 < options_.max_pair_draws) continue;
    PairSample p = build_pair(va, vb, res[0], res[1], options_, augment ? &rng : nullptr);
    p.scene = c.scene;
    p.view1 = a;
    p.view2 = b;
    p.covisibility = cov;
    return p;
  }
}

PairSample PairSampler::draw_online(core::Rng& rng, size_t resolution, uint64_t first_scene) const {
  HOST3R_CHECK(online_ != nullptr);
  const auto& res = options_.resolutions.at(resolution);
  const int tw = res[0], th = res[1];
  // The rotation bin all redraws stay in (weighted bins only).
  const int bin = online_bin_cdf_.empty() ? -1 : int(draw_bin(rng, online_bin_cdf_));
  // The best pair seen, in the drawn bin when any scene had one there.
  struct Best {
    std::shared_ptr<const datagen::MvScene> scene;
    uint64_t index = 0;
    int a = 0, b = 0;
    double cov = -1.0;
    bool in_bin = false;
  } best;
  int fitting = 0;
  for (int k = 0; k < options_.max_pair_draws; ++k) {
    const uint64_t index = first_scene + uint64_t(k);
    auto scene = std::make_shared<const datagen::MvScene>(online_->render(index));
    const auto& views = scene->views;
    if (views.size() < 2) continue;
    const int w = views[0].camera.width, h = views[0].camera.height;
    if (!fits_aspect(tw, th, w, h)) continue;
    ++fitting;
    std::vector<std::vector<std::pair<int, int>>> cells(size_t(options_.rotation_bins * options_.occlusion_bins));
    std::vector<std::pair<int, int>> any;
    for (int a = 0; a < int(views.size()); ++a)
      for (int b = a + 1; b < int(views.size()); ++b) {
        const double rot = rotation_between_deg(views[size_t(a)].cam_from_world, views[size_t(b)].cam_from_world);
        if (rot > options_.max_rotation_deg) continue;
        any.emplace_back(a, b);
        const int cell = pair_cell(options_, rot, std::min(views[size_t(a)].object_visibility, views[size_t(b)].object_visibility));
        if (bin >= 0 && cell / options_.occlusion_bins != bin) continue;
        cells[size_t(cell)].emplace_back(a, b);
      }
    std::vector<int> nonempty;
    for (size_t c = 0; c < cells.size(); ++c)
      if (!cells[c].empty()) nonempty.push_back(int(c));
    const bool in_bin = !nonempty.empty();
    std::vector<std::pair<int, int>> order;
    if (in_bin) {
      order = cells[size_t(nonempty[size_t(rng.uniform_int(0, int64_t(nonempty.size()) - 1))])];
    } else if (!best.in_bin) {
      order = any;  // no pair in the bin here: a fallback candidate only
    }
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[size_t(rng.uniform_int(0, int64_t(i) - 1))]);
    for (auto [a, b] : order) {
      if (rng.bernoulli(0.5)) std::swap(a, b);
      const datagen::MvView& va = views[size_t(a)];
      const datagen::MvView& vb = views[size_t(b)];
      const double cov = pair_covisibility(va, vb, options_);
      if ((in_bin && !best.in_bin) || cov > best.cov) best = Best{scene, index, a, b, cov, in_bin};
      if (in_bin && cov >= options_.min_covisibility) break;
    }
    if (best.in_bin && best.scene == scene && best.cov >= options_.min_covisibility) break;
  }
  if (best.scene == nullptr)
    core::throw_input_error("{}: none of the {} scenes rendered for a training pair ({} with an aspect that fits {}x{}) "
                            "has two views within data.max_rotation_deg = {}",
                            online_->config_path().string(), options_.max_pair_draws, fitting, tw, th,
                            options_.max_rotation_deg);
  const datagen::MvView& va = best.scene->views[size_t(best.a)];
  const datagen::MvView& vb = best.scene->views[size_t(best.b)];
  PairSample p = build_pair(va, vb, tw, th, options_, &rng);
  p.scene = -1;
  p.online_scene = int64_t(best.index);
  p.view1 = best.a;
  p.view2 = best.b;
  p.covisibility = best.cov;
  return p;
}

Batch collate(const std::vector<PairSample>& items, bool keep_samples) {
  HOST3R_CHECK(!items.empty());
  const int64_t bsz = int64_t(items.size());
  const int64_t w = items[0].width, h = items[0].height, n = w * h;
  Batch b;
  b.img1 = nn::Tensor::empty({bsz, 3, h, w});
  b.img2 = nn::Tensor::empty({bsz, 3, h, w});
  b.gt1 = nn::Tensor::empty({bsz, h, w, 3});
  b.gt2 = nn::Tensor::empty({bsz, h, w, 3});
  b.mask1 = nn::Tensor::empty({bsz, h, w});
  b.mask2 = nn::Tensor::empty({bsz, h, w});
  for (int64_t i = 0; i < bsz; ++i) {
    const PairSample& s = items[size_t(i)];
    HOST3R_CHECK(s.width == w && s.height == h);
    std::memcpy(b.img1.data() + i * 3 * n, s.img1.data(), sizeof(float) * size_t(3 * n));
    std::memcpy(b.img2.data() + i * 3 * n, s.img2.data(), sizeof(float) * size_t(3 * n));
    std::memcpy(b.gt1.data() + i * 3 * n, s.pts1.data(), sizeof(float) * size_t(3 * n));
    std::memcpy(b.gt2.data() + i * 3 * n, s.pts2.data(), sizeof(float) * size_t(3 * n));
    for (int64_t k = 0; k < n; ++k) {
      b.mask1.data()[i * n + k] = s.valid1[size_t(k)] ? 1.0f : 0.0f;
      b.mask2.data()[i * n + k] = s.valid2[size_t(k)] ? 1.0f : 0.0f;
    }
  }
  b.matches.reserve(items.size());
  for (const PairSample& s : items) b.matches.push_back(s.matches);
  if (keep_samples) b.samples = items;
  return b;
}

std::vector<PairSample> draw_items(const PairSampler& sampler, uint64_t seed, int64_t step, int micro, int rank,
                                   int world, int items, bool symmetrize, bool with_matches) {
  HOST3R_CHECK(items >= 1 && (!symmetrize || items % 2 == 0));
  const core::Rng step_rng = core::Rng(seed, 1).substream(uint64_t(step));
  core::Rng res_rng = step_rng.substream(0);
  const size_t nres = sampler.num_resolutions();
  const size_t res = size_t(res_rng.uniform_int(0, int64_t(nres) - 1));
  const int pairs = symmetrize ? items / 2 : items;
  std::vector<PairSample> out;
  out.reserve(size_t(items));
  for (int k = 0; k < pairs; ++k) {
    const int64_t g = (int64_t(micro) * world + rank) * pairs + k;
    core::Rng rng = step_rng.substream(uint64_t(1 + g));
    PairSample p = sampler.online() != nullptr && rng.bernoulli(sampler.options().online_share)
                       ? sampler.draw_online(rng, res, OnlineScenes::first_scene(step, g))
                       : sampler.draw(rng, res, true);
    if (with_matches) {
      const DataOptions& o = sampler.options();
      std::vector<Correspondence> all = ground_truth_correspondences(p);
      p.matches = o.match_cell > 0
                      ? sample_correspondences_per_cell(std::move(all), p.width, o.match_cell, o.matches_per_pair, rng)
                      : sample_correspondences(std::move(all), o.matches_per_pair, rng);
    }
    if (symmetrize) {
      PairSample q = p.swapped();
      out.push_back(std::move(p));
      out.push_back(std::move(q));
    } else {
      out.push_back(std::move(p));
    }
  }
  return out;
}

std::vector<PairSample> draw_validation_pairs(const PairSampler& sampler, uint64_t seed, int pairs) {
  std::vector<PairSample> out;
  const core::Rng base(seed, 2);
  for (int k = 0; k < pairs; ++k) {
    core::Rng rng = base.substream(uint64_t(k));
    out.push_back(sampler.draw(rng, size_t(k) % sampler.num_resolutions(), false));
  }
  return out;
}

BatchLoader::BatchLoader(const PairSampler& sampler, uint64_t seed, int64_t first_step, int accumulation, int rank,
                         int world, int items, bool symmetrize, int depth, bool with_matches)
    : sampler_(sampler),
      seed_(seed),
      step_(first_step),
      accumulation_(accumulation),
      rank_(rank),
      world_(world),
      items_(items),
      symmetrize_(symmetrize),
      with_matches_(with_matches),
      depth_(size_t(std::max(depth, 1))) {
  thread_ = std::thread([this] { run(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void BatchLoader::run() {
  int64_t step = step_;
  int micro = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return stop_ || queue_.size() < depth_; });
      if (stop_) return;
    }
    Batch b;
    try {
      b = collate(draw_items(sampler_, seed_, step, micro, rank_, world_, items_, symmetrize_, with_matches_), false);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      cv_.notify_all();
      return;
    }
    b.step = step;
    b.micro = micro;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(b));
    }
    cv_.notify_all();
    if (++micro == accumulation_) {
      micro = 0;
      ++step;
    }
  }
}

Batch BatchLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return !queue_.empty() || error_ != nullptr; });
  if (queue_.empty()) std::rethrow_exception(error_);
  Batch b = std::move(queue_.front());
  queue_.pop_front();
  cv_.notify_all();
  return b;
}

}  // namespace host3r::train
