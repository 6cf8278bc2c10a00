#include "cli/commands.h"

#include <array>
#include <stdexcept>

namespace host3r::cli {
namespace {

constexpr std::array kCommands = {
    Command{"info", "Print version, build options, thread settings and library versions", "", cmd_info},
    Command{"inspect", "Summarise .safetensors/.h5/.npy/.npz/.exr/.pth/image/mesh files (names, shapes, dtypes, stats)",
            "", cmd_inspect},
    Command{"eval", "Evaluate poses and meshes against ground truth (SHOWMe protocol): eval poses|recon|run|colmap",
            "The protocol and its metrics: eval/README.md.", cmd_eval},
    Command{"datagen", "Synthetic data: hand asset, objects, grasps, Multi-View ObMan shards, sequences (see --help)",
            "", cmd_datagen},
    Command{"render", "Render PNG/EXR previews (RGB, mask, depth, normals) of mesh files headless (EGL)", "",
            cmd_render},
    Command{"recon", "Reconstruct a coloured mesh (PLY/OBJ/GLB) from frames, masks, depth and poses: --method vh|tsdf|neural",
            "Input: a sequence or inference folder (rgb/, mask/, depth/, poses.json, intrinsics.json). vh = visual "
            "hull, tsdf = TSDF fusion of the depth, neural = a neural implicit surface with pose refinement (writes "
            "the refined poses.json).",
            cmd_recon},
    Command{"convert", "Convert a DUSt3R .pth checkpoint to safetensors (optionally checked against a model config)",
            "Input: a PyTorch .pth checkpoint (torch zip, state dict under 'model'). --grow-decoder D: a model "
            "file with D decoder blocks per view computing the input's function (a deeper start for training).",
            cmd_convert},
    Command{"train", "Train the pointmap network on Multi-View ObMan shards (resume, validation), or --eval-only a model",
            "Recipes and numbers: train/README.md.", cmd_train},
    Command{"infer", "Global hand-object poses from frames: pairwise pointmaps, PnP, Shonan + translation averaging",
            "Pairwise pointmaps -> Weiszfeld focal -> PnP RANSAC -> edge filter -> Shonan rotation + translation "
            "averaging. Writes OUT/{rgb,mask,depth}/, poses.json, intrinsics.json, edges.json, colmap/, points.ply, "
            "scene.glb, infer.json.",
            cmd_infer},
};

}  // namespace

std::span<const Command> commands() { return kCommands; }

std::string command_description(std::string_view name) {
  for (const Command& c : kCommands) {
    if (c.name != name) continue;
    std::string text(c.summary);
    if (!c.details.empty()) text += "\n\n" + std::string(c.details);
    return text;
  }
  throw std::logic_error("host3r: no command named '" + std::string(name) + "' in the dispatch table");
}

}  // namespace host3r::cli
