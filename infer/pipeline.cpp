#include "infer/pipeline.h"

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/log.h"
#include "core/util/progress.h"
#include "core/util/timer.h"
#include "core/util/stats.h"
#include "infer/focal.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace host3r::infer {

void InferOptions::check() const {
  if (batch_size < 1) core::throw_input_error("batch_size: expected >= 1, got {}", batch_size);
  if (pairs != PairSelection::kComplete && pair_k < 1)
    core::throw_input_error("pairs: K must be >= 1, got {}", pair_k);
  if (!(known_focal >= 0.0) || !std::isfinite(known_focal))
    core::throw_input_error("known_focal: expected a finite focal >= 0 (0 = estimate), got {}", known_focal);
  if (!(relative_confidence >= 0.0 && relative_confidence < 1.0))
    core::throw_input_error("relative_confidence: expected in [0, 1), got {}", relative_confidence);
  if (!(rotation_gain >= 0.25 && rotation_gain <= 4.0))
    core::throw_input_error("rotation_gain: expected in [0.25, 4], got {}", rotation_gain);
  if (!(photometric_max_deg > 0.0 && photometric_max_deg <= 180.0))
    core::throw_input_error("photometric_max_deg: expected in (0, 180], got {}", photometric_max_deg);
  photometric_options.check();
  pnp.check();
  matching.check();
  match_pose.check();
  filter.check();
  global.rotation.check();
  global.translation.check();
}

void parse_pair_selection(const std::string& text, PairSelection& selection, int& k) {
  if (text == "all") {
    selection = PairSelection::kComplete;
    k = 0;
    return;
  }
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  if (colon != std::string::npos && (kind == "window" || kind == "knn" || kind == "similar" || kind == "ladder")) {
    const std::string num = text.substr(colon + 1);
    char* end = nullptr;
    const long v = std::strtol(num.c_str(), &end, 10);
    if (!num.empty() && end && *end == '\0' && v >= 1 && v < 1000000) {
      selection = kind == "window"   ? PairSelection::kWindow
                  : kind == "knn"    ? PairSelection::kNearest
                  : kind == "ladder" ? PairSelection::kLadder
                                     : PairSelection::kSimilar;
      k = static_cast<int>(v);
      return;
    }
  }
  core::throw_input_error("--pairs: expected all, window:K, knn:K, similar:K or ladder:K (K >= 1), got '{}'", text);
}

core::PinholeCamera InferResult::camera(int frame) const {
  core::PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = frames.at(frame).focal;
  c.cx = principal_point.x();
  c.cy = principal_point.y();
  return c;
}

