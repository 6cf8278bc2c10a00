#include "datagen/open_hand.h"

#include <fmt/format.h>

#include <charconv>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io/json.h"
#include "core/util/check.h"
#include "core/util/fs.h"

#ifndef HOST3R_DATAGEN_SOURCE_DIR
#define HOST3R_DATAGEN_SOURCE_DIR "."
#endif

namespace host3r::datagen {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDecimetre = 0.1;

const std::array<std::string, kNumHandJoints>& hand_bone_names() {
  static const std::array<std::string, kNumHandJoints> names = [] {
    std::array<std::string, kNumHandJoints> n;
    n[0] = "hand_r";
    for (int f = 0; f < kNumFingers; ++f)
      for (int s = 0; s < 3; ++s) n[finger_joint(f, s)] = fmt::format("{}_0{}_r", kFingerNames[f], s + 1);
    return n;
  }();
  return names;
}

json read_json(const fs::path& path) {
  return core::read_json_file(path);
}

struct ObjMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::vector<int>> faces;
};

ObjMesh read_obj(const fs::path& path) {
  const std::string text = core::read_file_text(path);
  ObjMesh mesh;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.starts_with("v ")) {
      std::istringstream ls(line.substr(2));
      Eigen::Vector3d v;
      if (!(ls >> v.x() >> v.y() >> v.z()))
        core::throw_input_error("{}:{}: expected 'v x y z', got '{}'", path.string(), line_no, line);
      mesh.vertices.push_back(v);
    } else if (line.starts_with("f ")) {
      std::istringstream ls(line.substr(2));
      std::string corner;
      std::vector<int> face;
      while (ls >> corner) {
        const int idx = std::atoi(corner.c_str());
        if (idx <= 0 || idx > static_cast<int>(mesh.vertices.size()))
          core::throw_input_error("{}:{}: face index '{}' outside 1..{}", path.string(), line_no, corner,
                                  mesh.vertices.size());
        face.push_back(idx - 1);
      }
      if (face.size() < 3) core::throw_input_error("{}:{}: face with {} corners", path.string(), line_no, face.size());
      mesh.faces.push_back(std::move(face));
    }
  }
  return mesh;
}

// Inclusive [first, last] ranges of a vertex group.
std::vector<std::pair<int, int>> group_ranges(const json& groups, const std::string& name, const fs::path& path,
                                              int num_vertices) {
  if (!groups.contains(name)) core::throw_input_error("{}: missing vertex group '{}'", path.string(), name);
  std::vector<std::pair<int, int>> ranges;
  for (const auto& r : groups.at(name)) {
    if (!r.is_array() || r.size() != 2)
      core::throw_input_error("{}: group '{}': expected [first, last] ranges", path.string(), name);
    const int a = r[0].get<int>(), b = r[1].get<int>();
    if (a < 0 || b < a || b >= num_vertices)
      core::throw_input_error("{}: group '{}': range [{}, {}] outside the mesh's {} vertices", path.string(), name, a,
                              b, num_vertices);
    ranges.emplace_back(a, b);
  }
  return ranges;
}

Eigen::Vector3d cube_center(const json& groups, const std::string& cube, const fs::path& path,
                            const std::vector<Eigen::Vector3d>& vertices) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& [a, b] : group_ranges(groups, cube, path, static_cast<int>(vertices.size())))
    for (int i = a; i <= b; ++i, ++count) sum += vertices[i];
  if (count == 0) core::throw_input_error("{}: joint cube group '{}' is empty", path.string(), cube);
  return sum / count;
}

std::string bone_cube(const json& rig, const std::string& bone, const char* end, const fs::path& path) {
  if (!rig.contains(bone)) core::throw_input_error("{}: missing bone '{}'", path.string(), bone);
  const json& b = rig.at(bone);
  if (!b.contains(end) || !b.at(end).contains("cube_name"))
    core::throw_input_error("{}: bone '{}' has no {}.cube_name", path.string(), bone, end);
  return b.at(end).at("cube_name").get<std::string>();
}

}  // namespace

