#include "train/pair_data.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <functional>
#include <unistd.h>

#include <Eigen/Geometry>
#include <hdf5.h>

#include <cmath>
#include <fstream>

#include "core/io/image.h"
#include "core/io/io_test_util.h"
#include "core/util/check.h"
#include "datagen/mv_shard.h"
#include "train/testing/pair_checks.h"
#include "train/testing/synthetic_shards.h"
#include "train/validation.h"

namespace host3r::train {
namespace {

namespace fs = std::filesystem;
using testing::expect_consistent;

class PairDataTest : public testing::SyntheticShardsTest {};

TEST_F(PairDataTest, GroundTruthAndIntrinsicsStayConsistentUnderAugmentation) {
  const SceneIndex index(dir_);
  ASSERT_EQ(index.scenes().size(), 4u);
  const PairSampler sampler(index, options());
  // Scale 48/64 = 0.75 (no zoom): a target pixel reads the nearest source pixel, at most half
  // a source pixel (0.375 target pixels) away, plus the zoom's share.
  expect_consistent(sampler.make_pair(0, 0, 1, 0, nullptr), 0.5);
  core::Rng rng(9);
  for (int k = 0; k < 4; ++k) expect_consistent(sampler.make_pair(k, 1, 2, 0, &rng), 0.5);
}

// Largest |offset| of a valid pixel's far edge from the image centre, as a share of the
// half-size, on the tighter axis: 1 = the hand-object touches the border.
double fill_of(const PairSample& p, const std::vector<uint8_t>& valid) {
  const core::PixelExtent e = core::pixel_extent_about(p.width, p.height, 0.5 * p.width, 0.5 * p.height,
                                                       [&](int u, int v) { return valid[size_t(v * p.width + u)] != 0; });
  return std::max(e.x / (0.5 * p.width), e.y / (0.5 * p.height));
}

TEST_F(PairDataTest, HandObjectCropKeepsThePrincipalPointCentredAndFillsTheCrop) {
  const SceneIndex index(dir_);
  DataOptions o = options();
  o.crop = "hand-object";
  o.crop_margin = 0.1;
  o.max_zoom = 1.5;
  const PairSampler image_crop(index, options());
  const PairSampler sampler(index, o);
  core::Rng rng(4);
  for (int k = 0; k < 4; ++k) {
    const PairSample det = sampler.make_pair(k, 0, 1, 0, nullptr);
    const PairSample rnd = sampler.make_pair(k, 1, 2, 0, &rng);
    for (const PairSample* p : {&det, &rnd}) {
      // The crop is centred on the principal point up to the integer crop offset.
      for (const core::PinholeCamera* c : {&p->camera1, &p->camera2}) {
        EXPECT_NEAR(c->cx, 0.5 * p->width - 0.5, 0.5 + 1e-9) << "scene " << k;
        EXPECT_NEAR(c->cy, 0.5 * p->height - 0.5, 0.5 + 1e-9) << "scene " << k;
      }
      // Nearest-pixel GT: a target pixel is at most half a source pixel (s / 2 target pixels)
      // from the point it carries.
      const double s = p->camera1.fx / index.read_view(k, p->view1).camera.fx;
      const double s2 = p->camera2.fx / index.read_view(k, p->view2).camera.fx;
      expect_consistent(*p, 0.5 * std::max({s, s2, 1.0}) + 1e-6);
    }
    // Deterministic draw: zoomed until the hand-object reaches the inner (1 - margin) part, to
    // within a source pixel (and a target pixel of integer crop offset and nearest sampling);
    // a random draw zooms out by at most max_zoom.
    const double s1 = det.camera1.fx / index.read_view(k, 0).camera.fx;
    const double f = fill_of(det, det.valid1);
    EXPECT_LE(f, 0.9 + 1.0 / (0.5 * det.height)) << "scene " << k;
    EXPECT_GE(f, 0.9 - 2.0 * s1 / (0.5 * det.height)) << "scene " << k;
    EXPECT_GT(s1, image_crop.make_pair(k, 0, 1, 0, nullptr).camera1.fx / index.read_view(k, 0).camera.fx);
    const double fr = fill_of(rnd, rnd.valid1);
    EXPECT_LE(fr, 0.9 + 1.0 / (0.5 * rnd.height));
    EXPECT_GE(fr, 0.9 / 1.5 - 2.0 * s1 / (0.5 * rnd.height));
  }
  o.crop = "box";
  EXPECT_THROW(PairSampler(index, o), core::InputError);
  o.crop = "hand-object";
  o.crop_margin = 0.5;
  EXPECT_THROW(PairSampler(index, o), core::InputError);
}

// Validation's pose from exact pointmaps (the GT of both orders) is the GT relative pose;
// rotating view B's points in A by delta leaves the backward direction exact, so the
// one-direction error is about delta and the two-direction mean's about delta / 2.
TEST_F(PairDataTest, ValidationPoseOfExactPointmaps) {
  const SceneIndex index(dir_);
  DataOptions o = options();
  o.crop = "hand-object";  // principal point at the centre, as validation's PnP assumes
  o.resolutions = {{64, 48}};
  const PairSampler sampler(index, o);
  for (int k = 0; k < 3; ++k) {
    const PairSample p = sampler.make_pair(k, 0, 2, 0, nullptr);
    const PairSample q = p.swapped();
    const std::vector<float> conf(size_t(p.width * p.height), 10.0f);
    const PairPoseErrors exact =
        pair_pose_errors(p, p.pts1.data(), p.pts2.data(), conf.data(), q.pts1.data(), q.pts2.data(), conf.data());
    ASSERT_TRUE(exact.forward_ok) << "scene " << k;
    // Not zero at 64 x 48: the focal comes from Weiszfeld with the principal point at
    // (W/2, H/2), which the crop's integer offset keeps only to ~0.4 px (1.4% focal error on
    // one of these scenes, 1.4 deg of rotation).
    EXPECT_LT(exact.rotation_deg, 2.0) << "scene " << k;
    EXPECT_LT(exact.rotation_both_deg, 2.0) << "scene " << k;
    EXPECT_LT(exact.translation_both_deg, 3.0) << "scene " << k;
    const double delta = 16.0;
    const Eigen::Matrix3f r = Eigen::AngleAxisf(float(delta * M_PI / 180.0), Eigen::Vector3f(0.2f, 1.0f, 0.1f).normalized())
                                  .toRotationMatrix();
    std::vector<float> rotated = p.pts2;
    for (size_t i = 0; i + 2 < rotated.size(); i += 3) {
      const Eigen::Vector3f x = r * Eigen::Vector3f(rotated[i], rotated[i + 1], rotated[i + 2]);
      for (int c = 0; c < 3; ++c) rotated[i + size_t(c)] = x[c];
    }
    const PairPoseErrors off =
        pair_pose_errors(p, p.pts1.data(), rotated.data(), conf.data(), q.pts1.data(), q.pts2.data(), conf.data());
    EXPECT_NEAR(off.rotation_deg, delta, 2.0) << "scene " << k;
    EXPECT_NEAR(off.rotation_both_deg, 0.5 * delta, 2.0) << "scene " << k;
    // Estimated angle: the true one for exact pointmaps, half of it when both orders'
    // pointmaps carry the pose with its rotation angle halved (the shrinkage that
    // ValidationResult::rotation_both_scale reports).
    ASSERT_GT(exact.gt_rotation_deg, 10.0) << "scene " << k;
    EXPECT_NEAR(exact.rotation_both_angle_deg, exact.gt_rotation_deg, 2.0) << "scene " << k;
    // 3-D alignment needs no focal or principal point: exact up to float rounding.
    EXPECT_LT(exact.rotation_procrustes_deg, 0.05) << "scene " << k;
    EXPECT_LT(exact.translation_procrustes_deg, 0.05) << "scene " << k;
    const Eigen::Matrix3d r_ab = p.cam1_from_cam2.topLeftCorner<3, 3>().cast<double>();
    const Eigen::Vector3d t_ab = p.cam1_from_cam2.topRightCorner<3, 1>().cast<double>();
    const Eigen::AngleAxisd aa(r_ab);
    const Eigen::Matrix3d r_half = Eigen::AngleAxisd(0.5 * aa.angle(), aa.axis()).toRotationMatrix();
    auto transformed = [](const std::vector<float>& pts, const Eigen::Matrix3d& rot, const Eigen::Vector3d& pre,
                          const Eigen::Vector3d& post) {
      std::vector<float> out = pts;
      for (size_t i = 0; i + 2 < out.size(); i += 3) {
        const Eigen::Vector3d x = rot * (Eigen::Vector3d(out[i], out[i + 1], out[i + 2]) + pre) + post;
        for (int c = 0; c < 3; ++c) out[i + size_t(c)] = float(x[c]);
      }
      return out;
    };
    const std::vector<float> b_in_a_half = transformed(q.pts1, r_half, Eigen::Vector3d::Zero(), t_ab);
    const std::vector<float> a_in_b_half = transformed(p.pts1, r_half.transpose(), -t_ab, Eigen::Vector3d::Zero());
    const PairPoseErrors shrunk = pair_pose_errors(p, p.pts1.data(), b_in_a_half.data(), conf.data(), q.pts1.data(),
                                                   a_in_b_half.data(), conf.data());
    EXPECT_NEAR(shrunk.rotation_both_angle_deg, 0.5 * exact.gt_rotation_deg, 2.0) << "scene " << k;
    EXPECT_NEAR(shrunk.rotation_both_deg, 0.5 * exact.gt_rotation_deg, 2.0) << "scene " << k;
    EXPECT_NEAR(shrunk.rotation_procrustes_angle_deg, 0.5 * exact.gt_rotation_deg, 0.05) << "scene " << k;
    // Rotation gain 2 (infer --rotation-gain, run.val_rotation_gain) undoes the halving: same axis,
    // twice the angle.
    const PairPoseErrors regained = pair_pose_errors(p, p.pts1.data(), b_in_a_half.data(), conf.data(), q.pts1.data(),
                                                     a_in_b_half.data(), conf.data(), 2.0);
    EXPECT_LT(regained.rotation_procrustes_deg, 0.1) << "scene " << k;
    EXPECT_NEAR(regained.rotation_procrustes_angle_deg, exact.gt_rotation_deg, 0.1) << "scene " << k;
    // One direction off by `delta` (the rotated forward pointmap): the average is delta / 2 off.
    EXPECT_NEAR(off.rotation_procrustes_deg, 0.5 * delta, 1.0) << "scene " << k;
  }
}

TEST_F(PairDataTest, SwappedPairIsTheOtherOrder) {
  const SceneIndex index(dir_);
  const PairSampler sampler(index, options());
  const PairSample p = sampler.make_pair(1, 0, 3, 0, nullptr);
  const PairSample q = p.swapped();
  expect_consistent(q, 0.5);
  const PairSample back = q.swapped();
  ASSERT_EQ(back.pts2.size(), p.pts2.size());
  for (size_t i = 0; i < p.pts2.size(); ++i) ASSERT_NEAR(back.pts2[i], p.pts2[i], 1e-6);
  EXPECT_EQ(back.img1, p.img1);
}

TEST_F(PairDataTest, MaxRotationLimitsTheDrawnPairs) {
  const SceneIndex index(dir_);
  const PairSampler all(index, options());
  DataOptions o = options();
  o.max_rotation_deg = 40.0;
  const PairSampler near(index, o);
  EXPECT_LT(near.num_candidates(0), all.num_candidates(0));
  EXPECT_GT(near.num_candidates(0), 0);
  core::Rng rng(3);
  double largest = 0.0;
  for (int k = 0; k < 24; ++k) {
    const PairSample p = near.draw(rng, 0, false);
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(p.cam1_from_cam2.topLeftCorner<3, 3>()));
    largest = std::max(largest, aa.angle() * 180.0 / M_PI);
  }
  EXPECT_LE(largest, 40.0 + 1e-9);
  o.max_rotation_deg = 0.0;
  EXPECT_THROW(PairSampler(index, o), core::InputError);
}

// data.rotation_bin_weights: each bin's share of the drawn pairs is its weight's share, the
// co-visibility redraws stay in the drawn bin, and bad weights are refused by name.
TEST_F(PairDataTest, RotationBinWeightsSetEachBinsShare) {
  const SceneIndex index(dir_);
  DataOptions o = options();
  o.rotation_bins = 6;
  o.occlusion_bins = 1;
  const auto bin_of = [&](const PairSample& p) {
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(p.cam1_from_cam2.topLeftCorner<3, 3>()));
    return std::min(int(aa.angle() * 180.0 / M_PI / o.max_rotation_deg * o.rotation_bins), o.rotation_bins - 1);
  };
  // The bins the synthetic scenes' pairs fall in (every candidate pair, both orders agree).
  std::vector<int> count(size_t(o.rotation_bins), 0);
  {
    const PairSampler uniform(index, o);
    for (int64_t s = 0; s < int64_t(index.scenes().size()); ++s)
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) ++count[size_t(bin_of(uniform.make_pair(s, a, b, 0, nullptr)))];
  }
  std::vector<int> filled;
  for (int r = 0; r < o.rotation_bins; ++r)
    if (count[size_t(r)] > 0) filled.push_back(r);
  ASSERT_GE(filled.size(), 2u) << "the synthetic scenes need pairs in two rotation bins";
  const int b1 = filled.front(), b2 = filled.back();

  o.rotation_bin_weights.assign(size_t(o.rotation_bins), 0.0);
  o.rotation_bin_weights[size_t(b1)] = 3.0;
  o.rotation_bin_weights[size_t(b2)] = 1.0;
  const PairSampler weighted(index, o);
  core::Rng rng(21);
  int in_b1 = 0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const int bin = bin_of(weighted.draw(rng, 0, false));
    ASSERT_TRUE(bin == b1 || bin == b2) << "a pair of bin " << bin << " was drawn";
    in_b1 += bin == b1;
  }
  // 3:1 -> 0.75; the binomial's standard deviation at n = 400 is 0.022.
  EXPECT_NEAR(double(in_b1) / n, 0.75, 0.07);

  // Every pair refused for co-visibility until the last draw: the redraws stay in the one bin
  // with weight.
  o.min_covisibility = 1.0;
  o.max_pair_draws = 4;
  o.rotation_bin_weights.assign(size_t(o.rotation_bins), 0.0);
  o.rotation_bin_weights[size_t(b2)] = 1.0;
  const PairSampler refused(index, o);
  for (int k = 0; k < 40; ++k) ASSERT_EQ(bin_of(refused.draw(rng, 0, false)), b2);

  // Bad weights, by name; weight only on bins without pairs, naming the data.
  const auto refuses = [&](std::vector<double> w, std::vector<std::string> words) {
    DataOptions bad = options();
    bad.rotation_bins = 6;
    bad.rotation_bin_weights = std::move(w);
    EXPECT_TRUE(core::testing::throws_input_error([&] { bad.check(); }, words));
  };
  refuses({1, 1, 1}, {"data.rotation_bin_weights", "6", "3"});
  refuses({1, 1, 1, 1, 1, -1}, {"data.rotation_bin_weights", ">= 0"});
  refuses({1, 1, 1, 1, 1, std::nan("")}, {"data.rotation_bin_weights", "finite"});
  refuses({0, 0, 0, 0, 0, 0}, {"data.rotation_bin_weights", "all be 0"});
  if (int(filled.size()) < o.rotation_bins) {
    int empty_bin = 0;
    while (count[size_t(empty_bin)] > 0) ++empty_bin;
    DataOptions none = options();
    none.rotation_bins = 6;
    none.occlusion_bins = 1;
    none.rotation_bin_weights.assign(6, 0.0);
    none.rotation_bin_weights[size_t(empty_bin)] = 1.0;
    EXPECT_TRUE(core::testing::throws_input_error([&] { PairSampler(index, none); },
                                                  {"data.rotation_bin_weights", dir_.filename().string()}));
  }
}

