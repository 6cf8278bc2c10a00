#include "datagen/mv_shard.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <type_traits>

#include <hdf5.h>

#include "core/geometry/rigid3.h"
#include "core/io/dtype.h"
#include "core/io/hdf5.h"
#include "core/io/image.h"
#include "core/util/check.h"

namespace host3r::datagen {

namespace h5 = core::h5;

namespace {

constexpr const char* kFormat = "host3r.mv_obman";

class Fnv1a {
 public:
  void add(const void* data, size_t n) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001b3ull;
    }
  }
  template <typename T>
  void add_dataset(std::string_view name, const std::vector<int64_t>& shape, const std::vector<T>& values) {
    add(name.data(), name.size());
    add(shape.data(), shape.size() * sizeof(int64_t));
    add(values.data(), values.size() * sizeof(T));
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;
};

std::vector<double> flat(const Eigen::Matrix4d& m) {
  std::vector<double> v(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[size_t(r * 4 + c)] = m(r, c);
  return v;
}
Eigen::Matrix4d mat4(const double* p) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = p[r * 4 + c];
  return m;
}

// The per-scene arrays in layout order (shared by the writer, the checksum and the reader).
struct SceneArrays {
  int64_t views = 0, height = 0, width = 0;
  std::vector<uint8_t> rgb, mask;
  std::vector<float> depth;
  std::vector<double> k, cam_from_world, visibility, camera_params;
  std::vector<int64_t> pixels;
  std::vector<double> world_from_object, world_from_hand, world_from_forearm, object_from_hand, hand_pose, hand_shape,
      hand_keypoints;
};

// The images are left out with with_images = false (the writer stores them view by view).
SceneArrays arrays_of(const MvScene& s, bool with_images = true) {
  SceneArrays a;
  a.views = int64_t(s.views.size());
  a.width = s.spec.resolution[0];
  a.height = s.spec.resolution[1];
  const size_t px = size_t(a.width * a.height);
  for (const auto& v : s.views) {
    HOST3R_CHECK(v.rgb.size() == px * 3 && v.depth.size() == px && v.mask.size() == px);
    if (with_images) {
      a.rgb.insert(a.rgb.end(), v.rgb.begin(), v.rgb.end());
      a.depth.insert(a.depth.end(), v.depth.begin(), v.depth.end());
      a.mask.insert(a.mask.end(), v.mask.begin(), v.mask.end());
    }
    const Eigen::Matrix3d k = v.camera.K();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) a.k.push_back(k(r, c));
    const auto m = flat(v.cam_from_world);
    a.cam_from_world.insert(a.cam_from_world.end(), m.begin(), m.end());
    a.visibility.push_back(v.hand_visibility);
    a.visibility.push_back(v.object_visibility);
    a.pixels.push_back(v.hand_pixels);
    a.pixels.push_back(v.object_pixels);
    for (double x : {v.fov_deg, v.distance_m, v.azimuth_deg, v.elevation_deg, v.roll_deg}) a.camera_params.push_back(x);
  }
  a.world_from_object = flat(s.spec.world_from_object);
  a.world_from_hand = flat(s.spec.world_from_hand);
  a.world_from_forearm = flat(s.spec.world_from_forearm);
  a.object_from_hand = flat(s.spec.grasp.object_from_hand);
  a.hand_pose.assign(s.spec.hand_pose.data(), s.spec.hand_pose.data() + kHandPoseSize);
  a.hand_shape.assign(s.spec.hand_shape.data(), s.spec.hand_shape.data() + s.spec.hand_shape.size());
  for (const auto& p : s.spec.hand_keypoints)
    for (int c = 0; c < 3; ++c) a.hand_keypoints.push_back(p[c]);
  return a;
}