DerivedOpenHand derive_open_hand(const fs::path& dir, const OpenHandOptions& options) {
  const fs::path obj_path = dir / "base.obj";
  const fs::path rig_path = dir / "rig.game_engine.json";
  const fs::path weights_path = dir / "weights.game_engine.json";
  const fs::path groups_path = dir / "basemesh_vertex_groups.json";
  const ObjMesh obj = read_obj(obj_path);
  const json rig = read_json(rig_path);
  const json weights_json = read_json(weights_path);
  const json groups = read_json(groups_path);
  const int num_obj = static_cast<int>(obj.vertices.size());

  const auto& bones = hand_bone_names();
  for (int k = 1; k < kNumHandJoints; ++k) {
    const std::string parent = rig.at(bones[k]).value("parent", "");
    const int s = (k - 1) % 3;
    const std::string expected = s == 0 ? bones[0] : bones[k - 1];
    if (parent != expected)
      core::throw_input_error("{}: bone '{}' has parent '{}', expected '{}'", rig_path.string(), bones[k], parent,
                              expected);
  }
  std::array<Eigen::Vector3d, kNumHandJoints> joints_mh;
  for (int k = 0; k < kNumHandJoints; ++k)
    joints_mh[k] = cube_center(groups, bone_cube(rig, bones[k], "head", rig_path), groups_path, obj.vertices);
  const Eigen::Vector3d elbow =
      cube_center(groups, bone_cube(rig, "lowerarm_r", "head", rig_path), groups_path, obj.vertices);
  std::array<Eigen::Vector3d, kNumFingers> tails_mh;
  for (int f = 0; f < kNumFingers; ++f)
    tails_mh[f] = cube_center(groups, bone_cube(rig, bones[finger_joint(f, 2)], "tail", rig_path), groups_path,
                              obj.vertices);

  const auto body = group_ranges(groups, "body", groups_path, num_obj);
  if (body.size() != 1 || body[0].first != 0)
    core::throw_input_error("{}: group 'body' should be one range starting at 0", groups_path.string());
  const int body_end = body[0].second;  // inclusive

  if (!weights_json.contains("weights") || !weights_json.at("weights").is_object())
    core::throw_input_error("{}: missing object 'weights'", weights_path.string());
  const json& wj = weights_json.at("weights");
  std::map<int, std::array<double, kNumHandJoints>> hand_w;  // body vertex -> 16 weights
  std::map<int, double> other_w;                               // weight on non-hand bones
  std::map<int, bool> lowerarm;
  for (const auto& [bone, list] : wj.items()) {
    const auto it = std::find(bones.begin(), bones.end(), bone);
    const int k = it == bones.end() ? -1 : static_cast<int>(it - bones.begin());
    for (const auto& e : list) {
      if (!e.is_array() || e.size() != 2)
        core::throw_input_error("{}: weights['{}']: expected [vertex, weight] pairs", weights_path.string(), bone);
      const int v = e[0].get<int>();
      const double w = e[1].get<double>();
      if (v < 0 || v >= num_obj)
        core::throw_input_error("{}: weights['{}']: vertex {} outside 0..{}", weights_path.string(), bone, v,
                                num_obj - 1);
      if (v > body_end || w <= 0.0) continue;
      if (k >= 0) {
        hand_w.try_emplace(v).first->second[k] += w;
      } else {
        other_w[v] += w;
        if (bone == "lowerarm_r") lowerarm[v] = true;
      }
    }
  }
  if (hand_w.empty()) core::throw_input_error("{}: no body vertex is weighted to the hand bones", weights_path.string());

  const Eigen::Vector3d wrist = joints_mh[0];
  const Eigen::Vector3d forearm_axis = (elbow - wrist).normalized();
  const double stump = options.stump_length / kDecimetre;
  std::vector<char> keep(num_obj, 0);
  for (int v = 0; v <= body_end; ++v) {
    const bool weighted = hand_w.count(v) > 0 || lowerarm.count(v) > 0;
    if (weighted && (obj.vertices[v] - wrist).dot(forearm_axis) <= stump) keep[v] = 1;
  }
  std::vector<Eigen::Vector3i> faces_obj;
  std::vector<char> used(num_obj, 0);
  for (const auto& f : obj.faces) {
    if (*std::max_element(f.begin(), f.end()) > body_end) continue;
    bool all = true;
    for (int v : f) all = all && keep[v];
    if (!all) continue;
    for (size_t c = 1; c + 1 < f.size(); ++c) faces_obj.emplace_back(f[0], f[c], f[c + 1]);
    for (int v : f) used[v] = 1;
  }

  // Canonical frame (see the header).
  const Eigen::Vector3d fingers = (joints_mh[finger_joint(1, 0)] - wrist).normalized();
  Eigen::Vector3d thumb_side = joints_mh[finger_joint(0, 0)] - joints_mh[finger_joint(2, 0)];
  thumb_side = (thumb_side - fingers * fingers.dot(thumb_side)).normalized();
  Eigen::Matrix3d axes;  // rows: canonical x, y, z in MakeHuman coordinates
  axes.row(0) = -fingers;
  axes.row(2) = thumb_side;
  axes.row(1) = thumb_side.cross(-fingers);
  auto to_canonical = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return kDecimetre * (axes * (p - wrist)); };

  DerivedOpenHand out;
  HandModelData& d = out.data;
  d.name = "makehuman_hm08_right_hand";
  std::vector<int> new_index(num_obj, -1);
  for (int v = 0; v < num_obj; ++v) {
    if (!used[v]) continue;
    new_index[v] = static_cast<int>(d.vertices.size());
    d.vertices.push_back(to_canonical(obj.vertices[v]));
    out.source_vertices.push_back(v);
  }
  for (const auto& f : faces_obj) d.faces.emplace_back(new_index[f[0]], new_index[f[1]], new_index[f[2]]);
  const int n = static_cast<int>(d.vertices.size());
  d.weights = Eigen::MatrixXd::Zero(n, kNumHandJoints);
  std::vector<int> dominant_src(n, 0);
  for (int i = 0; i < n; ++i) {
    const int v = out.source_vertices[i];
    const auto hw = hand_w.find(v);
    double best = 0.0;
    if (hw != hand_w.end()) {
      for (int k = 0; k < kNumHandJoints; ++k) {
        d.weights(i, k) = hw->second[k];
        if (hw->second[k] > best) best = hw->second[k], dominant_src[i] = k;
      }
    }
    const auto ow = other_w.find(v);
    if (ow != other_w.end()) d.weights(i, 0) += ow->second;
    const double sum = d.weights.row(i).sum();
    if (sum <= 0.0) {
      d.weights(i, 0) = 1.0;
    } else {
      // Six decimals as stored, so that the shipped asset and a fresh derivation agree.
      for (int k = 0; k < kNumHandJoints; ++k) d.weights(i, k) = std::round(1e6 * d.weights(i, k) / sum) / 1e6;
    }
  }
  d.parents[0] = -1;
  for (int k = 1; k < kNumHandJoints; ++k) d.parents[k] = (k - 1) % 3 == 0 ? 0 : k - 1;
  for (int k = 0; k < kNumHandJoints; ++k) d.joints.push_back(to_canonical(joints_mh[k]));
  for (int t = 0; t < kNumFingers; ++t) {
    const int f = kTipFingerOrder[t];
    const int k = finger_joint(f, 2);
    const Eigen::Vector3d dir = (to_canonical(tails_mh[f]) - d.joints[k]).normalized();
    int best = -1;
    double best_proj = -1e9;
    for (int i = 0; i < n; ++i) {
      if (dominant_src[i] != k) continue;
      const double proj = (d.vertices[i] - d.joints[k]).dot(dir);
      if (proj > best_proj) best_proj = proj, best = i;
    }
    if (best < 0) core::throw_input_error("{}: no vertex is dominated by bone '{}'", weights_path.string(), bones[k]);
    d.tip_vertices[t] = best;
  }
  // Round positions to the stored precision for the same reason as the weights.
  for (auto& v : d.vertices) v = (1e7 * v).array().round() / 1e7;
  for (auto& j : d.joints) j = (1e7 * j).array().round() / 1e7;
  return out;
}

