#include "datagen/mano_model.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <map>

#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/rng.h"
#include "core/io/npy.h"

namespace host3r::datagen {
namespace {

namespace fs = std::filesystem;

struct NpyEntry {
  std::vector<int64_t> shape;
  std::vector<double> values;
};

void write_npz(const fs::path& path, const std::map<std::string, NpyEntry>& arrays, bool compress = false) {
  core::NpzWriter writer;
  for (const auto& [key, e] : arrays) writer.add<double>(key, e.shape, std::span<const double>(e.values));
  writer.write(path, compress);
}

constexpr int kN = 778, kS = 10;

std::map<std::string, NpyEntry> synthetic_mano(uint64_t seed) {
  core::Rng rng(seed);
  auto random = [&](std::vector<int64_t> shape, double scale) {
    NpyEntry e{shape, {}};
    int64_t n = 1;
    for (auto s : shape) n *= s;
    for (int64_t i = 0; i < n; ++i) e.values.push_back(scale * rng.normal());
    return e;
  };
  std::map<std::string, NpyEntry> a;
  a["v_template"] = random({kN, 3}, 0.05);
  a["shapedirs"] = random({kN, 3, kS}, 0.002);
  a["posedirs"] = random({kN, 3, 135}, 0.001);
  NpyEntry jreg{{16, kN}, std::vector<double>(16 * kN, 0.0)};
  for (int k = 0; k < 16; ++k) {
    for (int t = 0; t < 6; ++t) jreg.values[k * kN + rng.uniform_int(0, kN - 1)] += 1.0 / 6.0;
  }
  a["J_regressor"] = jreg;
  NpyEntry w{{kN, 16}, {}};
  for (int v = 0; v < kN; ++v) {
    std::vector<double> row(16);
    double sum = 0;
    for (auto& x : row) sum += (x = rng.uniform() < 0.25 ? rng.uniform() : 0.0);
    if (sum == 0) row[v % 16] = sum = 1.0;
    for (auto& x : row) w.values.push_back(x / sum);
  }
  a["weights"] = w;
  NpyEntry kin{{2, 16}, {}};
  for (int k = 0; k < 16; ++k) kin.values.push_back(k == 0 ? 4294967295.0 : ((k - 1) % 3 == 0 ? 0 : k - 1));
  for (int k = 0; k < 16; ++k) kin.values.push_back(k);
  a["kintree_table"] = kin;
  NpyEntry faces{{1538, 3}, {}};
  for (int i = 0; i < 1538 * 3; ++i) faces.values.push_back(rng.uniform_int(0, kN - 1));
  a["f"] = faces;
  a["hands_components"] = random({45, 45}, 0.3);
  a["hands_mean"] = random({45}, 0.1);
  return a;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / fmt::format("host3r_mano_{}_{}", ::getpid(), name);
}

// MANO's LBS written out independently of hand_model.cpp: 4x4 transforms, dense weights.
std::vector<Eigen::Vector3d> reference_lbs(const std::map<std::string, NpyEntry>& a, const Eigen::VectorXd& pose,
                                           const Eigen::VectorXd& beta, const Eigen::Vector3d& trans,
                                           std::vector<Eigen::Vector3d>* joints_out) {
  const auto& vt = a.at("v_template").values;
  const auto& sd = a.at("shapedirs").values;
  const auto& pd = a.at("posedirs").values;
  const auto& jr = a.at("J_regressor").values;
  const auto& w = a.at("weights").values;
  std::vector<double> vs(kN * 3);
  for (int v = 0; v < kN; ++v)
    for (int c = 0; c < 3; ++c) {
      double x = vt[v * 3 + c];
      for (int s = 0; s < kS; ++s) x += sd[(v * 3 + c) * kS + s] * beta[s];
      vs[v * 3 + c] = x;
    }
  std::vector<Eigen::Vector3d> j(16, Eigen::Vector3d::Zero());
  for (int k = 0; k < 16; ++k)
    for (int v = 0; v < kN; ++v)
      for (int c = 0; c < 3; ++c) j[k][c] += jr[k * kN + v] * vs[v * 3 + c];
  std::vector<Eigen::Matrix3d> r(16);
  for (int k = 0; k < 16; ++k) {
    const Eigen::Vector3d aa = pose.segment<3>(3 * k);
    r[k] = aa.norm() > 0 ? Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
  }
  std::vector<double> feat;
  for (int k = 1; k < 16; ++k)
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) feat.push_back(r[k](row, col) - (row == col ? 1.0 : 0.0));
  for (int v = 0; v < kN; ++v)
    for (int c = 0; c < 3; ++c)
      for (int f = 0; f < 135; ++f) vs[v * 3 + c] += pd[(v * 3 + c) * 135 + f] * feat[f];
  const int parent[16] = {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14};
  std::vector<Eigen::Matrix4d> g(16);
  for (int k = 0; k < 16; ++k) {
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    local.topLeftCorner<3, 3>() = r[k];
    local.topRightCorner<3, 1>() = parent[k] < 0 ? j[k] : Eigen::Vector3d(j[k] - j[parent[k]]);
    g[k] = parent[k] < 0 ? local : Eigen::Matrix4d(g[parent[k]] * local);
  }
  if (joints_out) {
    joints_out->clear();
    for (int k = 0; k < 16; ++k) joints_out->push_back(g[k].topRightCorner<3, 1>() + trans);
  }
  for (int k = 0; k < 16; ++k) {
    Eigen::Matrix4d rest = Eigen::Matrix4d::Identity();
    rest.topRightCorner<3, 1>() = -j[k];
    g[k] = g[k] * rest;
  }
  std::vector<Eigen::Vector3d> out;
  for (int v = 0; v < kN; ++v) {
    Eigen::Matrix4d t = Eigen::Matrix4d::Zero();
    for (int k = 0; k < 16; ++k) t += w[v * 16 + k] * g[k];
    const Eigen::Vector4d p(vs[v * 3], vs[v * 3 + 1], vs[v * 3 + 2], 1.0);
    out.push_back((t * p).head<3>() + trans);
  }
  return out;
}

TEST(ManoModel, SyntheticNpzReproducesHandComputedLbs) {
  const auto arrays = synthetic_mano(3);
  const fs::path path = temp_file("synthetic.npz");
  write_npz(path, arrays, /*compress=*/true);
  const HandModel model = load_mano_npz(path);
  fs::remove(path);
  ASSERT_TRUE(model.is_mano());
  EXPECT_EQ(model.num_vertices(), static_cast<size_t>(kN));
  EXPECT_EQ(model.faces().size(), 1538u);
  EXPECT_EQ(model.num_shape_params(), kS);
  core::Rng rng(11);
  for (int trial = 0; trial < 3; ++trial) {
    HandPose pose;
    for (int i = 0; i < 48; ++i) pose[i] = 0.4 * rng.normal();
    Eigen::VectorXd beta(kS);
    for (int s = 0; s < kS; ++s) beta[s] = rng.normal();
    const Eigen::Vector3d trans(rng.normal(), rng.normal(), rng.normal());
    std::vector<Eigen::Vector3d> ref_joints;
    const auto ref = reference_lbs(arrays, pose, beta, trans, &ref_joints);
    const HandOutput out = model.forward(pose, beta, trans);
    double max_err = 0;
    for (int v = 0; v < kN; ++v) max_err = std::max(max_err, (out.vertices[v] - ref[v]).norm());
    EXPECT_LT(max_err, 1e-12);
    for (int k = 0; k < 16; ++k) EXPECT_LT((out.joints[k] - ref_joints[k]).norm(), 1e-12);
    // The shape built into the model gives the same hand.
    const HandOutput baked = model.with_shape(beta).forward(pose, {}, trans);
    for (int v = 0; v < kN; v += 7) EXPECT_LT((baked.vertices[v] - out.vertices[v]).norm(), 1e-10);
    for (int k = 0; k < 16; ++k) EXPECT_LT((baked.joints[k] - out.joints[k]).norm(), 1e-10);
    const int tips[5] = {745, 317, 444, 556, 673};
    for (int t = 0; t < 5; ++t) EXPECT_EQ(out.keypoints[16 + t], out.vertices[tips[t]]);
  }
  // PCA pose: hands_mean + coeffs . components.
  Eigen::VectorXd coeffs(6);
  coeffs << 0.5, -1.0, 0.2, 0.0, 0.3, 1.5;
  const HandPose pca = model.pose_from_pca(coeffs, Eigen::Vector3d(0.1, 0.2, 0.3));
  for (int i = 0; i < 45; ++i) {
    double expected = arrays.at("hands_mean").values[i];
    for (int c = 0; c < 6; ++c) expected += coeffs[c] * arrays.at("hands_components").values[c * 45 + i];
    EXPECT_NEAR(pca[3 + i], expected, 1e-12);
  }
  EXPECT_EQ(pca[0], 0.1);
}

TEST(ManoModel, BadFilesNameTheArrayAndShapes) {
  auto arrays = synthetic_mano(4);
  const fs::path path = temp_file("bad.npz");
  arrays["posedirs"].shape = {kN, 3, 134};
  arrays["posedirs"].values.resize(kN * 3 * 134);
  write_npz(path, arrays);
  try {
    load_mano_npz(path);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'posedirs' has shape [778,3,134], expected [778,3,135]"), std::string::npos)
        << e.what();
  }
  arrays = synthetic_mano(4);
  arrays.erase("weights");
  write_npz(path, arrays);
  try {
    load_mano_npz(path);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing array 'weights'"), std::string::npos) << e.what();
  }
  arrays = synthetic_mano(4);
  arrays["kintree_table"].values[5] = 0;  // joint 5's parent should be 4
  write_npz(path, arrays);
  EXPECT_THROW(load_mano_npz(path), core::InputError);
  core::write_file_atomic(path, std::string("not a zip file at all, but long enough"));
  EXPECT_THROW(load_mano_npz(path), core::InputError);
  fs::remove(path);
}

}  // namespace
}  // namespace host3r::datagen