// Calls f(name, shape, values) for every dataset of a scene, in layout order.
template <typename A, typename F>
void for_each_dataset(A& a, F&& f) {
  const int64_t V = a.views, H = a.height, W = a.width;
  f("rgb", std::vector<int64_t>{V, H, W, 3}, a.rgb);
  f("depth", std::vector<int64_t>{V, H, W}, a.depth);
  f("mask", std::vector<int64_t>{V, H, W}, a.mask);
  f("K", std::vector<int64_t>{V, 3, 3}, a.k);
  f("cam_from_world", std::vector<int64_t>{V, 4, 4}, a.cam_from_world);
  f("visibility", std::vector<int64_t>{V, 2}, a.visibility);
  f("pixels", std::vector<int64_t>{V, 2}, a.pixels);
  f("camera_params", std::vector<int64_t>{V, 5}, a.camera_params);
  f("world_from_object", std::vector<int64_t>{4, 4}, a.world_from_object);
  f("world_from_hand", std::vector<int64_t>{4, 4}, a.world_from_hand);
  f("world_from_forearm", std::vector<int64_t>{4, 4}, a.world_from_forearm);
  f("object_from_hand", std::vector<int64_t>{4, 4}, a.object_from_hand);
  f("hand_pose", std::vector<int64_t>{kHandPoseSize}, a.hand_pose);
  f("hand_shape", std::vector<int64_t>{int64_t(a.hand_shape.size())}, a.hand_shape);
  f("hand_keypoints", std::vector<int64_t>{kNumHandKeypoints, 3}, a.hand_keypoints);
}

std::string group_name(uint64_t index) { return fmt::format("scene_{:08d}", index); }

// Writes entry `index` along the first axis with a memory space of the slab's own shape
// [1, ...]: HDF5 then copies the selection as one block. (h5::Dataset::write_slab describes the
// memory as a flat array, which HDF5 maps to the file's N-d selection element by element: ~3x
// slower than the compression itself for an image.)
template <typename T>
void write_view_slab(const h5::Dataset& d, int64_t index, std::span<const T> values) {
  const std::string where = d.file_name() + ":" + d.object_path();
  h5::Handle fspace(H5Dget_space(d.id()), H5Sclose);
  HOST3R_CHECK_MSG(fspace.valid(), "{}: cannot read the shape", where);
  const int rank = H5Sget_simple_extent_ndims(fspace.get());
  HOST3R_CHECK_MSG(rank >= 1, "{}: not an array", where);
  std::vector<hsize_t> dims(size_t(rank), 0), start(size_t(rank), 0);
  H5Sget_simple_extent_dims(fspace.get(), dims.data(), nullptr);
  HOST3R_CHECK_MSG(index >= 0 && hsize_t(index) < dims[0], "{}: entry {} of {}", where, index, dims[0]);
  std::vector<hsize_t> count = dims;
  count[0] = 1;
  start[0] = hsize_t(index);
  hsize_t n = 1;
  for (size_t k = 1; k < count.size(); ++k) n *= count[k];
  HOST3R_CHECK_MSG(values.size() == n, "{}: slab of {} values, expected {}", where, values.size(), n);
  HOST3R_CHECK(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) >= 0);
  h5::Handle mspace(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
  const hid_t type = std::is_same_v<T, float> ? H5T_NATIVE_FLOAT : H5T_NATIVE_UINT8;
  HOST3R_CHECK_MSG(H5Dwrite(d.id(), type, mspace.get(), fspace.get(), H5P_DEFAULT, values.data()) >= 0,
                   "{}: cannot write entry {}", where, index);
}

}  // namespace

std::string fnv1a_hex(std::string_view text) {
  Fnv1a h;
  h.add(text.data(), text.size());
  return fmt::format("{:016x}", h.value());
}

