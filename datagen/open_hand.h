#pragma once
// The open (CC0) hand: the right hand plus a short forearm stump cut from the MakeHuman hm08
// base mesh with its "game_engine" rig and skinning weights (../shared/assets/makehuman).
//
// Derivation (derive_open_hand):
//  - Joints: head of hand_r (wrist) and of {index,middle,pinky,ring,thumb}_{01,02,03}_r in
//    MANO's order; each head is the mean of the 8 vertices of its "joint-*" cube group.
//  - Cut: body vertices (group "body") weighted to one of the 16 hand bones or to lowerarm_r,
//    no farther than `stump_length` from the wrist along the wrist->elbow axis; faces (quads,
//    split into two triangles) whose corners are all kept; unreferenced vertices dropped.
//  - Weights: the 16 hand bones' weights; weight on any other bone (lowerarm_r, ...) goes to
//    the wrist; each row renormalised to sum 1.
//  - Units: MakeHuman decimetres -> metres (x 0.1).
//  - Canonical frame (MANO-like orientation, origin at the wrist joint): +z toward the thumb
//    side (index root minus pinky root, made orthogonal to the fingers), -x the finger
//    direction (wrist -> middle-finger root), +y = z x x the back of the hand; the palm faces
//    -y. (MANO's right-hand template: fingers along -x, thumb toward +z, palm toward -y.)
//  - Fingertips (keypoints 16..20): per finger, the vertex dominated by the distal bone that
//    lies farthest along that bone.
//
// Asset format (text, "host3r_hand 1"), written by write_open_hand_asset:
//    host3r_hand 1
//    name <name>
//    vertices N            then N lines "x y z" (metres, 7 decimals)
//    faces M               then M lines "a b c" (0-based, counter-clockwise outside)
//    joints 16             then 16 lines "parent x y z"
//    weights N             then N lines "count j w j w ..." (nonzero weights, 6 decimals)
//    tips 5                then one line: thumb index middle ring pinky vertex ids
//    source_vertices N     then one line per vertex: its index in base.obj
//    end
#include <filesystem>
#include <string>
#include <vector>

#include "datagen/hand_model.h"

namespace host3r::datagen {

struct OpenHandOptions {
  double stump_length = 0.035;  // metres of forearm kept beyond the wrist joint
};

struct DerivedOpenHand {
  HandModelData data;
  std::vector<int> source_vertices;  // index of each vertex in base.obj
};

// Reads base.obj, rig.game_engine.json, weights.game_engine.json and
// basemesh_vertex_groups.json from makehuman_dir; throws InputError naming the file and key
// on anything unexpected.
DerivedOpenHand derive_open_hand(const std::filesystem::path& makehuman_dir, const OpenHandOptions& options = {});

// The asset text (deterministic: the same derivation gives the same bytes).
std::string open_hand_asset_text(const DerivedOpenHand& hand);
void write_open_hand_asset(const std::filesystem::path& path, const DerivedOpenHand& hand);

// Reads an asset file; throws InputError naming the file, line and what was expected.
HandModelData read_open_hand_asset(const std::filesystem::path& path);
HandModel load_open_hand(const std::filesystem::path& path);

// <source>/assets/hand/open_hand_right.txt, where <source> is $HOST3R_SOURCE_DIR if set,
// else the source tree this library was built from.
std::filesystem::path default_open_hand_path();

}  // namespace host3r::datagen
