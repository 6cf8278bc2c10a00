// Views per second of the renderer on a ~10k-triangle textured hand + object scene, with the
// readback the data generator needs (RGB + depth + mask; optionally normals).
//
//   bench_render [--views N] [--repeats R] [--msaa S] [--set NAME] [--only-224|--only-512] ...
//
// Each repeat renders N orbiting views with one render_batch call (PBO pipelined readback) and
// times it; the table gives the median, min and max views/s over the repeats per resolution.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "core/util/timer.h"
#include "render/renderer.h"
#include "render/shapes.h"

namespace {

using namespace host3r;

// Appends b (posed by transform) to a.
void append(core::TriangleMesh& a, const core::TriangleMesh& b, const Eigen::Affine3f& transform) {
  const int base = static_cast<int>(a.vertices.size());
  for (size_t i = 0; i < b.vertices.size(); ++i) {
    a.vertices.push_back(transform * b.vertices[i]);
    a.normals.push_back((transform.linear() * b.normals[i]).normalized());
    a.uvs.push_back(b.uvs[i]);
  }
  for (const auto& f : b.faces) a.faces.emplace_back(f + Eigen::Vector3i::Constant(base));
}

// A hand-like mesh: palm capsule plus five three-segment capsule fingers, ~4.4k triangles.
core::TriangleMesh make_hand() {
  core::TriangleMesh hand;
  hand.name = "bench hand";
  Eigen::Affine3f palm = Eigen::Affine3f::Identity();
  palm.scale(Eigen::Vector3f(1.0f, 0.45f, 1.0f));
  append(hand, render::make_capsule(0.04f, 0.03f, 24, 6), palm);
  for (int finger = 0; finger < 5; ++finger) {
    const float x = -0.03f + 0.015f * float(finger);
    const float bend = 0.25f + 0.1f * float(finger);
    Eigen::Affine3f t = Eigen::Affine3f::Identity();
    t.translate(Eigen::Vector3f(x, 0.0f, 0.05f));
    if (finger == 0) t.rotate(Eigen::AngleAxisf(-0.8f, Eigen::Vector3f::UnitY()));
    for (int seg = 0; seg < 3; ++seg) {
      const float len = 0.022f - 0.004f * float(seg);
      t.rotate(Eigen::AngleAxisf(bend, Eigen::Vector3f::UnitX()));
      Eigen::Affine3f s = t;
      s.translate(Eigen::Vector3f(0, 0, 0.5f * len + 0.008f));
      append(hand, render::make_capsule(0.008f, len, 16, 4), s);
      t.translate(Eigen::Vector3f(0, 0, len + 0.008f));
    }
  }
  hand.texture = render::make_checker_texture(256, 16, {224, 172, 140}, {200, 150, 120});
  return hand;
}

// CPU seconds of the whole process (all llvmpipe threads), less sensitive than wall time to
// other jobs on a shared machine.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Args {
  int views = 64;
  int repeats = 7;
  int msaa = 1;
  bool texture = true;
  bool lights = true;
  bool cull = true;
  bool small = true;  // 224x224
  bool large = true;  // 512x384
  bool all_sets = false;
  std::string only_set;  // --set NAME: just this output set
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    auto value = [&](const char* name) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_render: %s needs a value\n", name);
        std::exit(2);
      }
      return std::atoi(argv[++i]);
    };
    if (!std::strcmp(argv[i], "--views")) a.views = value("--views");
    else if (!std::strcmp(argv[i], "--repeats")) a.repeats = value("--repeats");
    else if (!std::strcmp(argv[i], "--msaa")) a.msaa = value("--msaa");
    else if (!std::strcmp(argv[i], "--no-texture")) a.texture = false;
    else if (!std::strcmp(argv[i], "--no-lights")) a.lights = false;
    else if (!std::strcmp(argv[i], "--double-sided")) a.cull = false;
    else if (!std::strcmp(argv[i], "--only-224")) a.large = false;
    else if (!std::strcmp(argv[i], "--only-512")) a.small = false;
    else if (!std::strcmp(argv[i], "--all-outputs")) a.all_sets = true;
    else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) a.only_set = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_render [--views N] [--repeats R] [--msaa S] [--no-texture] [--no-lights] [--double-sided] [--only-224|--only-512] [--all-outputs] [--set NAME]\n");
      std::exit(2);
    }
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  render::RendererOptions options;
  options.msaa_samples = args.msaa;
  render::Renderer renderer(options);

  const core::TriangleMesh hand = make_hand();
  core::TriangleMesh object = render::make_icosphere(0.035f, 4);
  object.name = "bench object";
  object.texture = render::make_checker_texture(256, 8, {40, 90, 200}, {230, 230, 240});
  const render::MeshId hand_id = renderer.add_mesh(hand);
  const render::MeshId object_id = renderer.add_mesh(object);
  const size_t triangles = hand.num_faces() + object.num_faces();

  render::Scene scene;
  render::Material skin;
  skin.specular = 0.1f;
  skin.use_texture = args.texture;
  render::Material plastic;
  plastic.use_texture = args.texture;
  plastic.specular = 0.4f;
  plastic.shininess = 64.0f;
  Eigen::Matrix4d object_pose = Eigen::Matrix4d::Identity();
  object_pose.block<3, 1>(0, 3) = Eigen::Vector3d(0.0, -0.04, 0.06);
  // Both meshes are closed and outward-wound: back faces can be culled unless --double-sided.
  scene.instances = {render::Instance{hand_id, Eigen::Matrix4d::Identity(), 1, skin, true, !args.cull},
                     render::Instance{object_id, object_pose, 2, plastic, true, !args.cull}};
  scene.lighting.sh = render::sh_constant({0.35f, 0.35f, 0.35f});
  scene.lighting.sh[2] = Eigen::Vector3f(0.2f, 0.2f, 0.25f);
  scene.lighting.lights = {render::Light{render::Light::Kind::kDirectional, Eigen::Vector3f(0.3f, -0.5f, 0.8f).normalized(), {0.8f, 0.8f, 0.75f}},
                           render::Light{render::Light::Kind::kPoint, Eigen::Vector3f(0.2f, 0.2f, 0.3f), {0.05f, 0.05f, 0.05f}}};

  if (!args.lights) scene.lighting.lights.clear();
  std::printf("renderer: %s\n", renderer.context().describe().c_str());
  std::printf("scene: %zu triangles (hand %zu + object %zu), %s, %s, %s, msaa %d; %d views x %d repeats\n",
              triangles, hand.num_faces(), object.num_faces(), args.texture ? "textured" : "untextured",
              args.lights ? "SH + 2 lights (1 directional, 1 point) + specular" : "SH only",
              args.cull ? "back faces culled" : "double-sided", args.msaa, args.views, args.repeats);
  std::printf("LP_NUM_THREADS=%s\n", std::getenv("LP_NUM_THREADS") ? std::getenv("LP_NUM_THREADS") : "(unset)");
  std::printf("%-9s %-26s %10s %10s %10s %12s\n", "size", "outputs", "median/s", "min/s", "max/s", "cpu ms/view");

  struct Size {
    int w, h;
  };
  struct Set {
    const char* name;
    render::Outputs outputs;
  };
  const Set sets[] = {{"rgb+depth+mask", {true, true, true, false, false}},
                      {"rgb+depth+mask+normals", {true, true, true, true, false}},
                      {"rgb", {true, false, false, false, false}},
                      {"depth", {false, true, false, false, false}},
                      {"mask", {false, false, true, false, false}}};
  std::vector<Size> sizes;
  if (args.small) sizes.push_back({224, 224});
  if (args.large) sizes.push_back({512, 384});
  std::vector<Set> chosen;
  for (const Set& set : std::span(sets).first(args.all_sets || !args.only_set.empty() ? std::size(sets) : 2)) {
    if (args.only_set.empty() || args.only_set == set.name) chosen.push_back(set);
  }
  if (chosen.empty()) {
    std::fprintf(stderr, "bench_render: unknown --set '%s'\n", args.only_set.c_str());
    return 2;
  }
  for (const Size size : sizes) {
    std::vector<render::View> views;
    const double f = 0.9 * size.w;
    for (int i = 0; i < args.views; ++i) {
      const double a = 2 * std::numbers::pi * i / args.views;
      const Eigen::Vector3d eye(0.25 * std::cos(a), 0.25 * std::sin(a), 0.1 + 0.05 * std::sin(3 * a));
      const Eigen::Vector3d target(0, 0, 0.04);
      const Eigen::Vector3d z = (target - eye).normalized();
      const Eigen::Vector3d y = (-Eigen::Vector3d::UnitZ() + z.z() * z).normalized();
      Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
      cam_from_world.block<1, 3>(0, 0) = y.cross(z).transpose();
      cam_from_world.block<1, 3>(1, 0) = y.transpose();
      cam_from_world.block<1, 3>(2, 0) = z.transpose();
      cam_from_world.block<3, 1>(0, 3) = -(cam_from_world.topLeftCorner<3, 3>() * eye);
      views.push_back(render::View{render::Intrinsics{size.w, size.h, f, f * 1.02, 0.5 * size.w - 0.5, 0.5 * size.h - 0.5},
                                   cam_from_world, std::nullopt});
    }
    for (const Set& set : chosen) {
      double covered = 0;
      renderer.render_batch(scene, std::span(views).first(2), set.outputs);  // warm-up: shader compile, buffers
      std::vector<double> rates, cpu_ms;
      for (int r = 0; r < args.repeats; ++r) {
        const double cpu0 = process_cpu_seconds();
        core::Timer timer;
        renderer.render_batch(scene, views, set.outputs, [&](size_t, render::RenderedView&& v) {
          covered += double(std::count_if(v.mask.begin(), v.mask.end(), [](uint8_t l) { return l != 0; })) / double(v.mask.size());
        });
        rates.push_back(double(views.size()) / timer.seconds());
        cpu_ms.push_back(1e3 * (process_cpu_seconds() - cpu0) / double(views.size()));
      }
      std::sort(rates.begin(), rates.end());
      std::sort(cpu_ms.begin(), cpu_ms.end());
      std::printf("%4dx%-4d %-26s %10.1f %10.1f %10.1f %12.2f", size.w, size.h, set.name, rates[rates.size() / 2],
                  rates.front(), rates.back(), cpu_ms[cpu_ms.size() / 2]);
      if (set.outputs.mask) std::printf("   (%.0f%% of pixels covered)", 100.0 * covered / double(views.size() * rates.size()));
      std::printf("\n");
    }
  }
  return 0;
}
