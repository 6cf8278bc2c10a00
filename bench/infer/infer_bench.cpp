// Benchmarks of infer/ (numbers and commands in bench/infer/README.md):
//   bench_infer averaging --frames 1000 --method shonan|chordal-irls [--repeats R]
//     synthetic orbit cameras, complete graph (N (N-1) / 2 edges), relative poses with 1 deg
//     rotation noise, 2% translation noise and --outliers of the edges replaced by random
//     poses; times rotation + translation averaging (the edges are built before the clock
//     starts) and reports the median, the errors after similarity alignment and the peak RSS
//     of the process (one method per process so the RSS is that method's).
//     shonan:        consistent-tree init + certified Shonan (the pipeline's default) + linear
//                    translation averaging with per-edge scale handling off (measured scale).
//     shonan-huber:  what `host3r infer` runs by default (--robust huber): consistent-tree init,
//                    Huber IRLS on the chordal problem, its final weights into one certified
//                    Shonan solve, Huber IRLS translation averaging.
//     chordal-irls:  the global-SfM scheme: chordal relaxation + IRLS (Huber, annealed) on the
//                    rotations, then IRLS (Huber) translation averaging; no certificate.
//   bench_infer pnp --points 50000 [--outliers 0.2] [--repeats R]
//     a pointmap pair of a sphere, 0.5 px-equivalent noise, the given fraction of random 3-D
//     outliers; times infer::solve_pnp_ransac (RANSAC on the subsample + refinement on all).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <numbers>

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/rng.h"
#include "core/util/stats.h"
#include "core/util/timer.h"
#include "infer/global_poses.h"
#include "infer/pnp.h"
#include "infer/testing/synthetic_scene.h"

using namespace host3r;
using nlohmann::json;