MvShardInfo write_mv_shard(const std::filesystem::path& path, const std::vector<MvScene>& scenes, int64_t shard,
                           int64_t first_scene, const std::string& config_hash, int deflate_level) {
  MvShardInfo info;
  info.shard = shard;
  info.first_scene = first_scene;
  info.num_scenes = int64_t(scenes.size());
  info.config_hash = config_hash;
  Fnv1a hash;
  h5::File file = h5::File::create(path);
  file.set_attr("format", std::string(kFormat));
  file.set_attr("version", kMvShardVersion);
  file.set_attr("shard", shard);
  file.set_attr("first_scene", first_scene);
  file.set_attr("num_scenes", info.num_scenes);
  file.set_attr("config_hash", config_hash);
  for (const MvScene& s : scenes) {
    const SceneArrays a = arrays_of(s, false);
    h5::Group g = file.create_group(group_name(s.spec.index));
    g.set_attr("index", int64_t(s.spec.index));
    g.set_attr("seed", int64_t(s.spec.seed));
    g.set_attr("attempt", s.spec.attempt);
    g.set_attr("category", s.spec.category);
    g.set_attr("object_name", s.spec.object_name);
    g.set_attr("has_forearm", s.spec.has_forearm);
    g.set_attr("grasp_valid", s.spec.grasp.valid);
    g.set_attr("grasp_score", s.spec.grasp.score);
    g.set_attr("skin_tone", s.spec.skin_tone);
    g.set_attr("width", a.width);
    g.set_attr("height", a.height);
    g.set_attr("views", a.views);
    for_each_dataset(a, [&](const char* name, const std::vector<int64_t>& shape, const auto& values) {
      using T = typename std::decay_t<decltype(values)>::value_type;
      h5::DatasetOptions o;
      o.deflate_level = deflate_level;
      if (shape.size() >= 3) {
        o.chunk = shape;
        o.chunk[0] = 1;
      }
      const std::string n = name;
      if constexpr (std::is_same_v<T, uint8_t> || std::is_same_v<T, float>) {
        if (n == "rgb" || n == "depth" || n == "mask") {
          // One slab (= one chunk) per view straight from the view's buffer: no scene-sized
          // copy. The hash streams over the same bytes in the same order as add_dataset.
          h5::Dataset d = g.create_dataset(name, core::dtype_of<T>(), shape, o);
          hash.add(name, std::strlen(name));
          hash.add(shape.data(), shape.size() * sizeof(int64_t));
          for (size_t v = 0; v < s.views.size(); ++v) {
            const MvView& mv = s.views[v];
            const std::vector<T>* src = nullptr;
            if constexpr (std::is_same_v<T, float>) {
              src = &mv.depth;
            } else {
              src = n == "rgb" ? &mv.rgb : &mv.mask;
            }
            write_view_slab<T>(d, int64_t(v), std::span<const T>(*src));
            hash.add(src->data(), src->size() * sizeof(T));
          }
          return;
        }
      }
      g.write<T>(name, std::span<const T>(values), shape, o);
      hash.add_dataset(name, shape, values);
    });
    info.num_views += a.views;
  }
  info.checksum = hash.value();
  file.set_attr("complete", 1);
  file.close();
  info.bytes = int64_t(std::filesystem::file_size(path));
  return info;
}

struct MvShardReader::Impl {
  h5::File file;
  std::string path;
};

MvShardReader::MvShardReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  impl_->file = h5::File::open(path);
  impl_->path = path.string();
  const h5::File& f = impl_->file;
  const std::string where = path.string();
  if (!f.has_attr("format") || f.attr_string("format") != kFormat)
    core::throw_input_error("{}: not a Multi-View ObMan shard (attribute 'format' != '{}')", where, kFormat);
  if (f.attr_i64("version") != kMvShardVersion)
    core::throw_input_error("{}: shard version {}, expected {}", where, f.attr_i64("version"), kMvShardVersion);
  if (!f.has_attr("complete") || f.attr_i64("complete") != 1)
    core::throw_input_error("{}: shard is partial (no 'complete' attribute)", where);
  info_.shard = f.attr_i64("shard");
  info_.first_scene = f.attr_i64("first_scene");
  info_.num_scenes = f.attr_i64("num_scenes");
  info_.config_hash = f.attr_string("config_hash");
  info_.bytes = int64_t(std::filesystem::file_size(path));
  for (const auto& c : f.children())
    if (c.rfind("scene_", 0) == 0) groups_.push_back(c);
  if (int64_t(groups_.size()) != info_.num_scenes)
    core::throw_input_error("{}: {} scene groups, expected num_scenes = {}", where, groups_.size(), info_.num_scenes);
}

