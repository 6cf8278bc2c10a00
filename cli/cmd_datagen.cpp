#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <array>
#include <memory>
#include <optional>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/io/config.h"
#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/io/image.h"
#include "datagen/grasp_preview.h"
#include "datagen/grasp_set.h"
#include "datagen/mv_generate.h"  // Multi-View ObMan (generate / inspect / sequence)
#include "datagen/mv_sequence.h"
#include "render/renderer.h"
#include "datagen/mano_model.h"
#include "datagen/open_hand.h"

namespace host3r::cli {
namespace {

// host3r datagen make-hand
struct MakeHand {
  std::string makehuman_dir = "../shared/assets/makehuman";
  std::string hand_out = datagen::default_open_hand_path().string();
  double stump = datagen::OpenHandOptions{}.stump_length;

  void add(CLI::App& sub) {
    sub.add_option("--makehuman", makehuman_dir, "Folder with base.obj and the game_engine rig/weights")
        ->capture_default_str();
    sub.add_option("--out", hand_out, "Asset file to write")->capture_default_str();
    sub.add_option("--stump", stump, "Forearm length kept beyond the wrist (m)")->capture_default_str();
  }

  int run() {
    const datagen::DerivedOpenHand hand = datagen::derive_open_hand(makehuman_dir, {.stump_length = stump});
    datagen::write_open_hand_asset(hand_out, hand);
    fmt::print("wrote {}: {} vertices, {} faces, tips {} {} {} {} {}\n", hand_out, hand.data.vertices.size(),
               hand.data.faces.size(), hand.data.tip_vertices[0], hand.data.tip_vertices[1],
               hand.data.tip_vertices[2], hand.data.tip_vertices[3], hand.data.tip_vertices[4]);
    return 0;
  }
};

// host3r datagen make-object
struct MakeObject {
  std::string category = "random";
  uint64_t object_seed = 1, object_index = 0;
  std::string object_out;

  void add(CLI::App& sub) {
    sub.add_option("--category", category, "bottle|mug|can|jar|bowl|box|phone|remote|knife|ball|random")
        ->capture_default_str();
    sub.add_option("--seed", object_seed, "Seed")->capture_default_str();
    sub.add_option("--index", object_index, "Item index (generator stream)")->capture_default_str();
    sub.add_option("--out", object_out, "Output .obj or .ply")->required();
  }

  int run() {
    core::Rng rng(object_seed, object_index);
    const core::TriangleMesh mesh = category == "random"
                                        ? datagen::make_random_object(rng)
                                        : datagen::make_object(datagen::parse_category(category), rng);
    core::save_mesh(object_out, mesh);
    const core::Aabb3f box = core::bounds(mesh);
    fmt::print("wrote {}: {} ({} vertices, {} faces, {:.3f} x {:.3f} x {:.3f} m)\n", object_out, mesh.name,
               mesh.num_vertices(), mesh.num_faces(), box.extent().x(), box.extent().y(), box.extent().z());
    return 0;
  }
};

// host3r datagen sample-grasps
struct SampleGrasps {
  datagen::GraspSetOptions set;
  std::string grasp_out, export_dir, hand_path = datagen::default_open_hand_path().string(), mano_path;

  void add(CLI::App& sub) {
    sub.add_option("--count", set.count, "Number of grasps (object i has category i mod 10)")->capture_default_str();
    sub.add_option("--seed", set.seed, "Seed")->capture_default_str();
    sub.add_option("--first-index", set.first_index, "Index of the first item")->capture_default_str();
    sub.add_option("--max-attempts", set.grasp.max_attempts, "Attempts per grasp")->capture_default_str();
    sub.add_option("--hand", hand_path, "Open hand asset")->capture_default_str();
    sub.add_option("--mano", mano_path, "Use a MANO .npz instead of the open hand");
    sub.add_option("--out", grasp_out, "Write the grasps and stats as JSON");
    sub.add_option("--export", export_dir, "Write object_<i>.obj and hand_<i>.ply (object frame) per grasp");
  }

  int run() {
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
    const auto& a = stats.attempt_stats;
    fmt::print("attempts: {} valid, {} missed the object, {} penetrating > bound; by fingers in contact 0..5: {}\n",
               a.valid, a.missed, a.penetrating, fmt::join(a.fingers, " "));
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
    return 0;
  }
};

// host3r datagen preview-grasp
struct PreviewGrasp {
  datagen::GraspSetOptions preview_set;
  std::string preview_out, preview_hand = datagen::default_open_hand_path().string();
  int tile = datagen::PreviewOptions{}.tile;

  void add(CLI::App& sub) {
    preview_set.count = 10;
    sub.add_option("--count", preview_set.count, "Grasps (rows; object i has category i mod 10)")->capture_default_str();
    sub.add_option("--seed", preview_set.seed, "Seed (same items as sample-grasps)")->capture_default_str();
    sub.add_option("--first-index", preview_set.first_index, "Index of the first item")->capture_default_str();
    sub.add_option("--hand", preview_hand, "Open hand asset")->capture_default_str();
    sub.add_option("--tile", tile, "Pixels per view")->capture_default_str();
    sub.add_option("--out", preview_out, "Output PNG")->required();
  }

