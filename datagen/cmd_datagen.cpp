#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <optional>

#include "cli/commands.h"
#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "datagen/grasp_set.h"
#include "datagen/mano_model.h"
#include "datagen/open_hand.h"

namespace host3r::cli {

int cmd_datagen(int argc, char** argv) {
  CLI::App app{"Synthetic data: open hand asset, procedural objects, grasps", argv[0]};
  app.require_subcommand(1);

  auto* make_hand = app.add_subcommand("make-hand", "Derive the open hand asset from the MakeHuman base mesh");
  std::string makehuman_dir = "../shared/assets/makehuman";
  std::string hand_out = datagen::default_open_hand_path().string();
  double stump = datagen::OpenHandOptions{}.stump_length;
  make_hand->add_option("--makehuman", makehuman_dir, "Folder with base.obj and the game_engine rig/weights")
      ->capture_default_str();
  make_hand->add_option("--out", hand_out, "Asset file to write")->capture_default_str();
  make_hand->add_option("--stump", stump, "Forearm length kept beyond the wrist (m)")->capture_default_str();

  auto* make_object = app.add_subcommand("make-object", "Write one procedural object (OBJ or PLY, with texture)");
  std::string category = "random";
  uint64_t object_seed = 1, object_index = 0;
  std::string object_out;
  make_object->add_option("--category", category, "bottle|mug|can|jar|bowl|box|phone|remote|knife|ball|random")
      ->capture_default_str();
  make_object->add_option("--seed", object_seed, "Seed")->capture_default_str();
  make_object->add_option("--index", object_index, "Item index (generator stream)")->capture_default_str();
  make_object->add_option("--out", object_out, "Output .obj or .ply")->required();

  auto* sample = app.add_subcommand("sample-grasps", "Synthesize grasps on procedural objects; report rate and speed");
  datagen::GraspSetOptions set;
  std::string grasp_out, export_dir, hand_path = datagen::default_open_hand_path().string(), mano_path;
  sample->add_option("--count", set.count, "Number of grasps (object i has category i mod 10)")->capture_default_str();
  sample->add_option("--seed", set.seed, "Seed")->capture_default_str();
  sample->add_option("--first-index", set.first_index, "Index of the first item")->capture_default_str();
  sample->add_option("--max-attempts", set.grasp.max_attempts, "Attempts per grasp")->capture_default_str();
  sample->add_option("--hand", hand_path, "Open hand asset")->capture_default_str();
  sample->add_option("--mano", mano_path, "Use a MANO .npz instead of the open hand");
  sample->add_option("--out", grasp_out, "Write the grasps and stats as JSON");
  sample->add_option("--export", export_dir, "Write object_<i>.obj and hand_<i>.ply (object frame) per grasp");

  CLI11_PARSE(app, argc, argv);

  if (make_hand->parsed()) {
    const datagen::DerivedOpenHand hand = datagen::derive_open_hand(makehuman_dir, {.stump_length = stump});
    datagen::write_open_hand_asset(hand_out, hand);
    fmt::print("wrote {}: {} vertices, {} faces, tips {} {} {} {} {}\n", hand_out, hand.data.vertices.size(),
               hand.data.faces.size(), hand.data.tip_vertices[0], hand.data.tip_vertices[1],
               hand.data.tip_vertices[2], hand.data.tip_vertices[3], hand.data.tip_vertices[4]);
  } else if (make_object->parsed()) {
    core::Rng rng(object_seed, object_index);
    const core::TriangleMesh mesh = category == "random"
                                        ? datagen::make_random_object(rng)
                                        : datagen::make_object(datagen::parse_category(category), rng);
    core::save_mesh(object_out, mesh);
    const core::Aabb3f box = core::bounds(mesh);
    fmt::print("wrote {}: {} ({} vertices, {} faces, {:.3f} x {:.3f} x {:.3f} m)\n", object_out, mesh.name,
               mesh.num_vertices(), mesh.num_faces(), box.extent().x(), box.extent().y(), box.extent().z());
  } else if (sample->parsed()) {
    if (set.count < 1) core::throw_input_error("--count must be >= 1, got {}", set.count);
    if (set.grasp.max_attempts < 1) core::throw_input_error("--max-attempts must be >= 1, got {}", set.grasp.max_attempts);
    const datagen::HandModel hand =
        mano_path.empty() ? datagen::load_open_hand(hand_path) : datagen::load_mano_npz(mano_path);
    datagen::GraspSetStats stats;
    const auto records = datagen::sample_grasp_set(hand, set, &stats);
    fmt::print("{} grasps: {} valid ({:.1f}%), valid at the first attempt {:.1f}%, {} attempts, "
               "{:.2f} grasps/s ({:.3f} s synthesis, {:.3f} s objects + distance structures)\n",
               stats.grasps, stats.valid, 100.0 * stats.valid / stats.grasps,
               100.0 * stats.valid_first_attempt / stats.grasps, stats.attempts, stats.grasps_per_second(),
               stats.grasp_seconds, stats.object_seconds);
    std::array<int, datagen::kNumObjectCategories> total{}, valid{};
    for (const auto& r : records) {
      ++total[static_cast<int>(r.category)];
      valid[static_cast<int>(r.category)] += r.grasp.valid;
    }
    for (int c = 0; c < datagen::kNumObjectCategories; ++c)
      if (total[c] > 0) fmt::print("  {:<7} {}/{}\n", datagen::kObjectCategoryNames[c], valid[c], total[c]);
    if (!grasp_out.empty()) {
      core::write_file_atomic(grasp_out, datagen::grasp_set_json(hand.name(), set, records, stats));
      fmt::print("wrote {}\n", grasp_out);
    }
    if (!export_dir.empty()) {
      core::ensure_directory(export_dir);
      for (const auto& r : records) {
        core::save_mesh(core::fs::path(export_dir) / fmt::format("object_{}.obj", r.index),
                        datagen::grasp_set_object(set, r.index));
        const datagen::HandOutput posed = hand.forward(r.grasp.pose);
        core::TriangleMesh hm = datagen::hand_mesh(hand, posed, hand.skin_colors({}, r.index));
        const auto verts = datagen::grasp_vertices(hand, r.grasp);
        for (size_t v = 0; v < verts.size(); ++v) hm.vertices[v] = verts[v].cast<float>();
        core::compute_vertex_normals(hm);
        core::save_mesh(core::fs::path(export_dir) / fmt::format("hand_{}.ply", r.index), hm);
      }
      fmt::print("wrote {} object/hand mesh pairs to {}\n", records.size(), export_dir);
    }
  }
  return 0;
}

}  // namespace host3r::cli