std::string open_hand_asset_text(const DerivedOpenHand& hand) {
  const HandModelData& d = hand.data;
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out, "host3r_hand 1\nname {}\n", d.name);
  fmt::format_to(out, "vertices {}\n", d.vertices.size());
  for (const auto& v : d.vertices) fmt::format_to(out, "{:.7f} {:.7f} {:.7f}\n", v.x(), v.y(), v.z());
  fmt::format_to(out, "faces {}\n", d.faces.size());
  for (const auto& f : d.faces) fmt::format_to(out, "{} {} {}\n", f[0], f[1], f[2]);
  fmt::format_to(out, "joints {}\n", kNumHandJoints);
  for (int k = 0; k < kNumHandJoints; ++k)
    fmt::format_to(out, "{} {:.7f} {:.7f} {:.7f}\n", d.parents[k], d.joints[k].x(), d.joints[k].y(), d.joints[k].z());
  fmt::format_to(out, "weights {}\n", d.vertices.size());
  for (Eigen::Index i = 0; i < d.weights.rows(); ++i) {
    int count = 0;
    for (int k = 0; k < kNumHandJoints; ++k) count += d.weights(i, k) != 0.0;
    fmt::format_to(out, "{}", count);
    for (int k = 0; k < kNumHandJoints; ++k)
      if (d.weights(i, k) != 0.0) fmt::format_to(out, " {} {:.6f}", k, d.weights(i, k));
    fmt::format_to(out, "\n");
  }
  fmt::format_to(out, "tips {}\n{} {} {} {} {}\n", kNumFingers, d.tip_vertices[0], d.tip_vertices[1],
                 d.tip_vertices[2], d.tip_vertices[3], d.tip_vertices[4]);
  fmt::format_to(out, "source_vertices {}\n", hand.source_vertices.size());
  for (int v : hand.source_vertices) fmt::format_to(out, "{}\n", v);
  fmt::format_to(out, "end\n");
  return fmt::to_string(b);
}