MvShardReader::~MvShardReader() = default;
MvShardReader::MvShardReader(MvShardReader&&) noexcept = default;

MvScene MvShardReader::read_scene(int64_t i, bool with_images) const {
  HOST3R_CHECK(i >= 0 && i < num_scenes());
  const h5::Group g = impl_->file.open_group(groups_[size_t(i)]);
  MvScene s;
  s.spec.index = uint64_t(g.attr_i64("index"));
  s.spec.seed = uint64_t(g.attr_i64("seed"));
  s.spec.attempt = int(g.attr_i64("attempt"));
  s.spec.category = g.attr_string("category");
  s.spec.object_name = g.attr_string("object_name");
  s.spec.has_forearm = g.attr_i64("has_forearm") != 0;
  s.spec.grasp.valid = g.attr_i64("grasp_valid") != 0;
  s.spec.grasp.score = g.attr_f64("grasp_score");
  s.spec.skin_tone = g.attr_f64("skin_tone");
  SceneArrays a;
  a.views = g.attr_i64("views");
  a.width = g.attr_i64("width");
  a.height = g.attr_i64("height");
  {
    // Attributes that size the reads: checked before anything is allocated from them.
    const std::string where = fmt::format("{}: {}", impl_->path, groups_[size_t(i)]);
    if (a.views < 1 || a.views > kMaxSceneViews)
      core::throw_input_error("{}: attribute views = {}, expected 1..{}", where, a.views, kMaxSceneViews);
    if (a.width < 1 || a.height < 1 || a.width * a.height > core::kMaxImagePixels)
      core::throw_input_error("{}: attributes width x height = {} x {}, expected positive with at most {} pixels", where,
                              a.width, a.height, core::kMaxImagePixels);
    const h5::Dataset shape_set = g.open_dataset("hand_shape");
    const uint64_t shape_size = shape_set.numel();
    if (shape_set.rank() != 1 || shape_size > uint64_t(kMaxHandShapeSize))
      core::throw_input_error("{}/hand_shape: shape {}, expected a vector of at most {} coefficients", where,
                              core::shape_string(shape_set.shape()), kMaxHandShapeSize);
    a.hand_shape.resize(size_t(shape_size));
  }
  s.spec.resolution = {int(a.width), int(a.height)};
  for_each_dataset(a, [&](const char* name, const std::vector<int64_t>& shape, auto& values) {
    using T = typename std::decay_t<decltype(values)>::value_type;
    const std::string n = name;
    if (!with_images && (n == "rgb" || n == "depth" || n == "mask")) return;
    values = g.read<T>(name, std::span<const int64_t>(shape));
  });
  s.spec.world_from_object = mat4(a.world_from_object.data());
  s.spec.world_from_hand = mat4(a.world_from_hand.data());
  s.spec.world_from_forearm = mat4(a.world_from_forearm.data());
  s.spec.grasp.object_from_hand = mat4(a.object_from_hand.data());
  for (int k = 0; k < kHandPoseSize; ++k) s.spec.hand_pose[k] = a.hand_pose[size_t(k)];
  s.spec.grasp.pose = s.spec.hand_pose;
  s.spec.hand_shape = Eigen::Map<const Eigen::VectorXd>(a.hand_shape.data(), Eigen::Index(a.hand_shape.size()));
  for (int k = 0; k < kNumHandKeypoints; ++k)
    s.spec.hand_keypoints.emplace_back(a.hand_keypoints[size_t(3 * k)], a.hand_keypoints[size_t(3 * k + 1)],
                                       a.hand_keypoints[size_t(3 * k + 2)]);
  const size_t px = size_t(a.width * a.height);
  s.views.resize(size_t(a.views));
  for (size_t v = 0; v < s.views.size(); ++v) {
    MvView& mv = s.views[v];
    const double* k = a.k.data() + 9 * v;
    mv.camera = core::PinholeCamera{int(a.width), int(a.height), k[0], k[4], k[2], k[5]};
    mv.cam_from_world = mat4(a.cam_from_world.data() + 16 * v);
    // Geometry the trainer's supervision is built from: refused here, with the scene named,
    // rather than turned into NaN points or bin indices later.
    const std::string where = fmt::format("{}: {} view {}", impl_->path, groups_[size_t(i)], v);
    if (!(std::isfinite(k[0]) && std::isfinite(k[4]) && k[0] > 0 && k[4] > 0 && std::isfinite(k[2]) &&
          std::isfinite(k[5])))
      core::throw_input_error("{}: intrinsics fx {} fy {} cx {} cy {}, expected finite with fx, fy > 0", where, k[0],
                              k[4], k[2], k[5]);
    core::rigid3_from_matrix(mv.cam_from_world, where + ": cam_from_world", 1e-5);
    mv.hand_visibility = a.visibility[2 * v];
    mv.object_visibility = a.visibility[2 * v + 1];
    mv.hand_pixels = a.pixels[2 * v];
    mv.object_pixels = a.pixels[2 * v + 1];
    const double* cp = a.camera_params.data() + 5 * v;
    mv.fov_deg = cp[0];
    mv.distance_m = cp[1];
    mv.azimuth_deg = cp[2];
    mv.elevation_deg = cp[3];
    mv.roll_deg = cp[4];
    if (with_images) {
      mv.rgb.assign(a.rgb.begin() + long(3 * px * v), a.rgb.begin() + long(3 * px * (v + 1)));
      mv.depth.assign(a.depth.begin() + long(px * v), a.depth.begin() + long(px * (v + 1)));
      mv.mask.assign(a.mask.begin() + long(px * v), a.mask.begin() + long(px * (v + 1)));
    }
  }
  return s;
}

