#include "datagen/mano_model.h"

#include <fmt/ranges.h>

#include <cmath>

#include "core/util/check.h"
#include "core/util/log.h"
#include "core/io/npy.h"

namespace host3r::datagen {

namespace {

struct Loaded {
  std::vector<int64_t> shape;
  std::vector<double> values;
};

// Reads `key` as doubles and checks its shape (-1 = any extent) and finiteness.
Loaded require(const core::NpzFile& npz, const std::string& key, const std::vector<int64_t>& shape) {
  const std::string file = npz.path().string();
  if (!npz.contains(key))
    core::throw_input_error("{}: missing array '{}' (has: {})", file, key, fmt::join(npz.names(), ", "));
  const core::NpyArray a = npz.read(key);
  bool ok = a.shape.size() == shape.size();
  for (size_t d = 0; ok && d < shape.size(); ++d) ok = shape[d] < 0 || a.shape[d] == shape[d];
  if (!ok) {
    std::vector<std::string> want;
    for (int64_t s : shape) want.push_back(s < 0 ? "*" : std::to_string(s));
    core::throw_input_error("{}: array '{}' has shape [{}], expected [{}]", file, key, fmt::join(a.shape, ","),
                            fmt::join(want, ","));
  }
  Loaded out{a.shape, a.to_f64()};
  for (size_t i = 0; i < out.values.size(); ++i)
    if (!std::isfinite(out.values[i]))
      core::throw_input_error("{}: array '{}' has a non-finite value at {}", file, key, i);
  return out;
}

}  // namespace

HandModel load_mano_npz(const std::filesystem::path& path, const ManoOptions& options) {
  const std::string file = path.string();
  const core::NpzFile npz = core::NpzFile::open(path);
  const Loaded vt = require(npz, "v_template", {-1, 3});
  const int64_t n = vt.shape[0];
  const std::string faces_key = npz.contains("faces") ? "faces" : "f";
  const Loaded faces = require(npz, faces_key, {-1, 3});
  const Loaded shapedirs = require(npz, "shapedirs", {n, 3, -1});
  const Loaded posedirs = require(npz, "posedirs", {n, 3, 9 * (kNumHandJoints - 1)});
  const Loaded jreg = require(npz, "J_regressor", {kNumHandJoints, n});
  const Loaded weights = require(npz, "weights", {n, kNumHandJoints});
  const Loaded kintree = require(npz, "kintree_table", {2, kNumHandJoints});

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
  if (npz.contains("hands_components") || npz.contains("hands_mean")) {
    const Loaded comps = require(npz, "hands_components", {-1, 45});
    const Loaded mean = require(npz, "hands_mean", {45});
    d.hands_components = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        comps.values.data(), comps.shape[0], 45);
    d.hands_mean = Eigen::Map<const Eigen::VectorXd>(mean.values.data(), 45);
  }
  HOST3R_LOG_INFO("{}: MANO model with {} vertices, {} faces, {} shape parameters", file, n, d.faces.size(), s);
  return HandModel(std::move(d));
}

}  // namespace host3r::datagen
