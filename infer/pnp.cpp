#include "infer/pnp.h"

#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"

#include <Eigen/Cholesky>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace host3r::infer {

void PnpOptions::check() const {
  if (!(reprojection_px > 0.0))
    core::throw_input_error("pnp.reprojection_px: expected > 0, got {}", reprojection_px);
  if (max_iterations < 1)
    core::throw_input_error("pnp.max_iterations: expected >= 1, got {}", max_iterations);
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0))
    core::throw_input_error("pnp.ransac_confidence: expected in (0, 1), got {}", ransac_confidence);
  if (min_correspondences < 4)
    core::throw_input_error("pnp.min_correspondences: expected >= 4, got {}", min_correspondences);
  if (ransac_sample < 0 || (ransac_sample > 0 && ransac_sample < min_correspondences))
    core::throw_input_error("pnp.ransac_sample: expected 0 or >= min_correspondences ({}), got {}", min_correspondences,
                            ransac_sample);
  if (refine_rounds < 0 || refine_iterations < 0)
    core::throw_input_error("pnp.refine_rounds / refine_iterations: expected >= 0, got {} / {}", refine_rounds,
                            refine_iterations);
  if (max_correspondences < 0)
    core::throw_input_error("pnp.max_correspondences: expected >= 0, got {}", max_correspondences);
}

namespace {
core::Rigid3d from_rvec_tvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r_cv;
  cv::Rodrigues(rvec, r_cv);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(r_cv, r);
  cv::cv2eigen(tvec, t);
  return {r, t};
}

// Squared reprojection error, or +inf behind the camera.
double reprojection_sq(const core::Rigid3d& pose, const Eigen::Vector3d& x, const Eigen::Vector2d& uv,
                       const core::PinholeCamera& cam) {
  const Eigen::Vector3d q = pose * x;
  if (!(q.z() > 0.0)) return std::numeric_limits<double>::infinity();
  return (cam.project(q) - uv).squaredNorm();
}

double inlier_cost(const core::Rigid3d& pose, const std::vector<Eigen::Vector3d>& points,
                   const std::vector<Eigen::Vector2d>& pixels, const std::vector<int>& inliers,
                   const core::PinholeCamera& cam) {
  double c = 0.0;
  for (int i : inliers) c += reprojection_sq(pose, points[i], pixels[i], cam);
  return c;
}

// Gauss-Newton on sum |project(T x) - uv|^2 over the inliers, T <- (exp(w) R, exp(w) t + v).
core::Rigid3d refine_gauss_newton(core::Rigid3d pose, const std::vector<Eigen::Vector3d>& points,
                                  const std::vector<Eigen::Vector2d>& pixels, const std::vector<int>& inliers,
                                  const core::PinholeCamera& cam, int iterations) {
  double cost = inlier_cost(pose, points, pixels, inliers, cam);
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i : inliers) {
      const Eigen::Vector3d q = pose * points[i];
      if (!(q.z() > 0.0)) continue;
      const double iz = 1.0 / q.z();
      const Eigen::Vector2d r(cam.fx * q.x() * iz + cam.cx - pixels[i].x(), cam.fy * q.y() * iz + cam.cy - pixels[i].y());
      Eigen::Matrix<double, 2, 3> jp;
      jp << cam.fx * iz, 0.0, -cam.fx * q.x() * iz * iz, 0.0, cam.fy * iz, -cam.fy * q.y() * iz * iz;
      Eigen::Matrix<double, 2, 6> j;
      j.leftCols<3>() = -jp * core::so3::hat(q);
      j.rightCols<3>() = jp;
      jtj.noalias() += j.transpose() * j;  // fixed-size: inlined (rankUpdate took a GEMM path per point)
      jtr.noalias() += j.transpose() * r;
    }
    const Eigen::Matrix<double, 6, 1> step = -jtj.ldlt().solve(jtr);
    const double cost_before = cost;
    if (!step.allFinite()) break;
    double scale = 1.0;
    bool improved = false;
    for (int half = 0; half < 8; ++half, scale *= 0.5) {
      const Eigen::Matrix3d dr = core::so3::exp(Eigen::Vector3d(scale * step.head<3>()));
      const core::Rigid3d trial(dr * pose.rotation, dr * pose.translation + scale * step.tail<3>());
      const double c = inlier_cost(trial, points, pixels, inliers, cam);
      if (c <= cost) {
        improved = c < cost;
        pose = trial;
        cost = c;
        break;
      }
    }
    if (!improved || step.norm() < 1e-10 || cost_before - cost <= 1e-12 * cost_before) break;
  }
  return pose;
}