namespace {

json errors(const std::vector<std::optional<core::Rigid3d>>& est, const std::vector<core::Rigid3d>& gt) {
  const infer::AlignedPoseErrors e = infer::aligned_pose_errors(est, gt);
  return {{"rotation_median_deg", core::median(e.rotation_deg)},
          {"rotation_max_deg", *std::max_element(e.rotation_deg.begin(), e.rotation_deg.end())},
          {"position_median_m", core::median(e.position)},
          {"position_max_m", *std::max_element(e.position.begin(), e.position.end())},
          {"aligned", e.aligned}};
}

int bench_averaging(int frames, const std::string& method, double outliers, int repeats) {
  core::Rng rng(1);
  infer::OrbitSceneOptions orbit;
  orbit.num_frames = frames;
  const std::vector<core::Rigid3d> cams = infer::make_orbit_cameras(orbit, rng);
  infer::EdgeCorruption corruption;
  corruption.rotation_sigma_deg = 1.0;
  corruption.translation_sigma = 0.02;
  corruption.outlier_fraction = outliers;
  const auto pairs = infer::select_pairs(frames, infer::PairSelection::kComplete);
  const std::vector<infer::PairEdge> edges = infer::make_relative_edges(cams, pairs, corruption, rng);
  infer::GlobalPoseOptions o;
  if (method == "chordal-irls") {
    o.rotation.init = infer::RotationInit::kChordal;
    o.rotation.shonan = false;
    o.rotation.robust = infer::RobustKernel::kHuber;
    o.translation.robust = infer::RobustKernel::kHuber;
  } else if (method == "shonan-huber") {
    o.rotation.robust = infer::RobustKernel::kHuber;
    o.translation.robust = infer::RobustKernel::kHuber;
  } else if (method != "shonan") {
    std::fprintf(stderr, "unknown method %s\n", method.c_str());
    return 2;
  }
  std::vector<double> seconds;
  infer::GlobalPoseResult r;
  for (int k = 0; k < repeats; ++k) {
    core::Timer t;
    r = infer::estimate_global_poses(frames, edges, o);
    seconds.push_back(t.seconds());
  }
  json out = {{"bench", "averaging"}, {"method", method}, {"frames", frames}, {"edges", edges.size()},
              {"outlier_fraction", outliers}, {"repeats", repeats}, {"seconds", seconds},
              {"median_s", core::median(seconds)}, {"ok", r.ok}, {"peak_rss_mb", core::peak_rss_bytes() / 1048576.0}};
  if (r.ok) out["errors"] = errors(r.cam_from_world, cams);
  if (r.rotation.shonan_run)
    out["certificate"] = {{"certified", r.rotation.shonan.certified}, {"lambda_min", r.rotation.shonan.lambda_min},
                          {"p", r.rotation.shonan.p}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

int bench_pnp(int num_points, double outliers, int repeats, int ransac_sample) {
  // Image size with >= num_points sphere pixels (the sphere covers ~55% of the square image).
  const int side = static_cast<int>(std::ceil(std::sqrt(num_points / 0.5)));
  core::PinholeCamera cam{side, side, 0.9 * side, 0.9 * side, 0.5 * side, 0.5 * side};
  core::Rng rng(2);
  const core::Rigid3d cam1_from_world(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.5));
  const core::Rigid3d cam2_from_world(core::so3::exp(Eigen::Vector3d(0.05, 0.4, 0.02)), Eigen::Vector3d(0.02, 0.0, 0.5));
  const core::Pointmap pm2 = infer::sphere_pointmap(cam, cam2_from_world, Eigen::Vector3d::Zero(), 0.21);
  const core::Rigid3d cam1_from_cam2 = cam1_from_world * cam2_from_world.inverse();
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (int v = 0; v < side; ++v) {
    for (int u = 0; u < side; ++u) {
      const auto p = pm2.at(u, v);
      if (!(p.z() > 0.0f)) continue;
      Eigen::Vector3d x = cam1_from_cam2 * p.cast<double>();
      if (rng.bernoulli(outliers)) {
        x = Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.3, 0.8));
      } else {
        for (int c = 0; c < 3; ++c) x[c] += 0.0005 * rng.normal();
      }
      points.push_back(x);
      pixels.emplace_back(u, v);
      if (static_cast<int>(points.size()) == num_points) break;
    }
    if (static_cast<int>(points.size()) == num_points) break;
  }
  infer::PnpOptions o;
  o.ransac_sample = ransac_sample;
  std::vector<double> ms, cpu_ms;
  infer::PnpResult r;
  for (int k = 0; k < repeats; ++k) {
    core::Timer t;
    const std::clock_t c0 = std::clock();
    r = infer::solve_pnp_ransac(points, pixels, cam, o);
    cpu_ms.push_back(1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    ms.push_back(t.milliseconds());
  }
  const core::Rigid3d gt = cam2_from_world * cam1_from_world.inverse();
  json out = {{"bench", "pnp"}, {"points", points.size()}, {"outlier_fraction", outliers},
              {"ransac_sample", ransac_sample}, {"repeats", repeats}, {"median_ms", core::median(ms)}, {"median_cpu_ms", core::median(cpu_ms)},
              {"min_ms", *std::min_element(ms.begin(), ms.end())}, {"ok", r.ok}, {"inliers", r.num_inliers},
              {"rotation_error_deg", r.ok ? core::rad_to_deg(core::rotation_distance(r.cam2_from_cam1, gt)) : -1.0},
              {"translation_error_m", r.ok ? core::translation_distance(r.cam2_from_cam1, gt) : -1.0}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"infer/ benchmarks: averaging at scale, PnP RANSAC"};
  app.require_subcommand(1);
  int frames = 1000, repeats = 3, points = 50000, ransac_sample = infer::PnpOptions{}.ransac_sample;
  double outliers = 0.1, pnp_outliers = 0.2;
  std::string method = "shonan";
  auto* avg = app.add_subcommand("averaging", "rotation + translation averaging on a complete graph");
  avg->add_option("--frames", frames)->capture_default_str();
  avg->add_option("--method", method, "shonan | shonan-huber | chordal-irls")->capture_default_str();
  avg->add_option("--outliers", outliers, "fraction of corrupted edges")->capture_default_str();
  avg->add_option("--repeats", repeats)->capture_default_str();
  auto* pnp = app.add_subcommand("pnp", "PnP RANSAC on a pointmap pair");
  pnp->add_option("--points", points)->capture_default_str();
  pnp->add_option("--outliers", pnp_outliers)->capture_default_str();
  pnp->add_option("--ransac-sample", ransac_sample, "0 = RANSAC on all points (the old behaviour)")->capture_default_str();
  pnp->add_option("--repeats", repeats)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (avg->parsed()) return bench_averaging(frames, method, outliers, repeats);
  return bench_pnp(points, pnp_outliers, repeats, ransac_sample);
}
