#include "datagen/mano_model.h"

#include <fmt/ranges.h>

#include <cmath>

#include "core/util/check.h"
#include "core/util/log.h"
#include "datagen/npz_lite.h"

namespace host3r::datagen {

namespace {

using npz_lite::Array;

const Array& require(const std::map<std::string, Array>& arrays, const std::string& key,
                     const std::vector<int64_t>& shape, const std::string& file) {
  const auto it = arrays.find(key);
  if (it == arrays.end()) {
    std::vector<std::string> names;
    for (const auto& [k, v] : arrays) names.push_back(k);
    core::throw_input_error("{}: missing array '{}' (has: {})", file, key, fmt::join(names, ", "));
  }
  const Array& a = it->second;
  bool ok = a.shape.size() == shape.size();
  for (size_t d = 0; ok && d < shape.size(); ++d) ok = shape[d] < 0 || a.shape[d] == shape[d];
  if (!ok) {
    std::vector<std::string> want;
    for (int64_t s : shape) want.push_back(s < 0 ? "*" : std::to_string(s));
    core::throw_input_error("{}: array '{}' has shape [{}], expected [{}]", file, key, fmt::join(a.shape, ","),
                            fmt::join(want, ","));
  }
  for (size_t i = 0; i < a.values.size(); ++i)
    if (!std::isfinite(a.values[i])) core::throw_input_error("{}: array '{}' has a non-finite value at {}", file, key, i);
  return a;
}

}  // namespace

HandModel load_mano_npz(const std::filesystem::path& path, const ManoOptions& options) {
  const std::string file = path.string();
  const auto arrays = npz_lite::read_npz(path);
  const Array& vt = require(arrays, "v_template", {-1, 3}, file);
  const int64_t n = vt.shape[0];
  const std::string faces_key = arrays.count("faces") ? "faces" : "f";
  const Array& faces = require(arrays, faces_key, {-1, 3}, file);
  const Array& shapedirs = require(arrays, "shapedirs", {n, 3, -1}, file);
  const Array& posedirs = require(arrays, "posedirs", {n, 3, 9 * (kNumHandJoints - 1)}, file);
  const Array& jreg = require(arrays, "J_regressor", {kNumHandJoints, n}, file);
  const Array& weights = require(arrays, "weights", {n, kNumHandJoints}, file);
  const Array& kintree = require(arrays, "kintree_table", {2, kNumHandJoints}, file);

  HandModelData d;
  d.name = path.stem().string();
  for (int64_t i = 0; i < n; ++i) d.vertices.emplace_back(vt.values[3 * i], vt.values[3 * i + 1], vt.values[3 * i + 2]);
  for (int64_t i = 0; i < faces.shape[0]; ++i) {
    Eigen::Vector3i f;
    for (int c = 0; c < 3; ++c) {
      const double v = faces.values[3 * i + c];
      if (v < 0 || v >= static_cast<double>(n) || v != std::floor(v))
        core::throw_input_error("{}: array '{}' row {} has vertex index {} outside 0..{}", file, faces_key, i, v, n - 1);
      f[c] = static_cast<int>(v);
    }
    d.faces.push_back(f);
  }
  const int64_t s = shapedirs.shape[2];
  d.shapedirs = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      shapedirs.values.data(), 3 * n, s);
  d.posedirs = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      posedirs.values.data(), 3 * n, 9 * (kNumHandJoints - 1));
  d.j_regressor = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      jreg.values.data(), kNumHandJoints, n);
  d.weights = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      weights.values.data(), n, kNumHandJoints);
  for (int64_t i = 0; i < n; ++i) {
    const double sum = d.weights.row(i).sum();
    if (std::abs(sum - 1.0) > 1e-3 || d.weights.row(i).minCoeff() < 0)
      core::throw_input_error("{}: array 'weights' row {} sums to {} (expected non-negative weights summing to 1)",
                              file, i, sum);
  }
  for (int k = 0; k < kNumHandJoints; ++k) {
    const double p = kintree.values[k];
    const int expected = k == 0 ? -1 : ((k - 1) % 3 == 0 ? 0 : k - 1);
    const bool root_ok = k == 0 && (p == -1.0 || p == 4294967295.0);
    if (!root_ok && p != expected)
      core::throw_input_error("{}: kintree_table parent of joint {} is {}, expected {} (MANO's joint order)", file, k,
                              p, expected);
    d.parents[k] = expected;
  }
  for (int t = 0; t < kNumFingers; ++t) {
    if (options.tip_vertices[t] < 0 || options.tip_vertices[t] >= n)
      core::throw_input_error("{}: fingertip vertex {} outside the model's 0..{} vertices", file,
                              options.tip_vertices[t], n - 1);
    d.tip_vertices[t] = options.tip_vertices[t];
  }
  if (arrays.count("hands_components") || arrays.count("hands_mean")) {
    const Array& comps = require(arrays, "hands_components", {-1, 45}, file);
    const Array& mean = require(arrays, "hands_mean", {45}, file);
    d.hands_components = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        comps.values.data(), comps.shape[0], 45);
    d.hands_mean = Eigen::Map<const Eigen::VectorXd>(mean.values.data(), 45);
  }
  HOST3R_LOG_INFO("{}: MANO model with {} vertices, {} faces, {} shape parameters", file, n, d.faces.size(), s);
  return HandModel(std::move(d));
}

}  // namespace host3r::datagen
