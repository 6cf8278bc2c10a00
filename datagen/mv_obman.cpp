#include "datagen/mv_obman.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include "core/geometry/angles.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/so3.h"
#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "datagen/mano_model.h"
#include "datagen/mesh_sdf.h"
#include "datagen/objects.h"
#include "datagen/open_hand.h"
#include "render/renderer.h"
#include "render/shapes.h"

namespace host3r::datagen {

namespace {


double draw(core::Rng& rng, const std::pair<double, double>& range) {
  return range.first == range.second ? range.first : rng.uniform(range.first, range.second);
}

void check_range(const std::pair<double, double>& r, const char* key, double lo, double hi) {
  if (!(std::isfinite(r.first) && std::isfinite(r.second) && r.first <= r.second && r.first >= lo && r.second <= hi)) {
    core::throw_input_error("{} must be an ordered range within [{}, {}], got [{}, {}]", key, lo, hi, r.first,
                            r.second);
  }
}

bool is_mesh_file(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl" || ext == ".glb" || ext == ".gltf" ||
         ext == ".fbx" || ext == ".dae";
}

render::Lighting sample_lighting(core::Rng& rng, const MvAppearanceOptions& o) {
  render::Lighting l;
  const double ambient = draw(rng, o.ambient);
  // A mild colour temperature per scene: warm or cool white.
  const Eigen::Vector3f tint(float(1.0 + 0.08 * rng.uniform(-1, 1)), 1.0f, float(1.0 + 0.08 * rng.uniform(-1, 1)));
  l.sh = render::sh_constant(tint * float(ambient));
  for (int k = 1; k < 9; ++k) {
    const float a = float(o.sh_variation * ambient * rng.uniform(-1, 1) / (k < 4 ? 1.0 : 2.0));
    l.sh[k] = tint * a;
  }
  const int n = int(rng.uniform_int(o.directional_lights.first, o.directional_lights.second));
  for (int i = 0; i < n; ++i) {
    render::Light light;
    Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
    light.vector = d.normalized().cast<float>();
    light.color = tint * float(draw(rng, o.light_intensity));
    l.lights.push_back(light);
  }
  return l;
}

}  // namespace

void MvCameraOptions::check() const {
  if (views_per_scene < 1 || views_per_scene > 1024)
    core::throw_input_error("views_per_scene must be in [1, 1024], got {}", views_per_scene);
  check_range(distance_m, "distance_m", 1e-3, 1e3);
  check_range(azimuth_deg, "azimuth_deg", -720, 720);
  check_range(elevation_deg, "elevation_deg", -89, 89);
  check_range(roll_deg, "roll_deg", -180, 180);
  if (!(look_at_jitter_m >= 0 && look_at_jitter_m < 1))
    core::throw_input_error("look_at_jitter_m must be in [0, 1), got {}", look_at_jitter_m);
}

void MvIntrinsicsOptions::check() const {
  check_range(fov_deg, "fov_deg", 1, 170);
  if (!(principal_point_jitter >= 0 && principal_point_jitter < 0.5))
    core::throw_input_error("principal_point_jitter must be in [0, 0.5), got {}", principal_point_jitter);
  if (resolutions.empty()) core::throw_input_error("resolutions must not be empty");
  for (const auto& r : resolutions)
    if (r[0] < 8 || r[1] < 8 || r[0] > 8192 || r[1] > 8192)
      core::throw_input_error("resolutions: each side must be in [8, 8192], got [{}, {}]", r[0], r[1]);
}

void MvAppearanceOptions::check() const {
  check_range(ambient, "ambient", 0, 10);
  if (!(sh_variation >= 0 && sh_variation <= 2)) core::throw_input_error("sh_variation must be in [0, 2], got {}", sh_variation);
  if (directional_lights.first < 0 || directional_lights.second < directional_lights.first ||
      directional_lights.second > render::Lighting::kMaxLights)
    core::throw_input_error("directional_lights must be an ordered range within [0, {}], got [{}, {}]",
                            render::Lighting::kMaxLights, directional_lights.first, directional_lights.second);
  check_range(light_intensity, "light_intensity", 0, 100);
  if (!(object_tint >= 0 && object_tint <= 1)) core::throw_input_error("object_tint must be in [0, 1], got {}", object_tint);
  if (!(procedural_probability >= 0 && procedural_probability <= 1))
    core::throw_input_error("procedural_probability must be in [0, 1], got {}", procedural_probability);
  check_range(skin_tone, "skin_tone", 0, 1);
  check_range(specular, "specular", 0, 1);
  if (texture_style != "category") parse_texture_style(texture_style);
  if (!(product_texture_probability >= 0 && product_texture_probability <= 1))
    core::throw_input_error("product_texture_probability must be in [0, 1], got {}", product_texture_probability);
  if (product_texture_probability > 0 && texture_style != "category")
    core::throw_input_error("product_texture_probability needs texture_style 'category' (got '{}')", texture_style);
  if (texture_size < 16 || texture_size > 4096)
    core::throw_input_error("texture_size must be in [16, 4096] texels, got {}", texture_size);
  if (!(skin_detail >= 0 && skin_detail <= 0.5)) core::throw_input_error("skin_detail must be in [0, 0.5], got {}", skin_detail);
}

void MvOccluderOptions::check() const {
  if (!(forearm_probability >= 0 && forearm_probability <= 1))
    core::throw_input_error("forearm_probability must be in [0, 1], got {}", forearm_probability);
  check_range(forearm_length_m, "forearm_length_m", 0.01, 1);
  check_range(forearm_radius_m, "forearm_radius_m", 0.005, 0.2);
}

void MvRejectionOptions::check() const {
  if (min_hand_pixels < 0 || min_object_pixels < 0) core::throw_input_error("minimum pixel counts must be >= 0");
  if (!(min_object_visibility >= 0 && min_object_visibility <= 1))
    core::throw_input_error("min_object_visibility must be in [0, 1], got {}", min_object_visibility);
  if (max_view_attempts < 1 || max_scene_attempts < 1) core::throw_input_error("attempt limits must be >= 1");
}

void MvHandShapeOptions::check() const {
  check_range(scale, "hand_shape.scale", 0.5, 2.0);
  check_range(finger_length, "hand_shape.finger_length", 0.5, 2.0);
  if (!(mano_beta_std >= 0 && mano_beta_std <= 5))
    core::throw_input_error("hand_shape.mano_beta_std must be in [0, 5], got {}", mano_beta_std);
  if (!(mano_beta_max >= 0 && mano_beta_max <= 5))
    core::throw_input_error("hand_shape.mano_beta_max must be in [0, 5], got {}", mano_beta_max);
}

void MvObjectSourceOptions::check() const {
  if (source.empty()) core::throw_input_error("source must be 'procedural' or a folder");
  check_range(size_m, "size_m", 0.005, 2);
  if (source == "procedural")
    for (const auto& c : categories) parse_category(c);
}

void MvStorageOptions::check() const {
  if (scenes_per_shard < 1) core::throw_input_error("scenes_per_shard must be >= 1, got {}", scenes_per_shard);
  if (deflate_level < 0 || deflate_level > 9) core::throw_input_error("deflate_level must be in [0, 9], got {}", deflate_level);
}

void MvSequenceOptions::check() const {
  if (frames < 1) core::throw_input_error("frames must be >= 1, got {}", frames);
  if (!(distance_m > 0)) core::throw_input_error("distance_m must be > 0, got {}", distance_m);
  if (!(fov_deg > 1 && fov_deg < 170)) core::throw_input_error("fov_deg must be in (1, 170), got {}", fov_deg);
  if (resolution[0] < 8 || resolution[1] < 8) core::throw_input_error("resolution sides must be >= 8");
}

void MvObmanOptions::check() const {
  if (scenes < 0) core::throw_input_error("scenes must be >= 0, got {}", scenes);
  if (grasp_max_attempts < 1) core::throw_input_error("grasp_max_attempts must be >= 1, got {}", grasp_max_attempts);
  hand_shape.check();
  objects.check();
  cameras.check();
  intrinsics.check();
  appearance.check();
  occluder.check();
  rejection.check();
  storage.check();
  sequence.check();
}

Eigen::Matrix4d look_at_cam_from_world(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d up(0, 0, 1);
  if (std::abs(z.dot(up)) > 0.999) up = Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d x0 = z.cross(up).normalized();
  const Eigen::Vector3d y0 = z.cross(x0);
  const double c = std::cos(roll), s = std::sin(roll);
  const Eigen::Vector3d x = c * x0 + s * y0;
  const Eigen::Vector3d y = -s * x0 + c * y0;
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  const Eigen::Matrix3d r = world_from_cam.transpose();
  return core::Rigid3d(r, -(r * eye)).matrix();
}

MvSceneGenerator::MvSceneGenerator(const MvObmanOptions& options) : options_(options) {
  options_.check();
  const std::string& h = options_.hand;
  if (h == "open") {
    hand_ = std::make_unique<HandModel>(load_open_hand(default_open_hand_path()));
  } else if (std::filesystem::path(h).extension() == ".npz") {
    hand_ = std::make_unique<HandModel>(load_mano_npz(h));
  } else {
    hand_ = std::make_unique<HandModel>(load_open_hand(h));
  }
  const auto& src = options_.objects;
  if (src.source == "procedural") {
    if (src.categories.empty()) {
      for (int c = 0; c < kNumObjectCategories; ++c) procedural_categories_.push_back(c);
    } else {
      for (const auto& c : src.categories) procedural_categories_.push_back(int(parse_category(c)));
    }
  } else {
    const std::filesystem::path root(src.source);
    if (!std::filesystem::is_directory(root))
      core::throw_input_error("objects.source: '{}' is neither 'procedural' nor a folder", src.source);
    for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
      if (!e.is_regular_file() || !is_mesh_file(e.path())) continue;
      const auto rel = std::filesystem::relative(e.path(), root);
      const std::string cat = std::distance(rel.begin(), rel.end()) > 1 ? rel.begin()->string() : "";
      if (!src.categories.empty() && std::find(src.categories.begin(), src.categories.end(), cat) == src.categories.end())
        continue;
      mesh_files_.push_back(e.path());
    }
    std::sort(mesh_files_.begin(), mesh_files_.end());
    if (mesh_files_.empty())
      core::throw_input_error("objects.source: no mesh files (obj/ply/off/stl/glb/gltf/fbx/dae) of the requested "
                              "categories under '{}'", src.source);
    for (const auto& p : mesh_files_) {
      const auto rel = std::filesystem::relative(p, root);
      mesh_categories_.push_back(std::distance(rel.begin(), rel.end()) > 1 ? rel.begin()->string() : "");
    }
  }
}

