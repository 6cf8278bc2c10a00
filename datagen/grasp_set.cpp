#include "datagen/grasp_set.h"

#include <nlohmann/json.hpp>

#include "core/util/progress.h"
#include "core/util/timer.h"

namespace host3r::datagen {

core::TriangleMesh grasp_set_object(const GraspSetOptions& options, uint64_t index) {
  core::Rng rng(options.seed, index);
  const auto category = static_cast<ObjectCategory>(index % kNumObjectCategories);
  return make_object(category, rng, options.object);
}

std::vector<GraspRecord> sample_grasp_set(const HandModel& hand, const GraspSetOptions& options,
                                          GraspSetStats* stats) {
  std::vector<GraspRecord> records;
  GraspSetStats s;
  core::Progress progress("grasps", options.count);
  for (int i = 0; i < options.count; ++i) {
    const uint64_t index = options.first_index + static_cast<uint64_t>(i);
    core::Timer object_timer;
    const MeshSdf sdf(grasp_set_object(options, index));
    s.object_seconds += object_timer.seconds();
    core::Timer grasp_timer;
    GraspRecord r;
    r.index = index;
    r.category = static_cast<ObjectCategory>(index % kNumObjectCategories);
    r.grasp = synthesize_grasp(hand, sdf, options.seed, index, options.grasp, &s.attempt_stats);
    s.grasp_seconds += grasp_timer.seconds();
    ++s.grasps;
    s.valid += r.grasp.valid;
    s.valid_first_attempt += r.grasp.valid && r.grasp.attempts == 1;
    s.attempts += r.grasp.attempts;
    records.push_back(r);
    progress.advance();
  }
  progress.finish();
  if (stats) *stats = s;
  return records;
}

std::string grasp_set_json(const std::string& hand_name, const GraspSetOptions& o,
                           const std::vector<GraspRecord>& records, const GraspSetStats& s) {
  nlohmann::ordered_json j;
  j["options"] = {{"hand", hand_name},
                  {"count", o.count},
                  {"seed", o.seed},
                  {"first_index", o.first_index},
                  {"contact_distance_m", o.grasp.contact_distance},
                  {"max_penetration_m", o.grasp.max_penetration},
                  {"stop_penetration_m", o.grasp.stop_penetration},
                  {"approach_gap_m", o.grasp.approach_gap},
                  {"flex_step_rad", o.grasp.flex_step},
                  {"bisection_steps", o.grasp.bisection_steps},
                  {"min_fingers", o.grasp.min_fingers},
                  {"max_attempts", o.grasp.max_attempts},
                  {"wrap_probability", o.grasp.wrap_probability},
                  {"object_min_size_m", o.object.min_size},
                  {"object_max_size_m", o.object.max_size}};
  j["stats"] = {{"grasps", s.grasps},
                {"valid", s.valid},
                {"success_rate", s.grasps > 0 ? double(s.valid) / s.grasps : 0.0},
                {"first_attempt_success_rate", s.grasps > 0 ? double(s.valid_first_attempt) / s.grasps : 0.0},
                {"attempts", s.attempts},
                {"attempts_valid", s.attempt_stats.valid},
                {"attempts_missed", s.attempt_stats.missed},
                {"attempts_penetrating", s.attempt_stats.penetrating},
                {"attempts_by_fingers_in_contact", s.attempt_stats.fingers},
                {"grasp_seconds", s.grasp_seconds},
                {"object_seconds", s.object_seconds},
                {"grasps_per_second", s.grasps_per_second()}};
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& r : records) {
    const Grasp& g = r.grasp;
    std::vector<double> pose(g.pose.data(), g.pose.data() + kHandPoseSize);
    std::vector<double> m;
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 4; ++col) m.push_back(g.object_from_hand(row, col));
    list.push_back({{"index", r.index},
                    {"category", std::string(category_name(r.category))},
                    {"pose", pose},
                    {"object_from_hand", m},
                    {"score", g.score},
                    {"max_penetration_m", g.max_penetration},
                    {"fingers_in_contact", g.fingers_in_contact},
                    {"finger_contact", std::vector<bool>(g.finger_contact.begin(), g.finger_contact.end())},
                    {"palm_contact", g.palm_contact},
                    {"normal_spread", g.normal_spread},
                    {"attempts", g.attempts},
                    {"valid", g.valid}});
  }
  j["grasps"] = list;
  return j.dump(1) + "\n";
}

}  // namespace host3r::datagen