std::vector<int> select_inliers(const core::Rigid3d& pose, const std::vector<Eigen::Vector3d>& points,
                                const std::vector<Eigen::Vector2d>& pixels, const core::PinholeCamera& cam,
                                double thr2) {
  std::vector<int> in;
  for (size_t i = 0; i < points.size(); ++i)
    if (reprojection_sq(pose, points[i], pixels[i], cam) <= thr2) in.push_back(static_cast<int>(i));
  return in;
}
}  // namespace

PnpResult solve_pnp_ransac(const std::vector<Eigen::Vector3d>& points,
                           const std::vector<Eigen::Vector2d>& pixels,
                           const core::PinholeCamera& camera2, const PnpOptions& options,
                           const std::vector<int>& pixel_ids) {
  HOST3R_CHECK(points.size() == pixels.size());
  HOST3R_CHECK(pixel_ids.empty() || pixel_ids.size() == points.size());
  options.check();
  PnpResult result;
  result.num_correspondences = static_cast<int>(points.size());
  if (result.num_correspondences < options.min_correspondences) {
    result.failure = fmt::format("{} correspondences, need {}", points.size(), options.min_correspondences);
    return result;
  }
  // RANSAC sample: a seeded partial Fisher-Yates shuffle, so a run is reproducible.
  std::vector<int> sample(points.size());
  std::iota(sample.begin(), sample.end(), 0);
  if (options.ransac_sample > 0 && static_cast<int>(sample.size()) > options.ransac_sample) {
    core::Rng rng(static_cast<uint64_t>(options.seed), 0x706e70);
    for (int k = 0; k < options.ransac_sample; ++k)
      std::swap(sample[k], sample[rng.uniform_int(k, static_cast<int64_t>(sample.size()) - 1)]);
    sample.resize(options.ransac_sample);
    std::sort(sample.begin(), sample.end());
  }
  std::vector<cv::Point3d> object(sample.size());
  std::vector<cv::Point2d> image(sample.size());
  for (size_t k = 0; k < sample.size(); ++k) {
    const int i = sample[k];
    object[k] = {points[i].x(), points[i].y(), points[i].z()};
    image[k] = {pixels[i].x(), pixels[i].y()};
  }
  cv::Mat k;
  cv::eigen2cv(camera2.K(), k);
  cv::UsacParams params;
  params.confidence = options.ransac_confidence;
  params.isParallel = false;
  params.loIterations = 10;
  params.loMethod = cv::LOCAL_OPTIM_INNER_LO;
  params.loSampleSize = 14;
  params.maxIterations = options.max_iterations;
  params.randomGeneratorState = options.seed;
  params.sampler = cv::SAMPLING_UNIFORM;
  params.score = cv::SCORE_METHOD_MSAC;
  params.threshold = options.reprojection_px;
  cv::Mat rvec, tvec;
  std::vector<int> sample_inliers;
  bool found = false;
  try {
    found = cv::solvePnPRansac(object, image, k, cv::noArray(), rvec, tvec, sample_inliers, params);
  } catch (const cv::Exception& e) {
    result.failure = std::string("OpenCV solvePnPRansac: ") + e.what();
    return result;
  }
  const int min_sample_inliers =
      static_cast<int>(std::ceil(static_cast<double>(options.min_inliers) * sample.size() / points.size()));
  if (!found || static_cast<int>(sample_inliers.size()) < std::max(4, min_sample_inliers)) {
    result.failure = fmt::format("RANSAC found {} inliers of {} sampled ({} in all), need {}", sample_inliers.size(),
                                 sample.size(), points.size(), options.min_inliers);
    return result;
  }
  core::Rigid3d cam2_from_cam1 = from_rvec_tvec(rvec, tvec);
  const double thr2 = options.reprojection_px * options.reprojection_px;
  std::vector<int> inliers = select_inliers(cam2_from_cam1, points, pixels, camera2, thr2);
  if (options.refine) {
    for (int round = 0; round < options.refine_rounds && static_cast<int>(inliers.size()) >= 3; ++round) {
      cam2_from_cam1 = refine_gauss_newton(cam2_from_cam1, points, pixels, inliers, camera2, options.refine_iterations);
      std::vector<int> next = select_inliers(cam2_from_cam1, points, pixels, camera2, thr2);
      const bool same = next == inliers;
      inliers.swap(next);
      if (same) break;
    }
  }
  // Statistics describe the returned pose.
  result.inlier_pixels.clear();
  double sum_err = 0.0;
  for (int i : inliers) {
    sum_err += std::sqrt(reprojection_sq(cam2_from_cam1, points[i], pixels[i], camera2));
    result.inlier_pixels.push_back(pixel_ids.empty() ? i : pixel_ids[i]);
  }
  const int count = static_cast<int>(inliers.size());
  result.num_inliers = count;
  result.inlier_ratio = static_cast<double>(count) / result.num_correspondences;
  result.mean_reprojection_px = count > 0 ? sum_err / count : 0.0;
  if (count < options.min_inliers) {
    result.failure = fmt::format("{} inliers after refinement, need {}", count, options.min_inliers);
    return result;
  }
  result.ok = true;
  result.cam2_from_cam1 = cam2_from_cam1;
  result.cam1_from_cam2 = cam2_from_cam1.inverse();
  return result;
}

