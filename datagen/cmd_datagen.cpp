#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.h"
#include "datagen/open_hand.h"

namespace host3r::cli {

int cmd_datagen(int argc, char** argv) {
  CLI::App app{"Synthetic data: hand models, graspable objects, grasps", argv[0]};
  app.require_subcommand(1);

  auto* make_hand = app.add_subcommand("make-hand", "Derive the open hand asset from the MakeHuman base mesh");
  std::string makehuman_dir = "../shared/assets/makehuman";
  std::string hand_out = datagen::default_open_hand_path().string();
  double stump = datagen::OpenHandOptions{}.stump_length;
  make_hand->add_option("--makehuman", makehuman_dir, "Folder with base.obj and the game_engine rig/weights")
      ->capture_default_str();
  make_hand->add_option("--out", hand_out, "Asset file to write")->capture_default_str();
  make_hand->add_option("--stump", stump, "Forearm length kept beyond the wrist (m)")->capture_default_str();

  CLI11_PARSE(app, argc, argv);

  if (make_hand->parsed()) {
    const datagen::DerivedOpenHand hand = datagen::derive_open_hand(makehuman_dir, {.stump_length = stump});
    datagen::write_open_hand_asset(hand_out, hand);
    fmt::print("wrote {}: {} vertices, {} faces, tips {} {} {} {} {}\n", hand_out, hand.data.vertices.size(),
               hand.data.faces.size(), hand.data.tip_vertices[0], hand.data.tip_vertices[1],
               hand.data.tip_vertices[2], hand.data.tip_vertices[3], hand.data.tip_vertices[4]);
  }
  return 0;
}

}  // namespace host3r::cli
