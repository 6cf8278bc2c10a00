#pragma once
// MANO loader: a user's own MANO_RIGHT/LEFT converted once from the original pickle to a
// plain .npz (never shipped here; MANO's licence forbids redistribution). Arrays, as in
// ../shared/spec/datasets.md (N = 778 vertices for real MANO, S = 10 betas):
//    v_template (N, 3)   faces or f (F, 3)   shapedirs (N, 3, S)   posedirs (N, 3, 135)
//    J_regressor (16, N) weights (N, 16)     kintree_table (2, 16) (row 0 = parents;
//    the root's entry may be -1 or 2^32-1)   hands_components (45, 45)   hands_mean (45)
// hands_components and hands_mean are optional (PCA pose only). The returned HandModel
// implements MANO's LBS exactly (hand_model.h): v_shaped = v_template + shapedirs . beta,
// J = J_regressor . v_shaped, v_posed = v_shaped + posedirs . concat_k vec(R_k - I),
// v = sum_k w_k G'_k v_posed.
#include <array>
#include <filesystem>

#include "datagen/hand_model.h"

namespace host3r::datagen {

struct ManoOptions {
  // Fingertip vertices (thumb, index, middle, ring, pinky); MANO's common convention.
  std::array<int, kNumFingers> tip_vertices = {745, 317, 444, 556, 673};
};

// Throws InputError naming the file and array, with expected vs got shapes, for missing
// arrays, wrong shapes, non-finite values or a kinematic tree other than MANO's.
HandModel load_mano_npz(const std::filesystem::path& path, const ManoOptions& options = {});

}  // namespace host3r::datagen
