#pragma once
// Grasp synthesis for a hand model and an object (GraspIt-style approach-and-close, with an
// exact signed-distance query instead of a physics engine).
//
// One attempt:
//  1. Pre-shape from the synergy space: slight flexion, random spread, thumb opposition.
//  2. Approach direction n (uniform on the sphere), hand roll about n (with probability
//     `wrap_probability` the fingers are laid across the object's longest box axis, so that
//     they wrap around it), aim point = box centre + jitter across n. The palm normal is
//     aligned with n, the palm centre starts on the aim line outside the object.
//  3. Approach: sphere tracing along n (steps shorter than the smallest hand-vertex distance,
//     so no vertex crosses the surface) until the hand is within `approach_gap`.
//  4. Close: every finger's three flexion angles grow at fixed velocity ratios; a step that
//     would push a vertex deeper than `stop_penetration` is bisected to the last safe angle,
//     and the touching link's joint and the proximal ones stop (distal joints keep closing),
//     until all joints stop or reach their limits. Self-collision between fingers is ignored.
//  5. Evaluate exactly (unbounded queries): max penetration of the hand vertices, contacts
//     (vertices closer than `contact_distance`) per finger and on the palm, and a stability
//     proxy: normal spread = 1 - |sum of the contact groups' mean outward normals| / groups,
//     0 when all contacts push the same way, 1 when they cancel (force-closure-like).
//     score = 0.5 fingers/5 + 0.15 palm + 0.35 spread - 0.25 max(0, penetration) / max_penetration.
//  Valid: max penetration <= max_penetration and >= min_fingers fingers in contact.
// synthesize_grasp runs attempts until one is valid (or max_attempts) and returns the best.
// Deterministic: attempt k of grasp (seed, index) draws from core::Rng(seed, index).substream(k).
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/util/rng.h"
#include "datagen/hand_model.h"
#include "datagen/mesh_sdf.h"

namespace host3r::datagen {

struct GraspOptions {
  double contact_distance = 0.003;   // m: a hand vertex this close to the surface touches it
  double max_penetration = 0.002;    // m: acceptance bound on the deepest hand vertex
  double stop_penetration = 0.001;   // m: closing stops a joint before a vertex goes deeper
  double approach_gap = 0.002;       // m
  double flex_step = 0.05;           // rad per closing step (at velocity 1)
  int bisection_steps = 5;
  int min_fingers = 3;
  int max_attempts = 16;
  double wrap_probability = 0.75;
  // Hand shape of every forward pass (HandModel::forward; empty = neutral). The pre-shape's
  // palm placement and the joint frames stay the neutral model's (hand_model.h).
  Eigen::VectorXd shape;
};

struct Grasp {
  HandPose pose = HandPose::Zero();  // MANO-style 48 numbers; pose[0..2] = 0 (rotation is in object_from_hand)
  Eigen::VectorXd shape;             // the shape it was synthesised with (GraspOptions::shape)
  Eigen::Matrix4d object_from_hand = Eigen::Matrix4d::Identity();  // hand frame (model output) -> object frame
  double score = 0.0;
  double max_penetration = 0.0;  // m, >= 0 when some vertex is inside
  int fingers_in_contact = 0;
  std::array<bool, kNumFingers> finger_contact{};  // Finger order
  bool palm_contact = false;
  double normal_spread = 0.0;
  int attempts = 0;   // attempts used
  bool valid = false;
  bool reached = false;  // the approach touched the object
};

// One attempt with the given generator (steps 1-5 above).
Grasp grasp_attempt(const HandModel& hand, const MeshSdf& object, core::Rng& rng, const GraspOptions& options = {});

// Outcome counts over attempts (for tuning and reports).
struct GraspAttemptStats {
  int attempts = 0;
  int missed = 0;        // the approach never reached the object
  int penetrating = 0;   // max penetration above the bound
  std::array<int, kNumFingers + 1> fingers{};  // attempts by number of fingers in contact
  int valid = 0;
};

Grasp synthesize_grasp(const HandModel& hand, const MeshSdf& object, uint64_t seed, uint64_t index,
                       const GraspOptions& options = {}, GraspAttemptStats* stats = nullptr);

// Hand vertices of a grasp (its pose and shape) in the object frame.
std::vector<Eigen::Vector3d> grasp_vertices(const HandModel& hand, const Grasp& grasp);

}  // namespace host3r::datagen