MvView MvShardReader::read_view(int64_t i, int view) const {
  MvScene s = read_scene(i, false);
  HOST3R_CHECK(view >= 0 && view < int(s.views.size()));
  MvView v = s.views[size_t(view)];
  const h5::Group g = impl_->file.open_group(groups_[size_t(i)]);
  // The images must have the size the scene's attributes give the camera.
  const int64_t V = int64_t(s.views.size()), H = v.camera.height, W = v.camera.width;
  const auto slab = [&](const char* name, std::vector<int64_t> shape) {
    h5::Dataset d = g.open_dataset(name);
    d.check_shape(shape);
    return d;
  };
  v.rgb = slab("rgb", {V, H, W, 3}).read_slab<uint8_t>(view);
  v.depth = slab("depth", {V, H, W}).read_slab<float>(view);
  v.mask = slab("mask", {V, H, W}).read_slab<uint8_t>(view);
  return v;
}

MvShardInfo verify_mv_shard(const std::filesystem::path& path) {
  MvShardReader reader(path);
  MvShardInfo info = reader.info();
  Fnv1a hash;
  for (int64_t i = 0; i < reader.num_scenes(); ++i) {
    MvScene s = reader.read_scene(i, true);
    SceneArrays a = arrays_of(s);
    for_each_dataset(a, [&](const char* name, const std::vector<int64_t>& shape, const auto& values) {
      hash.add_dataset(name, shape, values);
    });
    info.num_views += a.views;
  }
  info.checksum = hash.value();
  return info;
}

core::Pointmap view_pointmap(const MvView& view) {
  return core::depth_to_pointmap(view.depth, view.camera.width, view.camera.height, view.camera);
}

core::Pointmap view_pointmap_world(const MvView& view) {
  const core::Rigid3d cam_from_world(view.cam_from_world.topLeftCorner<3, 3>(), view.cam_from_world.topRightCorner<3, 1>());
  return core::transform_pointmap(view_pointmap(view), cam_from_world.inverse());
}

}  // namespace host3r::datagen