  int run() {
    if (preview_set.count < 1 || tile < 16)
      core::throw_input_error("--count must be >= 1 and --tile >= 16, got {} and {}", preview_set.count, tile);
    const datagen::HandModel hand = datagen::load_open_hand(preview_hand);
    const auto records = datagen::sample_grasp_set(hand, preview_set);
    std::vector<core::TriangleMesh> objects;
    for (const auto& r : records) objects.push_back(datagen::grasp_set_object(preview_set, r.index));
    std::vector<datagen::PreviewItem> items;
    for (size_t i = 0; i < records.size(); ++i) items.push_back({&objects[i], records[i].grasp});
    render::Renderer renderer;
    const core::ImageU8 sheet = datagen::grasp_contact_sheet(renderer, hand, items, {.tile = tile});
    core::write_image(preview_out, sheet);
    int valid = 0;
    for (const auto& r : records) valid += r.grasp.valid;
    fmt::print("wrote {}: {} grasps ({} valid) x 3 views\n", preview_out, records.size(), valid);
    return 0;
  }
};

// host3r datagen generate
struct Generate {
  std::string gen_config, gen_shard = "0/1";
  std::vector<std::string> gen_set;
  int64_t gen_scenes = -1;
  datagen::MvRunOptions gen_run;
  std::string gen_out;

  void add(CLI::App& sub) {
    sub.add_option("--config", gen_config, "YAML options (configs/datagen/mv_obman.yaml)")->required();
    sub.add_option("--out", gen_out, "Output folder")->required();
    sub.add_option("--scenes", gen_scenes, "Override the number of scenes");
    sub.add_option("--shard", gen_shard, "Part i/n of the shards (SLURM array / MPI rank)")->capture_default_str();
    sub.add_option("--workers", gen_run.workers, "Render threads")->capture_default_str();
    sub.add_option("--set", gen_set, "Option overrides key.path=value");
    sub.add_flag("--export-exr", gen_run.export_exr, "Also write per-view EXR (depth, XYZ, mask) and PNG RGB");
  }

  int run() {
    auto options = core::load_config<datagen::MvObmanOptions>(gen_config);
    core::apply_config_overrides(options, gen_set);
    if (gen_scenes >= 0) options.scenes = gen_scenes;
    options.check();
    datagen::parse_shard_spec(gen_shard, gen_run.shard_index, gen_run.shard_count);
    gen_run.out = gen_out;
    const datagen::MvRunReport r = datagen::generate_mv_obman(options, gen_run);
    fmt::print("{}: shards {} in the dataset, {} for this run: {} complete already, {} written ({} scenes, {} views, "
               "{:.1f} MB, {} rejected scene draws) in {:.1f} s ({:.1f} views/s)\n",
               gen_out, r.shards_total, r.shards_assigned, r.shards_skipped, r.shards_written, r.scenes_written,
               r.views_written, r.bytes_written / 1e6, r.scene_redraws, r.seconds,
               r.seconds > 0 ? r.views_written / r.seconds : 0.0);
    return 0;
  }
};

// host3r datagen inspect
struct Inspect {
  std::string inspect_dir;
  int inspect_tiles = 32, inspect_tile_width = 160;

  void add(CLI::App& sub) {
    sub.add_option("dir", inspect_dir, "Generator output folder")->required();
    sub.add_option("--tiles", inspect_tiles, "Views in the contact sheet")->capture_default_str();
    sub.add_option("--tile-width", inspect_tile_width, "Tile width in pixels")->capture_default_str();
  }

  int run() {
    core::fs::path sheet;
    fmt::print("{}", datagen::inspect_mv_obman(inspect_dir, inspect_tiles, inspect_tile_width, &sheet));
    if (!sheet.empty()) fmt::print("contact sheet: {}\n", sheet.string());
    return 0;
  }
};

// host3r datagen sequence
struct Sequence {
  std::string seq_config, seq_out;
  std::vector<std::string> seq_set;

  void add(CLI::App& sub) {
    sub.add_option("--config", seq_config, "YAML options (the 'sequence' section and the scene sampling)")->required();
    sub.add_option("--out", seq_out, "Output folder")->required();
    sub.add_option("--set", seq_set, "Option overrides key.path=value (e.g. sequence.frames=120)");
  }

  int run() {
    auto options = core::load_config<datagen::MvObmanOptions>(seq_config);
    core::apply_config_overrides(options, seq_set);
    const datagen::MvSceneGenerator generator(options);
    render::Renderer renderer;
    const datagen::MvSequenceReport r = datagen::write_mv_sequence(generator, renderer, seq_out);
    const std::string what = r.category.empty() ? fmt::format("a grasp of {}", r.object_name)
                                                : fmt::format("a {} grasp", r.category);
    fmt::print("wrote {}: {} frames of {} in {:.1f} s\n", seq_out, r.frames, what, r.seconds);
    return 0;
  }
};

constexpr std::array kDatagenSubcommands = {
    Subcommand{"make-hand", "Derive the open hand asset from the MakeHuman base mesh", subcommand_setup<MakeHand>},
    Subcommand{"make-object", "Write one procedural object (OBJ or PLY, with texture)", subcommand_setup<MakeObject>},
    Subcommand{"sample-grasps", "Synthesize grasps on procedural objects; report rate and speed", subcommand_setup<SampleGrasps>},
    Subcommand{"preview-grasp", "Render grasps on procedural objects to a contact sheet PNG", subcommand_setup<PreviewGrasp>},
    Subcommand{"generate", "Generate Multi-View ObMan HDF5 shards (resumable, shardable)", subcommand_setup<Generate>},
    Subcommand{"inspect", "Counts, histograms and a contact sheet of a generated folder", subcommand_setup<Inspect>},
    Subcommand{"sequence", "Render a turntable sequence of one grasp with GT poses and mesh", subcommand_setup<Sequence>},
};

}  // namespace

int cmd_datagen(int argc, char** argv) {
  CLI::App app{command_description("datagen"), argv[0]};
  return run_subcommands(app, kDatagenSubcommands, argc, argv);
}

}  // namespace host3r::cli