TEST_F(PairDataTest, ItemsDependOnlyOnSeedStepAndIndex) {
  const SceneIndex index(dir_);
  const PairSampler sampler(index, options());
  const auto whole = draw_items(sampler, 4, 7, 0, 0, 1, 8, true);
  const auto again = draw_items(sampler, 4, 7, 0, 0, 1, 8, true);
  const auto rank0 = draw_items(sampler, 4, 7, 0, 0, 2, 4, true);
  const auto rank1 = draw_items(sampler, 4, 7, 0, 1, 2, 4, true);
  ASSERT_EQ(whole.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(whole[i].img1, again[i].img1);
    const PairSample& r = i < 4 ? rank0[i] : rank1[i - 4];
    EXPECT_EQ(whole[i].img1, r.img1) << i;
    EXPECT_EQ(whole[i].pts2, r.pts2) << i;
  }
  // Symmetrised: item 2k+1 is item 2k in the other order.
  EXPECT_EQ(whole[1].img1, whole[0].img2);
  EXPECT_EQ(whole[1].view1, whole[0].view2);
  const auto other_step = draw_items(sampler, 4, 8, 0, 0, 1, 8, true);
  EXPECT_NE(other_step[0].img1, whole[0].img1);
}

TEST_F(PairDataTest, LoaderDeliversTheSameBatchesAsDirectDraws) {
  const SceneIndex index(dir_);
  const PairSampler sampler(index, options());
  BatchLoader loader(sampler, 3, 5, 2, 0, 1, 2, true, 2);
  for (int64_t step = 5; step < 7; ++step)
    for (int micro = 0; micro < 2; ++micro) {
      const Batch b = loader.next();
      EXPECT_EQ(b.step, step);
      EXPECT_EQ(b.micro, micro);
      const Batch ref = collate(draw_items(sampler, 3, step, micro, 0, 1, 2, true), false);
      EXPECT_EQ(b.img1.to_vector(), ref.img1.to_vector());
      EXPECT_EQ(b.mask2.to_vector(), ref.mask2.to_vector());
    }
}