MvSceneGenerator::~MvSceneGenerator() = default;

MvSceneSpec MvSceneGenerator::sample_spec(uint64_t index, int attempt) const {
  const MvObmanOptions& o = options_;
  core::Rng rng = core::Rng(o.seed, index).substream(uint64_t(attempt));
  MvSceneSpec s;
  s.seed = o.seed;
  s.index = index;
  s.attempt = attempt;

  core::Rng object_rng = rng.substream(1);
  if (mesh_files_.empty()) {
    const int c = procedural_categories_[size_t(object_rng.uniform_int(0, int64_t(procedural_categories_.size()) - 1))];
    ObjectOptions oo;
    oo.min_size = o.objects.size_m.first;
    oo.max_size = o.objects.size_m.second;
    oo.texture_size = o.appearance.texture_size;
    if (o.appearance.texture_style != "category") oo.texture_style = parse_texture_style(o.appearance.texture_style);
    // Its own stream, so that data without product textures draws exactly what it always drew.
    if (o.appearance.product_texture_probability > 0 && rng.substream(7).bernoulli(o.appearance.product_texture_probability))
      oo.texture_style = TextureStyle::kProduct;
    s.object = make_object(ObjectCategory(c), object_rng, oo);
    s.category = std::string(category_name(ObjectCategory(c)));
    s.object_name = s.object.name;
  } else {
    const size_t k = size_t(object_rng.uniform_int(0, int64_t(mesh_files_.size()) - 1));
    s.object = core::load_mesh(mesh_files_[k]);
    s.category = mesh_categories_[k];
    s.object_name = mesh_files_[k].string();
    const core::Aabb3f box = core::bounds(s.object);
    const Eigen::Vector3f centre = 0.5f * (box.min + box.max);
    const float side = box.extent().maxCoeff();
    if (!(side > 0)) core::throw_input_error("{}: degenerate mesh (zero extent)", s.object_name);
    const float scale = float(draw(object_rng, o.objects.size_m)) / side;
    for (auto& v : s.object.vertices) v = (v - centre) * scale;
    if (s.object.normals.size() != s.object.vertices.size()) core::compute_vertex_normals(s.object);
  }

  s.hand_shape = sample_hand_shape(rng.substream(5));
  const MeshSdf sdf(s.object);
  GraspOptions go;
  go.max_attempts = o.grasp_max_attempts;
  // Synthesis on the model with the shape built in: the same hand as forward(pose, shape),
  // without blending the shape into every one of the thousands of forward passes.
  s.grasp = synthesize_grasp(hand_->with_shape(s.hand_shape), sdf, rng.substream(2).next_u64(), index, go);
  s.grasp.shape = s.hand_shape;
  s.hand_pose = s.grasp.pose;
  const HandOutput posed = hand_->forward(s.hand_pose, s.hand_shape);

  core::Rng look = rng.substream(3);
  s.skin_tone = draw(look, o.appearance.skin_tone);
  SkinTone tone;
  tone.tone = s.skin_tone;
  tone.redness = look.uniform(0.1, 0.5);
  s.hand = hand_mesh(*hand_, posed, hand_->skin_colors(tone, look.next_u64()));
  s.hand.name = hand_->name();
  s.hand_keypoints.assign(posed.keypoints.begin(), posed.keypoints.end());
  s.lighting = sample_lighting(look, o.appearance);
  for (int c = 0; c < 3; ++c)
    s.object_material.base_color[c] = float(std::clamp(1.0 + o.appearance.object_tint * look.uniform(-1, 1), 0.0, 2.0));
  s.object_material.specular = float(draw(look, o.appearance.specular));
  s.object_material.shininess = float(look.uniform(8, 64));
  if (look.bernoulli(o.appearance.procedural_probability)) {
    s.object_material.procedural = look.bernoulli(0.5) ? render::Material::Procedural::kChecker
                                                       : render::Material::Procedural::kNoise;
    s.object_material.albedo2 = Eigen::Vector3f(float(look.uniform()), float(look.uniform()), float(look.uniform()));
    s.object_material.procedural_scale = float(look.uniform(0.005, 0.03));
  }
  s.hand_material.specular = float(look.uniform(0.0, 0.1));
  if (o.appearance.skin_detail > 0) {
    // Its own stream, so scenes without skin detail draw exactly what they always drew.
    core::Rng skin = rng.substream(6);
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (const auto& c : s.hand.colors) mean += c;
    if (!s.hand.colors.empty()) mean /= float(s.hand.colors.size());
    const double depth = o.appearance.skin_detail * skin.uniform(0.6, 1.0);
    s.hand_material.procedural = render::Material::Procedural::kNoise;
    s.hand_material.albedo2 = (mean.array() * Eigen::Array3f(float(1 - depth), float(1 - 1.2 * depth), float(1 - 1.3 * depth))).matrix();
    s.hand_material.procedural_scale = float(skin.uniform(0.002, 0.004));
  }

  core::Rng pose_rng = rng.substream(4);
  s.world_from_object = core::Rigid3d(core::so3::random_rotation(pose_rng), Eigen::Vector3d::Zero()).matrix();
  s.world_from_hand = s.world_from_object * s.grasp.object_from_hand;
  const auto& res = o.intrinsics.resolutions;
  s.resolution = res[size_t(pose_rng.uniform_int(0, int64_t(res.size()) - 1))];

  if (pose_rng.bernoulli(o.occluder.forearm_probability)) {
    s.has_forearm = true;
    const double length = draw(pose_rng, o.occluder.forearm_length_m);
    const double radius = draw(pose_rng, o.occluder.forearm_radius_m);
    s.forearm = render::make_capsule(float(radius), float(length), 24, 6);
    s.forearm.colors.assign(s.forearm.vertices.size(), hand_->skin_colors(tone, 0).front());
    // Along the wrist -> elbow direction, starting inside the stump of the hand mesh.
    const Eigen::Vector3d dir = -hand_->finger_direction();
    const Eigen::Vector3d start = posed.joints[0] + 0.01 * dir;
    const Eigen::Vector3d centre = start + (0.5 * length + radius) * dir;
    const Eigen::Matrix3d r = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir).toRotationMatrix();
    s.world_from_forearm = s.world_from_hand * core::Rigid3d(r, centre).matrix();
  }

  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const core::Rigid3d world_from_object = core::Rigid3d::from_matrix(s.world_from_object);
  const core::Rigid3d world_from_hand = core::Rigid3d::from_matrix(s.world_from_hand);
  for (const auto& v : s.object.vertices) sum += world_from_object * v.cast<double>();
  for (const auto& v : s.hand.vertices) sum += world_from_hand * v.cast<double>();
  s.centroid = sum / double(s.object.vertices.size() + s.hand.vertices.size());
  return s;
}