namespace {
double median(std::vector<double> v) { return v.empty() ? 0.0 : core::median(std::move(v)); }

struct StageTimer {
  std::vector<std::pair<std::string, double>>& out;
  std::string name;
  core::Timer timer;
  ~StageTimer() { out.emplace_back(name, timer.seconds()); }
};

using Directed = std::pair<int, int>;
using PointmapsByPair = std::map<Directed, PairPointmaps>;
using PnpByPair = std::map<Directed, DirectedPnp>;

// The state the stages share: the inputs, the result being filled, and what stage 1 (the
// adjacent pairs' predictions) and stage 2 (every direction's measurement) keep for stage 5.
struct Run {
  PointmapSource& source;
  const std::vector<std::vector<uint8_t>>& masks;
  const InferOptions& options;
  InferResult& result;
  core::ProgressOptions progress;
  int n = 0;
  PointmapsByPair adjacent;
  PnpByPair pnp;
  std::vector<GreyPyramid> pyramids;  // options.photometric: one per frame
  double photometric_seconds = 0.0;   // spent in refine_pair (part of stage 2's time)
};

// options.photometric: both directions of pair {a, b} refined from the pair's measurement (the
// mean of the two directions, measure_pair: each direction alone is off by about twice as much,
// in opposite senses), each with its own order's pointmap of its first view; only when that
// measurement turns by less than photometric_max_deg. ab: order (a, b); ba: order (b, a).
void refine_pair(Run& run, const Directed& d, const PairPointmaps& ab, const PairPointmaps& ba) {
  if (!run.options.photometric) return;
  const Directed rev{d.second, d.first};
  DirectedPnp& x = run.pnp[d];
  DirectedPnp& y = run.pnp[rev];
  const PairMeasurement m = measure_pair(x, y, run.options.direction);
  if (!m.ok) return;
  const core::Rigid3d b_from_a = m.cam_i_from_cam_j.inverse();  // measure_pair's i = d.first
  if (core::rad_to_deg(core::so3::angle(b_from_a.rotation)) >= run.options.photometric_max_deg) return;
  const core::Timer timer;
  auto refine = [&](DirectedPnp& z, const Directed& dir, const PairPointmaps& pm, const core::Rigid3d& start) {
    if (!z.ok) return;
    const PhotometricResult r =
        refine_photometric(run.pyramids[size_t(dir.first)], run.pyramids[size_t(dir.second)], pm.pts_a,
                           run.masks[size_t(dir.first)], run.result.camera(dir.first), run.result.camera(dir.second),
                           start, run.options.photometric_options);
    if (r.ok) z.cam_b_from_cam_a = r.cam_b_from_cam_a;
    z.photometric = r;
  };
  // The start: the mean's rotation, turned about the hand-object's centre (centre_in_a) so that
  // the centre stays where the direction's own pose puts it (swapping only the rotation would
  // turn the object about the camera and move it out of view b); translation in the
  // direction's own units.
  auto start_for = [](const DirectedPnp& z, const core::Rigid3d& pose) {
    if (!z.has_centre) return z.cam_b_from_cam_a;
    const Eigen::Vector3d c = z.centre_in_a;
    return core::Rigid3d(pose.rotation, z.cam_b_from_cam_a * c - pose.rotation * c);
  };
  refine(x, d, ab, start_for(x, b_from_a));
  refine(y, rev, ba, start_for(y, m.cam_i_from_cam_j));
  run.photometric_seconds += timer.seconds();
}

// Stage 1: adjacent pairs -> focal per frame. False when no frame has a focal (every frame
// failed; nothing else runs).
bool estimate_focals(Run& run) {
  StageTimer t{run.result.timings, "focal"};
  InferResult& result = run.result;
  const InferOptions& options = run.options;
  const int n = run.n;
  std::vector<Directed> dirs;
  for (int f = 0; f + 1 < n; ++f) {
    dirs.emplace_back(f, f + 1);
    dirs.emplace_back(f + 1, f);
  }
  // Each frame's focal estimates from its adjacent pairs (their median is the frame's focal).
  std::vector<std::vector<double>> per_frame(static_cast<size_t>(n));
  core::Progress progress("adjacent pairs", static_cast<int64_t>(dirs.size()), run.progress);
  for (size_t b = 0; b < dirs.size(); b += options.batch_size) {
    const std::vector<Directed> batch(dirs.begin() + b, dirs.begin() + std::min(dirs.size(), b + options.batch_size));
    std::vector<PairPointmaps> out = run.source.predict(batch);
    for (size_t k = 0; k < batch.size(); ++k) {
      const int f = batch[k].first;
      if (options.known_focal <= 0.0) {
        const FocalEstimate e = estimate_focal_weiszfeld(out[k].pts_a, result.principal_point, run.source.focal_mask(f));
        if (e.ok() && std::isfinite(e.focal)) per_frame[size_t(f)].push_back(e.focal);
      }
      if (run.source.keep_predictions()) run.adjacent.emplace(batch[k], std::move(out[k]));
    }
    progress.advance(static_cast<int64_t>(batch.size()));
  }
  progress.finish();
  std::vector<double> all;
  for (int f = 0; f < n; ++f) {
    if (options.known_focal > 0.0) {
      result.frames[f].focal = options.known_focal;
      all.push_back(options.known_focal);
      continue;
    }
    std::vector<double> est = std::move(per_frame[size_t(f)]);
    if (n == 1) {
      const PairPointmaps self = std::move(run.source.predict({{0, 0}}).front());
      const FocalEstimate e = estimate_focal_weiszfeld(self.pts_a, result.principal_point, run.source.focal_mask(0));
      if (e.ok()) est.push_back(e.focal);
    }
    result.frames[f].focal = median(est);
    if (result.frames[f].focal > 0.0) all.push_back(result.frames[f].focal);
  }
  if (all.empty()) {
    HOST3R_LOG_WARN("infer: no frame gave a positive focal from its own pointmap; every frame failed");
    for (int f = 0; f < n; ++f) result.failed.push_back(f);
    return false;
  }
  const double shared = median(all);
  for (FrameResult& fr : result.frames)
    if (options.shared_focal || !(fr.focal > 0.0)) fr.focal = shared;
  return true;
}

// Stage 2: every selected pair in both directions, measured by the pair rule
// (infer/pair_measurement.h) -> result.edges.
void measure_edges(Run& run) {
  StageTimer t{run.result.timings, "pairs_pnp"};
  InferResult& result = run.result;
  const InferOptions& options = run.options;
  const auto& masks = run.masks;
  PnpByPair& pnp = run.pnp;
  std::vector<std::pair<int, int>> pairs;
  std::vector<std::string> why;
  if (options.pairs == PairSelection::kSimilar) {
    const std::vector<std::vector<float>> features = run.source.frame_features();
    if (int(features.size()) != run.n)
      core::throw_input_error("infer: --pairs similar:K needs per-frame features, which the {} does not give",
                              run.source.name());
    pairs = select_similar_pairs(features, options.pair_k, &why);
  } else {
    pairs = select_pairs(run.n, options.pairs, options.pair_k);
  }
  std::vector<Directed> todo;
  for (auto [i, j] : pairs) {
    todo.emplace_back(i, j);
    todo.emplace_back(j, i);
  }
  core::Progress progress("pairs (network + PnP)", static_cast<int64_t>(todo.size()), run.progress);
  std::vector<Directed> batch;
  // kProcrustes: a direction's pointmaps wait here until its reverse is handled (both
  // directions of a pair are queued together, so this holds at most a batch).
  PointmapsByPair waiting;
  const bool by_matches = options.relative_pose == RelativePose::kMatches;
  auto handle = [&](const Directed& d, const PairPointmaps& pm) {
    if (by_matches) {
      if (!pm.has_descriptors())
        core::throw_input_error("infer: --relative-pose matches needs a model with a matching head (desc_dim > 0); "
                                "the pointmaps from the {} have no descriptors",
                                run.source.name());
      pnp[d] = DirectedPnp{};  // measured below once its reverse is here
    } else {
      pnp[d] = measure_direction(pm, result.camera(d.second), masks[d.first], masks[d.second], options.pnp);
    }
    if (options.relative_pose != RelativePose::kPnp) {
      const Directed rev{d.second, d.first};
      if (pnp.count(rev)) {
        auto w = waiting.find(rev);
        const PairPointmaps* other = w != waiting.end() ? &w->second : nullptr;
        if (!other)
          if (auto a = run.adjacent.find(rev); a != run.adjacent.end()) other = &a->second;
        HOST3R_CHECK(other != nullptr);
        if (by_matches) {
          pnp[d] = match_direction(pm, *other, masks[d.first], masks[d.second], options.matching, options.match_pose);
          pnp[rev] =
              match_direction(*other, pm, masks[rev.first], masks[rev.second], options.matching, options.match_pose);
        } else {
          align_direction(pnp[d], pm, *other, masks[d.second]);
          align_direction(pnp[rev], *other, pm, masks[rev.second]);
        }
        refine_pair(run, d, pm, *other);
        if (w != waiting.end()) waiting.erase(w);
      } else if (!run.adjacent.count(d)) {
        waiting.emplace(d, pm);
      }
    }
    progress.advance();
  };
  auto flush = [&]() {
    if (batch.empty()) return;
    const std::vector<PairPointmaps> out = run.source.predict(batch);
    for (size_t k = 0; k < batch.size(); ++k) handle(batch[k], out[k]);
    batch.clear();
  };
  for (const auto& d : todo) {
    if (auto it = run.adjacent.find(d); it != run.adjacent.end()) {
      handle(d, it->second);
      continue;
    }
    batch.push_back(d);
    if (static_cast<int>(batch.size()) == options.batch_size) flush();
  }
  flush();
  progress.finish();
  HOST3R_CHECK(waiting.empty());
  if (options.photometric) result.timings.emplace_back("pairs_photometric", run.photometric_seconds);
  for (auto [i, j] : pairs) {
    EdgeRecord rec;
    rec.i = i;
    rec.j = j;
    rec.chosen_by = why.empty() ? "selection" : why[result.edges.size()];
    rec.forward = pnp[{i, j}];
    rec.backward = pnp[{j, i}];
    const PairMeasurement m =
        measure_pair(rec.forward, rec.backward, options.direction, RelativePose::kProcrustes, options.rotation_gain);
    rec.backward_preferred = m.backward_preferred;
    rec.used_mean = m.used_mean;
    const DirectedPnp& d = rec.backward_preferred ? rec.backward : rec.forward;
    PairEdge& e = rec.edge;
    e.i = i;
    e.j = j;
    e.cam_i_from_cam_j = m.cam_i_from_cam_j;
    e.num_correspondences = d.num_correspondences;
    e.num_inliers = d.ok ? d.num_inliers : 0;
    e.inlier_ratio = d.num_correspondences > 0 ? static_cast<double>(e.num_inliers) / d.num_correspondences : 0.0;
    e.mean_confidence = d.mean_confidence;
    if (!d.ok)
      rec.drop_reason = (by_matches ? "pose from matches failed both ways: " : "PnP failed both ways: ") + rec.forward.failure;
    result.edges.push_back(std::move(rec));
  }
}

// Stage 3: edge filter -> each edge's weight, kept flag and drop reason.
void filter_pair_edges(Run& run) {
  StageTimer t{run.result.timings, "edge_filter"};
  std::vector<double> confs;
  for (const EdgeRecord& r : run.result.edges)
    if (r.drop_reason.empty()) confs.push_back(r.edge.mean_confidence);
  const double med = median(confs);
  EdgeFilterOptions filter = run.options.filter;
  filter.min_mean_confidence = std::max(filter.min_mean_confidence, run.options.relative_confidence * med);
  for (EdgeRecord& r : run.result.edges) {
    if (!r.drop_reason.empty()) continue;
    r.edge.weight = r.edge.inlier_ratio * (med > 0.0 ? r.edge.mean_confidence / med : 1.0);
    const EdgeFilterResult f = filter_edges({r.edge}, filter);
    if (f.kept.empty())
      r.drop_reason = f.dropped.front().reason;
    else
      r.kept = true;
  }
}

// Stage 4: global poses from the kept edges (largest connected component).
void average_poses(Run& run) {
  StageTimer t{run.result.timings, "averaging"};
  InferResult& result = run.result;
  std::vector<PairEdge> kept;
  std::vector<int> kept_index;
  for (size_t k = 0; k < result.edges.size(); ++k) {
    if (!result.edges[k].kept) continue;
    kept.push_back(result.edges[k].edge);
    kept_index.push_back(static_cast<int>(k));
  }
  result.global = estimate_global_poses(run.n, kept, run.options.global);
  const GlobalPoseResult& g = result.global;
  int m = 0;
  for (size_t q = 0; q < kept.size(); ++q) {
    EdgeRecord& r = result.edges[kept_index[q]];
    if (g.graph.index_of_frame[r.i] < 0) {
      r.kept = false;
      r.drop_reason = "outside the largest connected component";
      continue;
    }
    if (g.ok && g.graph.edges.size() > 1) {
      r.scale = g.translation.edge_scales.at(m);
      r.translation_residual = g.translation.residuals.at(m);
      r.rotation_residual_deg = g.rotation.residual_deg.at(m);
    }
    ++m;
  }
  for (int f = 0; f < run.n; ++f) result.frames[f].cam_from_world = g.cam_from_world[f];
  for (int f = 0; f < run.n; ++f)
    if (!g.cam_from_world[f]) result.failed.push_back(f);
}

// Stage 5: depth maps in the poses' scale.
void depth_maps(Run& run) {
  InferResult& result = run.result;
  const auto& masks = run.masks;
  const InferOptions& options = run.options;
  const int n = run.n, w = run.source.width(), h = run.source.height();
  StageTimer t{run.result.timings, "depth"};
  // A source that does not keep its predictions (keep_predictions) predicts the two directions
  // of the frame's adjacent pairs again here, each once: frame f + 1 reuses f's pair with it.
  PointmapsByPair again;
  const auto find = [&](Directed d) -> const PairPointmaps* {
    if (auto it = run.adjacent.find(d); it != run.adjacent.end()) return &it->second;
    if (run.source.keep_predictions()) return nullptr;
    if (auto it = again.find(d); it != again.end()) return &it->second;
    return &again.emplace(d, std::move(run.source.predict({d}).front())).first->second;
  };
  for (int f = 0; f < n; ++f) {
    FrameResult& fr = result.frames[f];
    if (!fr.cam_from_world) continue;
    // Pairs of frames both before f are not needed again.
    std::erase_if(again, [f](const auto& kv) { return std::max(kv.first.first, kv.first.second) < f; });
    for (int g : {f + 1, f - 1}) {
      if (g < 0 || g >= n || !result.frames[g].cam_from_world) continue;
      const PairPointmaps* it = find({f, g});
      if (it == nullptr) continue;
      auto known = run.pnp.find({f, g});
      DirectedPnp d;
      if (known != run.pnp.end()) {
        d = known->second;
      } else {
        const PairPointmaps* rev = find({g, f});
        if (options.relative_pose == RelativePose::kMatches) {
          if (rev != nullptr)
            d = match_direction(*it, *rev, masks[f], masks[g], options.matching, options.match_pose);
        } else {
          d = measure_direction(*it, result.camera(g), masks[f], masks[g], options.pnp);
          if (options.relative_pose == RelativePose::kProcrustes && rev != nullptr)
            align_direction(d, *it, *rev, masks[g]);
        }
      }
      const double t_pair = d.cam_b_from_cam_a.translation.norm();
      if (!d.ok || !(t_pair > 0.0)) continue;
      const Eigen::Vector3d cf = fr.cam_from_world->inverse().translation;
      const Eigen::Vector3d cg = result.frames[g].cam_from_world->inverse().translation;
      const double scale = (cg - cf).norm() / t_pair;
      const PairPointmaps& pm = *it;
      fr.depth.assign(static_cast<size_t>(w) * h, 0.0f);
      fr.confidence.assign(static_cast<size_t>(w) * h, 0.0f);
      for (size_t p = 0; p < fr.depth.size(); ++p) {
        if (!masks[f].empty() && !masks[f][p]) continue;
        const float z = pm.pts_a.xyz[3 * p + 2];
        if (!(z > 0.0f && std::isfinite(z))) continue;
        fr.depth[p] = static_cast<float>(z * scale);
        fr.confidence[p] = pm.conf_a[p];
      }
      break;
    }
  }
}
}  // namespace