void write_open_hand_asset(const fs::path& path, const DerivedOpenHand& hand) {
  core::write_file_atomic(path, open_hand_asset_text(hand));
}

namespace {

// Token reader with line numbers for error messages.
class Tokens {
 public:
  Tokens(std::string text, fs::path path) : text_(std::move(text)), path_(std::move(path)) {}

  std::string word() {
    skip_space();
    const size_t start = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    if (start == pos_) fail("a value", "end of file");
    return text_.substr(start, pos_ - start);
  }
  void expect(const std::string& keyword) {
    const std::string w = word();
    if (w != keyword) fail(fmt::format("'{}'", keyword), fmt::format("'{}'", w));
  }
  long integer() {
    const std::string w = word();
    long value = 0;
    const auto [ptr, ec] = std::from_chars(w.data(), w.data() + w.size(), value);
    if (ec != std::errc() || ptr != w.data() + w.size()) fail("an integer", fmt::format("'{}'", w));
    return value;
  }
  double real() {
    const std::string w = word();
    double value = 0;
    const auto [ptr, ec] = std::from_chars(w.data(), w.data() + w.size(), value);
    if (ec != std::errc() || ptr != w.data() + w.size() || !std::isfinite(value))
      fail("a finite number", fmt::format("'{}'", w));
    return value;
  }
  Eigen::Vector3d point() {
    Eigen::Vector3d p;
    for (int c = 0; c < 3; ++c) p[c] = real();
    return p;
  }
  // A section's item count; each item takes at least `min_chars` characters of the text, so a
  // count the rest of the file cannot hold is refused before anything is allocated for it.
  long count(const std::string& keyword, long expected = -1, long min_chars = 2) {
    expect(keyword);
    const long c = integer();
    if (c < 0 || (expected >= 0 && c != expected))
      fail(fmt::format("{} count {}", keyword, expected >= 0 ? std::to_string(expected) : ">= 0"), std::to_string(c));
    const long left = static_cast<long>(text_.size() - pos_);
    if (c > left / min_chars)
      fail(fmt::format("a {} count the rest of the file can hold ({} characters, at least {} per item)", keyword, left,
                       min_chars),
           std::to_string(c));
    return c;
  }
  [[noreturn]] void fail(const std::string& expected, const std::string& got) const {
    const long line = 1 + std::count(text_.begin(), text_.begin() + static_cast<long>(pos_), '\n');
    core::throw_input_error("{}:{}: expected {}, got {}", path_.string(), line, expected, got);
  }