Eigen::VectorXd MvSceneGenerator::sample_hand_shape(core::Rng rng) const {
  const MvHandShapeOptions& o = options_.hand_shape;
  Eigen::VectorXd shape = Eigen::VectorXd::Zero(hand_->num_shape_params());
  if (hand_->is_mano()) {
    for (Eigen::Index k = 0; k < shape.size(); ++k)
      shape[k] = std::clamp(o.mano_beta_std * rng.normal(), -o.mano_beta_max, o.mano_beta_max);
  } else {
    shape[0] = std::log(draw(rng, o.scale));
    for (int f = 0; f < kNumFingers; ++f) shape[1 + f] = std::log(draw(rng, o.finger_length));
  }
  return shape;
}

MvView MvSceneGenerator::sample_view(const MvSceneSpec& spec, int view, int draw_index) const {
  const MvCameraOptions& c = options_.cameras;
  const MvIntrinsicsOptions& k = options_.intrinsics;
  core::Rng rng = core::Rng(spec.seed, spec.index).substream(uint64_t(spec.attempt)).substream(1000 + uint64_t(view))
                      .substream(uint64_t(draw_index));
  MvView v;
  v.attempts = draw_index + 1;
  v.distance_m = draw(rng, c.distance_m);
  v.azimuth_deg = draw(rng, c.azimuth_deg);
  v.elevation_deg = draw(rng, c.elevation_deg);
  v.roll_deg = draw(rng, c.roll_deg);
  const double az = v.azimuth_deg * core::kRadPerDeg, el = v.elevation_deg * core::kRadPerDeg;
  const Eigen::Vector3d eye =
      spec.centroid + v.distance_m * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Eigen::Vector3d jitter(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  v.cam_from_world = look_at_cam_from_world(eye, spec.centroid + c.look_at_jitter_m * jitter, v.roll_deg * core::kRadPerDeg);
  v.fov_deg = draw(rng, k.fov_deg);
  const int w = spec.resolution[0], h = spec.resolution[1];
  v.camera.width = w;
  v.camera.height = h;
  v.camera.fx = v.camera.fy = core::focal_from_fov(v.fov_deg * core::kRadPerDeg, w);
  v.camera.cx = 0.5 * (w - 1) + k.principal_point_jitter * w * rng.uniform(-1, 1);
  v.camera.cy = 0.5 * (h - 1) + k.principal_point_jitter * h * rng.uniform(-1, 1);
  return v;
}

render::Scene MvSceneGenerator::make_render_scene(render::Renderer& renderer, const MvSceneSpec& spec, Uploaded& up) const {
  render::Scene scene;
  scene.lighting = spec.lighting;
  auto add = [&](const core::TriangleMesh& mesh, const Eigen::Matrix4d& pose, uint16_t label, const render::Material& m) {
    render::Instance inst;
    inst.mesh = renderer.add_mesh(mesh);
    up.meshes.push_back(inst.mesh);
    inst.world_from_mesh = pose;
    inst.label = label;
    inst.material = m;
    scene.instances.push_back(inst);
  };
  add(spec.hand, spec.world_from_hand, kLabelHand, spec.hand_material);
  add(spec.object, spec.world_from_object, kLabelObject, spec.object_material);
  if (spec.has_forearm) add(spec.forearm, spec.world_from_forearm, kLabelForearm, spec.hand_material);
  return scene;
}

void MvSceneGenerator::release(render::Renderer& renderer, Uploaded& up) {
  for (int id : up.meshes) renderer.remove_mesh(id);
  up.meshes.clear();
}

MvScene MvSceneGenerator::generate(render::Renderer& renderer, uint64_t index) const {
  const MvRejectionOptions& rj = options_.rejection;
  const int num_views = options_.cameras.views_per_scene;
  const std::array<uint16_t, 2> labels = {kLabelHand, kLabelObject};
  render::Outputs outputs;  // rgb, depth, mask
  outputs.coverage = true;  // + every label's alone mask: visibility from the same render
  std::string last_reason;
  for (int attempt = 0; attempt < rj.max_scene_attempts; ++attempt) {
    MvScene out;
    out.spec = sample_spec(index, attempt);
    if (rj.require_valid_grasp && !out.spec.grasp.valid) {
      last_reason = fmt::format("attempt {}: no valid grasp on {}", attempt, out.spec.object_name);
      continue;
    }
    Uploaded up;
    const render::Scene scene = make_render_scene(renderer, out.spec, up);
    out.views.resize(size_t(num_views));
    // Round d renders draw d of every view not yet accepted, in one pipelined batch. A view's
    // accepted draw is its first passing one, as if the views were drawn one after another.
    std::vector<int> pending(static_cast<size_t>(num_views));
    for (int v = 0; v < num_views; ++v) pending[size_t(v)] = v;
    for (int d = 0; d < rj.max_view_attempts && !pending.empty(); ++d) {
      std::vector<MvView> draws;
      std::vector<render::View> views;
      for (int v : pending) {
        draws.push_back(sample_view(out.spec, v, d));
        views.push_back(render::View{draws.back().camera, draws.back().cam_from_world, std::nullopt});
      }
      std::vector<int> rejected;
      renderer.render_batch(scene, views, outputs, [&](size_t i, render::RenderedView&& r) {
        MvView& mv = draws[i];
        for (const auto& lv : render::label_visibility(r, labels)) {
          const double ratio = lv.alone_pixels > 0 ? double(lv.visible_pixels) / double(lv.alone_pixels) : 0.0;
          if (lv.label == kLabelHand) {
            mv.hand_pixels = lv.visible_pixels;
            mv.hand_visibility = ratio;
          } else {
            mv.object_pixels = lv.visible_pixels;
            mv.object_visibility = ratio;
          }
        }
        const bool accepted = mv.hand_pixels >= rj.min_hand_pixels && mv.object_pixels >= rj.min_object_pixels &&
                              mv.object_visibility >= rj.min_object_visibility;
        if (!accepted) {
          rejected.push_back(pending[i]);
          return;
        }
        const Eigen::Vector3d eye = core::Rigid3d::from_matrix(mv.cam_from_world).target_origin_in_source();
        mv.distance_m = (eye - out.spec.centroid).norm();
        mv.rgb = std::move(r.rgb);
        mv.depth = std::move(r.depth);
        mv.mask = std::move(r.mask);
        out.views[size_t(pending[i])] = std::move(mv);
      });
      pending = std::move(rejected);
    }
    release(renderer, up);
    if (pending.empty()) return out;
    last_reason = fmt::format("attempt {}: view {} failed the rejection rules {} times (min_hand_pixels {}, "
                              "min_object_pixels {}, min_object_visibility {})",
                              attempt, pending.front(), rj.max_view_attempts, rj.min_hand_pixels, rj.min_object_pixels,
                              rj.min_object_visibility);
  }
  core::throw_input_error("scene {} (seed {}): no attempt of {} passed: {}", index, options_.seed, rj.max_scene_attempts,
                          last_reason);
}

core::TriangleMesh hand_object_mesh(const MvSceneSpec& spec) {
  core::TriangleMesh m = spec.object;
  m.texture = {};
  m.uvs.clear();
  const Eigen::Vector3f grey(0.7f, 0.7f, 0.7f);
  m.colors.assign(m.vertices.size(), grey);
  const int offset = int(m.vertices.size());
  const core::Rigid3d object_from_hand = core::Rigid3d::from_matrix(spec.grasp.object_from_hand);
  for (size_t i = 0; i < spec.hand.vertices.size(); ++i) {
    m.vertices.push_back((object_from_hand * spec.hand.vertices[i].cast<double>()).cast<float>());
    m.colors.push_back(i < spec.hand.colors.size() ? spec.hand.colors[i] : grey);
  }
  for (const auto& f : spec.hand.faces) m.faces.push_back(f + Eigen::Vector3i::Constant(offset));
  m.normals.clear();
  core::compute_vertex_normals(m);
  m.name = "hand_object";
  return m;
}

}  // namespace host3r::datagen