InferResult run_inference(PointmapSource& source, const std::vector<std::vector<uint8_t>>& masks,
                          const InferOptions& options, const std::vector<core::ImageU8>& images) {
  options.check();
  InferResult result;
  const int n = static_cast<int>(masks.size());
  HOST3R_CHECK(n >= 1);
  const int w = source.width(), h = source.height();
  result.width = w;
  result.height = h;
  result.principal_point = source.principal_point();
  result.translation_scale = options.global.translation.scale;
  result.frames.resize(n);
  for (const auto& m : masks) HOST3R_CHECK(m.empty() || m.size() == static_cast<size_t>(w) * h);
  Run run{source, masks, options, result, {}, n, {}, {}, {}};
  run.progress.enabled = options.progress;
  if (options.photometric) {
    if (options.relative_pose == RelativePose::kPnp)
      core::throw_input_error("infer: --photometric refines the procrustes or matches poses; --relative-pose pnp has none");
    if (images.size() != masks.size())
      core::throw_input_error("infer: --photometric needs the {} frames' images, got {}", masks.size(), images.size());
    for (const core::ImageU8& im : images) {
      HOST3R_CHECK_MSG(im.width == w && im.height == h, "photometric: image {}x{}, source {}x{}", im.width, im.height, w, h);
      run.pyramids.push_back(build_grey_pyramid(im.data.data(), im.width, im.height, im.channels,
                                                masks[run.pyramids.size()], options.photometric_options.levels));
    }
  }
  if (!estimate_focals(run)) return result;
  measure_edges(run);
  filter_pair_edges(run);
  average_poses(run);
  depth_maps(run);
  return result;
}

}  // namespace host3r::infer