TEST_F(PairDataTest, CovisibilityIsHighForAViewWithItself) {
  const SceneIndex index(dir_);
  const datagen::MvView v = index.read_view(0, 0);
  EXPECT_NEAR(covisibility(v, v, 0.02), 1.0, 1e-9);
}

// Overwrites element `at` of a float64 dataset of a shard in place (HDF5 C API).
void poke_f64(const fs::path& shard, const std::string& dataset, size_t at, double value) {
  const hid_t file = H5Fopen(shard.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t d = H5Dopen2(file, dataset.c_str(), H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const hid_t space = H5Dget_space(d);
  std::vector<double> v(size_t(H5Sget_simple_extent_npoints(space)));
  ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  v.at(at) = value;
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(file);
}

TEST_F(PairDataTest, NonFiniteCameraInAShardIsAnErrorNamingTheScene) {
  // Before: a NaN cam_from_world crashed the pair sampler (a rotation bin from int(NaN)).
  const fs::path bad = dir_.string() + "_nan";
  for (const auto& [dataset, at, value] : {std::tuple{"cam_from_world", size_t(16 + 3), double(NAN)},
                                          std::tuple{"cam_from_world", size_t(16 + 0), 3.0},
                                          std::tuple{"K", size_t(9 + 0), double(NAN)},
                                          std::tuple{"K", size_t(0), -100.0}}) {
    fs::remove_all(bad);
    fs::create_directories(bad);
    for (const char* f : {"shard_00000.h5", "shard_00001.h5"})
      fs::copy_file(dir_ / f, bad / f, fs::copy_options::overwrite_existing);
    poke_f64(bad / "shard_00001.h5", std::string("scene_00000003/") + dataset, at, value);
    try {
      const SceneIndex index(bad);
      for (size_t sc = 0; sc < index.scenes().size(); ++sc)
        for (int v = 0; v < 4; ++v) (void)index.read_view(int64_t(sc), v);
      const PairSampler sampler(index, DataOptions{});
      FAIL() << "no error for " << dataset << "[" << at << "] = " << value;
    } catch (const core::InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("shard_00001.h5: scene_00000003 view"), std::string::npos) << m;
      EXPECT_NE(m.find(std::string(dataset) == "K" ? "intrinsics" : "cam_from_world"), std::string::npos) << m;
    }
  }
  fs::remove_all(bad);
}

void poke_attr_i64(const fs::path& shard, const std::string& group, const std::string& attr, int64_t value) {
  const hid_t file = H5Fopen(shard.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t g = H5Gopen2(file, group.c_str(), H5P_DEFAULT);
  const hid_t a = g >= 0 ? H5Aopen(g, attr.c_str(), H5P_DEFAULT) : -1;
  const herr_t wrote = a >= 0 ? H5Awrite(a, H5T_NATIVE_INT64, &value) : -1;
  if (a >= 0) H5Aclose(a);
  if (g >= 0) H5Gclose(g);
  H5Fclose(file);
  ASSERT_GE(wrote, 0) << group << " " << attr;
}

// Replaces a scene's hand_shape by a vector of n doubles that the file never stores.
void replace_by_unallocated(const fs::path& shard, const std::string& dataset, hsize_t n) {
  const hid_t file = H5Fopen(shard.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  ASSERT_GE(H5Ldelete(file, dataset.c_str(), H5P_DEFAULT), 0);
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  const hsize_t chunk = 1 << 16;
  H5Pset_chunk(plist, 1, &chunk);
  const hid_t d = H5Dcreate2(file, dataset.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, plist, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  H5Dclose(d);
  H5Pclose(plist);
  H5Sclose(space);
  H5Fclose(file);
}

TEST_F(PairDataTest, SceneSizesThatTheShardCannotHoldAreErrorsNamingTheScene) {
  // Before: width/height attributes of 1e5 over-read silently, 1e8 crashed, and a 2 GB
  // unallocated hand_shape was read whole for every view.
  const fs::path bad = dir_.string() + "_sizes";
  const auto expect_error = [&](const std::string& what, const std::function<void(const fs::path&)>& poke,
                                const std::vector<std::string>& parts) {
    fs::remove_all(bad);
    fs::create_directories(bad);
    for (const char* f : {"shard_00000.h5", "shard_00001.h5"})
      fs::copy_file(dir_ / f, bad / f, fs::copy_options::overwrite_existing);
    poke(bad / "shard_00001.h5");
    try {
      const SceneIndex index(bad);
      for (size_t sc = 0; sc < index.scenes().size(); ++sc) (void)index.read_view(int64_t(sc), 0);
      ADD_FAILURE() << "no error for " << what;
    } catch (const core::InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("shard_00001.h5"), std::string::npos) << what << ": " << m;
      EXPECT_NE(m.find("scene_00000003"), std::string::npos) << what << ": " << m;
      for (const auto& p : parts) EXPECT_NE(m.find(p), std::string::npos) << what << ": " << m;
    }
  };
  expect_error("width 1e8", [](const fs::path& f) { poke_attr_i64(f, "scene_00000003", "width", 100000000); },
               {"width x height = 100000000 x"});
  expect_error("width 1e5", [](const fs::path& f) { poke_attr_i64(f, "scene_00000003", "width", 100000); }, {"shape"});
  expect_error("views 0", [](const fs::path& f) { poke_attr_i64(f, "scene_00000003", "views", 0); },
               {"views = 0"});
  expect_error("hand_shape 2^28", [](const fs::path& f) {
    replace_by_unallocated(f, "scene_00000003/hand_shape", hsize_t(1) << 28);
  }, {"hand_shape", "[268435456]", "at most 4096"});
  fs::remove_all(bad);
}

TEST_F(PairDataTest, CorruptShardIsAnErrorNamingTheFile) {
  const fs::path bad = dir_.string() + "_bad";
  fs::create_directories(bad);
  fs::copy_file(dir_ / "shard_00000.h5", bad / "shard_00000.h5", fs::copy_options::overwrite_existing);
  {
    // Truncate the second shard to half its size.
    const auto size = fs::file_size(dir_ / "shard_00001.h5");
    fs::copy_file(dir_ / "shard_00001.h5", bad / "shard_00001.h5", fs::copy_options::overwrite_existing);
    fs::resize_file(bad / "shard_00001.h5", size / 2);
  }
  try {
    const SceneIndex index(bad);
    FAIL() << "no error for a truncated shard";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shard_00001.h5"), std::string::npos) << e.what();
  }
  // Garbage in the image data (the metadata reads fine): the error comes at read time.
  {
    fs::copy_file(dir_ / "shard_00001.h5", bad / "shard_00001.h5", fs::copy_options::overwrite_existing);
    std::fstream f(bad / "shard_00001.h5", std::ios::in | std::ios::out | std::ios::binary);
    const auto size = fs::file_size(bad / "shard_00001.h5");
    std::string junk(size_t(size / 3), '\x5a');
    f.seekp(std::streamoff(size / 3));
    f.write(junk.data(), std::streamsize(junk.size()));
  }
  try {
    const SceneIndex index(bad);
    for (size_t s = 0; s < index.scenes().size(); ++s)
      for (int v = 0; v < 4; ++v) (void)index.read_view(int64_t(s), v);
    FAIL() << "no error for a shard with overwritten data";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shard_00001.h5"), std::string::npos) << e.what();
  }
  fs::remove_all(bad);
}


// A shard with datagen's sidecar: a size that disagrees is an error; a content checksum that
// disagrees is one with verify_checksums.
TEST(SceneIndexSidecar, SizeAlwaysAndChecksumOnRequest) {
  const fs::path dir = fs::temp_directory_path() / ("host3r_sidecar_" + std::to_string(::getpid()));
  testing::write_synthetic_shards(dir, 2, 3, 48, 32, 4, 2);
  const fs::path shard = dir / "shard_00000.h5", side = dir / "shard_00000.json";
  const datagen::MvShardInfo info = datagen::verify_mv_shard(shard);
  auto write_side = [&](uint64_t bytes, uint64_t checksum) {
    std::ofstream(side) << "{\"bytes\": " << bytes << ", \"checksum\": \"" << fmt::format("{:016x}", checksum) << "\"}";
  };
  write_side(fs::file_size(shard), info.checksum);
  EXPECT_NO_THROW(SceneIndex(dir, true));
  write_side(fs::file_size(shard) + 1, info.checksum);
  try {
    SceneIndex index(dir);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(shard.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sidecar"), std::string::npos) << e.what();
  }
  write_side(fs::file_size(shard), info.checksum ^ 1);
  EXPECT_NO_THROW(SceneIndex(dir, false));
  try {
    SceneIndex index(dir, true);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("content checksum"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace host3r::train
