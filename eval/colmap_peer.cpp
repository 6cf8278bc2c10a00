#include "eval/colmap_peer.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "core/util/timer.h"
#include "eval/colmap_model.h"
#include "core/io/pose_file.h"

extern char** environ;

namespace host3r::eval {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Runs argv with stdout and stderr appended to `log`; returns the exit status (-1: could not
// start, 128 + n: killed by signal n).
int run_logged(const std::vector<std::string>& argv, const fs::path& log) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
}

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

int64_t frame_number(const std::string& name) {
  const std::string stem = fs::path(name).stem().string();
  const auto first = std::find_if(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; });
  const auto last = std::find_if(first, stem.end(), [](char c) { return c < '0' || c > '9'; });
  if (first == stem.end()) core::throw_input_error("frame '{}': no frame number in its name", name);
  return core::parse_frame_id(std::string(first, last), "frame " + name);
}

}  // namespace

std::string ColmapAttempt::label() const {
  std::string s = camera_model + " " + matcher + (masks ? " masks" : " no-masks");
  if (guided) s += " guided";
  if (relaxed_mapper) s += " relaxed";
  return s;
}

std::vector<ColmapAttempt> expert_attempts(bool have_masks) {
  std::vector<ColmapAttempt> a = {
      {"SIMPLE_RADIAL", "exhaustive", true, false, false},  // COLMAP's own default camera
      {"SIMPLE_PINHOLE", "exhaustive", true, false, false},
      {"PINHOLE", "exhaustive", true, false, false},
      {"SIMPLE_PINHOLE", "exhaustive", true, true, false},
      {"SIMPLE_PINHOLE", "exhaustive", true, false, true},
      {"SIMPLE_RADIAL", "exhaustive", true, true, true},
      {"SIMPLE_PINHOLE", "sequential", true, false, true},
      {"SIMPLE_PINHOLE", "exhaustive", false, false, false},
      {"SIMPLE_PINHOLE", "exhaustive", false, true, true},
  };
  if (!have_masks) {
    std::vector<ColmapAttempt> unmasked;
    for (ColmapAttempt x : a) {
      x.masks = false;
      const bool seen = std::any_of(unmasked.begin(), unmasked.end(), [&](const ColmapAttempt& y) { return y.label() == x.label(); });
      if (!seen) unmasked.push_back(x);
    }
    a = unmasked;
  }
  return a;
}

void ColmapPeerOptions::check() const {
  auto check_matcher = [](const std::string& m) {
    if (m != "exhaustive" && m != "sequential") {
      core::throw_input_error("COLMAP peer: matcher '{}', expected exhaustive or sequential", m);
    }
  };
  check_matcher(matcher);
  for (const ColmapAttempt& a : attempts) check_matcher(a.matcher);
  if (budget_s < 0) core::throw_input_error("COLMAP peer: budget {} s < 0", budget_s);
  if (threads < 1) core::throw_input_error("COLMAP peer: threads {} < 1", threads);
  if (max_image_size < 64) core::throw_input_error("COLMAP peer: max_image_size {} < 64", max_image_size);
  if (out.empty()) core::throw_input_error("COLMAP peer: no output folder");
}

