#include "infer/pnp.h"

#include "core/util/check.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <cmath>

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
  std::vector<cv::Point3d> object(points.size());
  std::vector<cv::Point2d> image(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    object[i] = {points[i].x(), points[i].y(), points[i].z()};
    image[i] = {pixels[i].x(), pixels[i].y()};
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
  std::vector<int> inliers;
  bool found = false;
  try {
    found = cv::solvePnPRansac(object, image, k, cv::noArray(), rvec, tvec, inliers, params);
  } catch (const cv::Exception& e) {
    result.failure = std::string("OpenCV solvePnPRansac: ") + e.what();
    return result;
  }
  if (!found || static_cast<int>(inliers.size()) < options.min_inliers) {
    result.failure = fmt::format("RANSAC found {} inliers of {}, need {}", inliers.size(), points.size(),
                                 options.min_inliers);
    return result;
  }
  if (options.refine) {
    std::vector<cv::Point3d> in_obj;
    std::vector<cv::Point2d> in_img;
    for (int i : inliers) {
      in_obj.push_back(object[i]);
      in_img.push_back(image[i]);
    }
    cv::solvePnPRefineLM(in_obj, in_img, k, cv::noArray(), rvec, tvec,
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-12));
  }
  const core::Rigid3d cam2_from_cam1 = from_rvec_tvec(rvec, tvec);
  // Inliers re-counted with the final pose, so the statistics describe the returned pose.
  result.inlier_pixels.clear();
  double sum_err = 0.0;
  int count = 0;
  const double thr2 = options.reprojection_px * options.reprojection_px;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = cam2_from_cam1 * points[i];
    if (!(p.z() > 0.0)) continue;
    const double e2 = (camera2.project(p) - pixels[i]).squaredNorm();
    if (!(e2 <= thr2)) continue;
    sum_err += std::sqrt(e2);
    ++count;
    result.inlier_pixels.push_back(pixel_ids.empty() ? static_cast<int>(i) : pixel_ids[i]);
  }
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
  std::vector<int> ids;
  for (int i = 0; i < w * h; ++i) {
    const float* p = pts3d_in_other_view.xyz.data() + 3 * static_cast<size_t>(i);
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) continue;
    if (!confidence2.empty() && !(confidence2[i] > options.confidence_threshold)) continue;
    ids.push_back(i);
  }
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

}  // namespace host3r::infer