PnpResult relative_pose_from_pointmap(const core::Pointmap& pts3d_in_other_view,
                                      std::span<const float> confidence2,
                                      const core::PinholeCamera& camera2, const PnpOptions& options) {
  const int w = pts3d_in_other_view.width, h = pts3d_in_other_view.height;
  HOST3R_CHECK_MSG(confidence2.empty() || confidence2.size() == pts3d_in_other_view.num_pixels(),
                   "confidence has {} values, pointmap {} x {}", confidence2.size(), w, h);
  std::vector<int> finite;
  for (int i = 0; i < w * h; ++i) {
    const float* p = pts3d_in_other_view.xyz.data() + 3 * static_cast<size_t>(i);
    // (0, 0, 0) is the pointmaps' "no surface" value (core/geometry/pointmap.h).
    const bool zero = p[0] == 0.0f && p[1] == 0.0f && p[2] == 0.0f;
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]) && !zero) finite.push_back(i);
  }
  double threshold = options.confidence_threshold;
  if (!confidence2.empty() && options.confidence_quantile > 0.0 && !finite.empty()) {
    // Over the pixels in play: a confidence of 0 marks a pixel left out (outside the mask).
    std::vector<float> conf;
    conf.reserve(finite.size());
    for (int i : finite)
      if (confidence2[static_cast<size_t>(i)] > 0.0f) conf.push_back(confidence2[static_cast<size_t>(i)]);
    if (conf.empty()) conf.push_back(0.0f);
    const size_t q = std::min(conf.size() - 1, static_cast<size_t>(options.confidence_quantile * double(conf.size())));
    std::nth_element(conf.begin(), conf.begin() + static_cast<std::ptrdiff_t>(q), conf.end());
    // Strictly above the threshold takes part: step just below the quantile value.
    threshold = std::min(threshold, std::nextafter(double(conf[q]), 0.0));
  }
  std::vector<int> ids;
  for (int i : finite)
    if (confidence2.empty() || confidence2[static_cast<size_t>(i)] > threshold) ids.push_back(i);
  if (options.max_correspondences > 0 && static_cast<int>(ids.size()) > options.max_correspondences) {
    std::vector<int> sub(options.max_correspondences);
    const double step = static_cast<double>(ids.size()) / options.max_correspondences;
    for (int k = 0; k < options.max_correspondences; ++k) sub[k] = ids[static_cast<size_t>(k * step)];
    ids.swap(sub);
  }
  std::vector<Eigen::Vector3d> points(ids.size());
  std::vector<Eigen::Vector2d> pixels(ids.size());
  for (size_t k = 0; k < ids.size(); ++k) {
    const float* p = pts3d_in_other_view.xyz.data() + 3 * static_cast<size_t>(ids[k]);
    points[k] = Eigen::Vector3d(p[0], p[1], p[2]);
    pixels[k] = Eigen::Vector2d(ids[k] % w, ids[k] / w);
  }
  return solve_pnp_ransac(points, pixels, camera2, options, ids);
}

core::Rigid3d mean_relative_pose(const core::Rigid3d& a, const core::Rigid3d& b) {
  const Eigen::Matrix3d r =
      core::so3::project_to_rotation(a.rotation * core::so3::exp(0.5 * core::so3::log(a.rotation.transpose() * b.rotation)));
  const double la = a.translation.norm(), lb = b.translation.norm();
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();
  if (la > 0.0) dir += a.translation / la;
  if (lb > 0.0) dir += b.translation / lb;
  const double n = dir.norm();
  const Eigen::Vector3d t = n > 1e-9 ? Eigen::Vector3d(dir / n * (0.5 * (la + lb))) : a.translation;
  return core::Rigid3d(r, t);
}

}  // namespace host3r::infer
