#pragma once
// A batch of grasps on procedural objects: item i is object category i mod 10 drawn from
// core::Rng(seed, i), grasped with synthesize_grasp(hand, object, seed, i), so any item can
// be regenerated alone and results do not depend on how a batch is split.
#include <string>
#include <vector>

#include "datagen/grasp.h"
#include "datagen/objects.h"

namespace host3r::datagen {

struct GraspSetOptions {
  int count = 20;
  uint64_t seed = 1;
  uint64_t first_index = 0;
  GraspOptions grasp;
  ObjectOptions object;
};

struct GraspRecord {
  uint64_t index = 0;
  ObjectCategory category = ObjectCategory::kBottle;
  Grasp grasp;
};

struct GraspSetStats {
  int grasps = 0;
  int valid = 0;                  // max penetration <= bound and >= min_fingers in contact
  int valid_first_attempt = 0;    // valid with one attempt: the single-attempt success rate
  int attempts = 0;
  GraspAttemptStats attempt_stats;
  double grasp_seconds = 0.0;     // synthesis only (objects and distance structures excluded)
  double object_seconds = 0.0;    // object generation + MeshSdf build
  double grasps_per_second() const { return grasp_seconds > 0 ? grasps / grasp_seconds : 0.0; }
};

// The object of item i (category and generator as described above).
core::TriangleMesh grasp_set_object(const GraspSetOptions& options, uint64_t index);

std::vector<GraspRecord> sample_grasp_set(const HandModel& hand, const GraspSetOptions& options,
                                          GraspSetStats* stats = nullptr);

// JSON text: {"options": {...}, "stats": {...}, "grasps": [{"index", "category", "pose" (48),
// "object_from_hand" (16, row-major), "score", "max_penetration_m", "fingers_in_contact",
// "finger_contact" (Finger order), "palm_contact", "normal_spread", "attempts", "valid"}]}.
std::string grasp_set_json(const std::string& hand_name, const GraspSetOptions& options,
                           const std::vector<GraspRecord>& records, const GraspSetStats& stats);

}  // namespace host3r::datagen