ColmapPeerResult run_colmap_peer(const ColmapPeerOptions& o) {
  o.check();
  core::Timer timer;
  core::require_exists(o.frames, "frames folder");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(o.frames)) {
    if (e.is_regular_file() && is_image(e.path())) names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  if (names.empty()) core::throw_input_error("{}: no .png/.jpg frames", o.frames.string());
  std::set<int64_t> ids;
  for (const auto& n : names) {
    if (!ids.insert(frame_number(n)).second) core::throw_input_error("{}: two frames with number {}", o.frames.string(), frame_number(n));
  }

  const fs::path work = o.out / "work", logs = o.out / "logs";
  fs::remove_all(work);
  fs::remove_all(logs);
  core::ensure_directory(work);
  core::ensure_directory(logs);
  if (o.masks) {
    // COLMAP looks the mask of image NAME up as <mask_path>/NAME.png.
    core::ensure_directory(work / "masks");
    for (const auto& n : names) {
      const fs::path m = *o.masks / n;
      if (!fs::exists(m)) core::throw_input_error("{}: missing mask for frame {} (same name expected)", m.string(), n);
      fs::copy_file(m, work / "masks" / (n + ".png"), fs::copy_options::overwrite_existing);
    }
  }

  std::string version;
  if (run_logged({o.colmap, "help"}, logs / "version.log") == -1) {
    core::throw_input_error("could not run '{}' (is COLMAP installed? scripts/deps lists it)", o.colmap);
  }
  {
    std::istringstream in(core::read_file_text(logs / "version.log"));
    while (version.empty() && std::getline(in, version)) {}
  }
  const std::string threads = std::to_string(o.threads);
  // One COLMAP step: runs it with its log in OUT/logs/<attempt>_<name>.log and records it.
  auto step = [&](json& steps, const std::string& tag, const std::string& name, std::vector<std::string> args,
                  bool may_fail) {
    args.insert(args.begin(), {o.colmap, name});
    const fs::path log = logs / (tag + "_" + name + ".log");
    core::Timer t;
    HOST3R_LOG_INFO("colmap {} ({})", name, tag);
    const int rc = run_logged(args, log);
    steps.push_back({{"step", name}, {"command", args}, {"exit_code", rc}, {"seconds", t.seconds()},
                     {"log", fs::relative(log, o.out).string()}});
    if (rc == -1) core::throw_input_error("could not run '{}' (is COLMAP installed? scripts/deps lists it)", o.colmap);
    if (rc != 0 && !may_fail) core::throw_input_error("colmap {} failed with exit code {}; see {}", name, rc, log.string());
    return rc;
  };

  std::vector<ColmapAttempt> attempts = o.attempts;
  if (attempts.empty()) attempts.push_back({o.camera_model, o.matcher, true, false, false});
  for (ColmapAttempt& a : attempts) a.masks = a.masks && o.masks.has_value();

  ColmapPeerResult result;
  result.num_frames = static_cast<int>(names.size());
  // Databases after feature extraction and after matching, shared by the attempts that agree on
  // the settings those steps depend on.
  std::map<std::string, fs::path> features_db, matches_db;
  std::optional<ColmapModel> best;
  fs::path best_dir;
  json attempt_log = json::array();
  for (size_t i = 0; i < attempts.size(); ++i) {
    const ColmapAttempt& a = attempts[i];
    if (i > 0 && o.budget_s > 0 && timer.seconds() >= o.budget_s) {
      attempt_log.push_back({{"attempt", a.label()}, {"skipped", fmt::format("budget of {} s spent", o.budget_s)}});
      continue;
    }
    if (best && static_cast<int>(best->images.size()) == result.num_frames) {
      attempt_log.push_back({{"attempt", a.label()}, {"skipped", "an earlier attempt registered every frame"}});
      continue;
    }
    core::Timer attempt_timer;
    json steps = json::array();
    const std::string tag = fmt::format("attempt_{}", i);
    const std::string fkey = a.camera_model + (a.masks ? " masks" : " no-masks");
    const std::string mkey = fkey + " " + a.matcher + (a.guided ? " guided" : "");
    if (!features_db.count(fkey)) {
      const fs::path db = work / fmt::format("features_{}.db", features_db.size());
      std::vector<std::string> fe = {"--database_path", db.string(), "--image_path", o.frames.string(),
                                     "--ImageReader.single_camera", "1", "--ImageReader.camera_model", a.camera_model,
                                     "--SiftExtraction.use_gpu", "0", "--SiftExtraction.num_threads", threads,
                                     "--SiftExtraction.max_image_size", std::to_string(o.max_image_size)};
      if (a.masks) fe.insert(fe.end(), {"--ImageReader.mask_path", (work / "masks").string()});
      step(steps, tag, "feature_extractor", fe, false);
      features_db[fkey] = db;
    }
    if (!matches_db.count(mkey)) {
      const fs::path db = work / fmt::format("matches_{}.db", matches_db.size());
      fs::copy_file(features_db[fkey], db, fs::copy_options::overwrite_existing);
      std::vector<std::string> ma = {"--database_path", db.string(), "--SiftMatching.use_gpu", "0",
                                     "--SiftMatching.num_threads", threads, "--SiftMatching.guided_matching",
                                     a.guided ? "1" : "0"};
      step(steps, tag, a.matcher + "_matcher", ma, false);
      matches_db[mkey] = db;
    }
    const fs::path adir = work / tag, sparse = adir / "sparse";
    core::ensure_directory(sparse);
    const fs::path db = adir / "database.db";
    fs::copy_file(matches_db[mkey], db, fs::copy_options::overwrite_existing);
    std::vector<std::string> mapper = {"--database_path", db.string(), "--image_path", o.frames.string(),
                                       "--output_path", sparse.string(), "--Mapper.num_threads", threads};
    if (a.relaxed_mapper) {
      mapper.insert(mapper.end(), {"--Mapper.init_min_num_inliers", "30", "--Mapper.abs_pose_min_num_inliers", "12",
                                   "--Mapper.abs_pose_min_inlier_ratio", "0.15", "--Mapper.min_num_matches", "10",
                                   "--Mapper.init_min_tri_angle", "4"});
    }
    const int mapper_rc = step(steps, tag, "mapper", mapper, true);
    fs::remove(db);

    ColmapAttemptResult ar;
    ar.attempt = a;
    std::optional<ColmapModel> attempt_best;
    fs::path attempt_dir;
    for (const auto& e : fs::directory_iterator(sparse)) {
      if (!e.is_directory() || !fs::exists(e.path() / "images.bin")) continue;
      ++ar.num_models;
      const fs::path txt = adir / ("model_txt_" + e.path().filename().string());
      core::ensure_directory(txt);
      step(steps, tag, "model_converter",
           {"--input_path", e.path().string(), "--output_path", txt.string(), "--output_type", "TXT"}, false);
      ColmapModel m = read_colmap_text_model(txt);
      if (!attempt_best || m.images.size() > attempt_best->images.size()) attempt_best = std::move(m), attempt_dir = txt;
    }
    if (attempt_best) {
      ar.num_registered = static_cast<int>(attempt_best->images.size());
      ar.num_points = static_cast<int64_t>(attempt_best->points.size());
      double sum = 0;
      for (const ColmapPoint& p : attempt_best->points) sum += p.error;
      ar.mean_reprojection_error_px = attempt_best->points.empty() ? 0.0 : sum / double(attempt_best->points.size());
    }
    ar.seconds = attempt_timer.seconds();
    // Most registered frames wins; ties go to the lower mean reprojection error.
    const bool better = attempt_best && ar.num_registered > 0 &&
                        (result.chosen < 0 || ar.num_registered > result.attempts[result.chosen].num_registered ||
                         (ar.num_registered == result.attempts[result.chosen].num_registered &&
                          ar.mean_reprojection_error_px < result.attempts[result.chosen].mean_reprojection_error_px));
    result.attempts.push_back(ar);
    attempt_log.push_back({{"attempt", a.label()},
                           {"camera_model", a.camera_model},
                           {"matcher", a.matcher},
                           {"masks", a.masks},
                           {"guided_matching", a.guided},
                           {"relaxed_mapper", a.relaxed_mapper},
                           {"mapper_exit_code", mapper_rc},
                           {"num_models", ar.num_models},
                           {"num_registered", ar.num_registered},
                           {"num_points", ar.num_points},
                           {"mean_reprojection_error_px", ar.mean_reprojection_error_px},
                           {"seconds", ar.seconds},
                           {"steps", steps}});
    HOST3R_LOG_INFO("colmap attempt {} ({}): {}/{} frames registered, {} model(s), {:.2f} px, {:.1f} s", i, a.label(),
                    ar.num_registered, result.num_frames, ar.num_models, ar.mean_reprojection_error_px, ar.seconds);
    if (better) {
      result.chosen = static_cast<int>(result.attempts.size()) - 1;
      result.num_models = ar.num_models;
      best = std::move(attempt_best);
      best_dir = attempt_dir;
    }
  }
  if (result.chosen < 0 && !result.attempts.empty()) result.num_models = result.attempts.front().num_models;

  json poses_json = {{"format", "host3r.poses"}, {"convention", "opencv"}, {"frames", json::array()}};
  json intr;
  std::set<int64_t> registered;
  if (best) {
    const ColmapPoses cp = colmap_frame_poses(*best);
    for (const auto& p : cp.poses) {
      json m = json::array();
      for (int r = 0; r < 4; ++r) m.push_back({p.world_from_cam(r, 0), p.world_from_cam(r, 1), p.world_from_cam(r, 2), p.world_from_cam(r, 3)});
      const ColmapCamera& cam = best->cameras.at(cp.camera_of.at(p.id));
      poses_json["frames"].push_back({{"id", p.id}, {"world_from_cam", m}, {"focal", cam.fx()}});
      registered.insert(p.id);
    }
    const ColmapCamera& cam = best->cameras.begin()->second;
    intr = {{"width", cam.width}, {"height", cam.height}, {"fx", cam.fx()}, {"fy", cam.fy()}, {"cx", cam.cx()},
            {"cy", cam.cy()}, {"K", {{cam.fx(), 0.0, cam.cx()}, {0.0, cam.fy(), cam.cy()}, {0.0, 0.0, 1.0}}},
            {"colmap_model", cam.model}, {"colmap_params", cam.params}};
    core::ensure_directory(o.out / "colmap");
    for (const char* f : {"cameras.txt", "images.txt", "points3D.txt"}) {
      fs::copy_file(best_dir / f, o.out / "colmap" / f, fs::copy_options::overwrite_existing);
    }
    write_points_ply(o.out / "points.ply", best->points);
  } else {
    // No reconstruction: no stale files of an earlier run in OUT.
    fs::remove_all(o.out / "colmap");
    fs::remove(o.out / "points.ply");
    fs::remove(o.out / "intrinsics.json");
  }
  for (int64_t id : ids) {
    if (!registered.count(id)) result.failed.push_back(id);
  }
  poses_json["failed"] = result.failed;
  result.num_registered = static_cast<int>(registered.size());
  core::write_file_atomic(o.out / "poses.json", poses_json.dump(2) + "\n");
  if (best) core::write_file_atomic(o.out / "intrinsics.json", intr.dump(2) + "\n");
  result.seconds = timer.seconds();

  const ColmapAttemptResult* chosen = result.chosen >= 0 ? &result.attempts[result.chosen] : nullptr;
  json report = {
      {"format", "host3r.colmap_peer"},
      {"colmap_version", version},
      {"frames", o.frames.string()},
      {"masks", o.masks ? json(o.masks->string()) : json(nullptr)},
      {"options",
       {{"colmap", o.colmap}, {"single_camera", true}, {"focal", "unknown (COLMAP's prior)"}, {"threads", o.threads},
        {"max_image_size", o.max_image_size}, {"budget_s", o.budget_s}, {"gpu", false}}},
      {"attempts", attempt_log},
      {"chosen", chosen ? json(chosen->attempt.label()) : json(nullptr)},
      {"chosen_rule", "most registered frames, then the lowest mean reprojection error"},
      {"num_frames", result.num_frames},
      {"num_models", result.num_models},
      {"num_registered", result.num_registered},
      {"num_points", best ? static_cast<int64_t>(best->points.size()) : 0},
      {"mean_reprojection_error_px", chosen ? json(chosen->mean_reprojection_error_px) : json(nullptr)},
      {"failed", result.failed},
      {"dense", "not run: COLMAP's patch_match_stereo needs CUDA and Debian's colmap 3.8 is built without it; "
                "no mesh is produced (the sparse points are in points.ply)"},
      {"seconds", result.seconds}};
  core::write_file_atomic(o.out / "colmap_peer.json", report.dump(2) + "\n");
  fs::remove_all(work / "masks");
  return result;
}

}  // namespace host3r::eval