 private:
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  std::string text_;
  fs::path path_;
  size_t pos_ = 0;
};

}  // namespace

HandModelData read_open_hand_asset(const fs::path& path) {
  Tokens t(core::read_file_text(path), path);
  HandModelData d;
  t.expect("host3r_hand");
  if (t.integer() != 1) t.fail("format version 1", "another version");
  t.expect("name");
  d.name = t.word();
  const long n = t.count("vertices", -1, 6);  // three numbers, each with a separator
  if (n == 0) t.fail("at least one vertex", "0");
  d.vertices.resize(n);
  for (auto& v : d.vertices) v = t.point();
  const long m = t.count("faces", -1, 6);
  d.faces.resize(m);
  for (auto& f : d.faces) {
    for (int c = 0; c < 3; ++c) {
      const long idx = t.integer();
      if (idx < 0 || idx >= n) t.fail(fmt::format("a vertex index in 0..{}", n - 1), std::to_string(idx));
      f[c] = static_cast<int>(idx);
    }
  }
  t.count("joints", kNumHandJoints);
  for (int k = 0; k < kNumHandJoints; ++k) {
    const long p = t.integer();
    if ((k == 0 && p != -1) || (k > 0 && (p < 0 || p >= k)))
      t.fail(fmt::format("joint {}'s parent ({} for the root, else an earlier joint)", k, k == 0 ? "-1" : "0.."),
             std::to_string(p));
    d.parents[k] = static_cast<int>(p);
    d.joints.push_back(t.point());
  }
  t.count("weights", n);
  d.weights = Eigen::MatrixXd::Zero(n, kNumHandJoints);
  for (long i = 0; i < n; ++i) {
    const long c = t.integer();
    if (c < 1 || c > kNumHandJoints) t.fail("a weight count in 1..16", std::to_string(c));
    for (long e = 0; e < c; ++e) {
      const long k = t.integer();
      if (k < 0 || k >= kNumHandJoints) t.fail("a joint index in 0..15", std::to_string(k));
      const double w = t.real();
      if (w < 0.0 || w > 1.0) t.fail("a weight in [0, 1]", fmt::format("{}", w));
      d.weights(i, k) = w;
    }
    if (std::abs(d.weights.row(i).sum() - 1.0) > 1e-4)
      t.fail(fmt::format("vertex {}'s weights to sum to 1", i), fmt::format("{}", d.weights.row(i).sum()));
  }
  t.count("tips", kNumFingers);
  for (auto& tip : d.tip_vertices) {
    const long idx = t.integer();
    if (idx < 0 || idx >= n) t.fail(fmt::format("a vertex index in 0..{}", n - 1), std::to_string(idx));
    tip = static_cast<int>(idx);
  }
  t.count("source_vertices", n);
  for (long i = 0; i < n; ++i) t.integer();
  t.expect("end");
  return d;
}

HandModel load_open_hand(const fs::path& path) { return HandModel(read_open_hand_asset(path)); }

fs::path default_open_hand_path() {
  const char* env = std::getenv("HOST3R_SOURCE_DIR");
  const fs::path root = env != nullptr && *env != '\0' ? fs::path(env) : fs::path(HOST3R_DATAGEN_SOURCE_DIR);
  return root / "assets" / "hand" / "open_hand_right.txt";
}

}  // namespace host3r::datagen
