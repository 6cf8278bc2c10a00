#include "train/checkpoint.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "core/io/json.h"
#include "core/io/config.h"
#include "core/io/safetensors.h"
#include "core/util/check.h"
#include "core/util/log.h"
#include "core/io/zip.h"
#include "nn/model/weight_io.h"
#include "train/optimizer.h"

namespace host3r::train {

namespace fs = std::filesystem;

void save_model_file(const nn::PointmapNet& net, const fs::path& path, int64_t step) {
  core::SafetensorsWriter w;
  for (const auto& spec : net.table()) {
    const nn::Tensor& p = net.param(spec.name);
    HOST3R_CHECK(p.is_contiguous());
    w.add_view(spec.name, core::DType::kF32, spec.shape.to_vector(),
               std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(p.data()), size_t(p.numel()) * 4));
  }
  w.set_metadata(nn::kModelConfigMetadataKey, core::config_to_yaml(net.config()));
  w.set_metadata("host3r.step", std::to_string(step));
  w.write(path);
}

nn::PointmapNetConfig model_config_from_file(const fs::path& path) {
  if (auto config = nn::read_model_config_metadata(path)) return *config;
  core::throw_input_error("{}: no metadata '{}' (pass the model config explicitly)", path.string(),
                          nn::kModelConfigMetadataKey);
}

std::string trainer_state_to_json(const TrainerState& s) {
  const nlohmann::json j = {{"format", "host3r.trainer_state"},
                            {"version", kTrainerStateVersion},
                            {"step", s.step},
                            {"skipped_steps", s.skipped_steps},
                            {"bad_in_row", s.bad_in_row},
                            {"pairs_seen", s.pairs_seen},
                            {"elapsed_s", s.elapsed_s},
                            {"best_val_loss", s.best_val_loss},
                            {"best_step", s.best_step},
                            {"seed", s.seed},
                            {"world_size", s.world_size},
                            {"threads", s.threads},
                            {"train_config", s.train_config_yaml},
                            {"model_config", s.model_config_yaml}};
  nlohmann::json out = j;
  if (!s.files.empty()) {
    nlohmann::json files = nlohmann::json::object();
    for (const auto& [name, d] : s.files) files[name] = {{"bytes", d.bytes}, {"crc32", fmt::format("{:08x}", d.crc32)}};
    out["files"] = files;
  }
  return out.dump(2) + "\n";
}

TrainerState trainer_state_from_json(const std::string& text, const std::string& source) {
  const nlohmann::json j = core::parse_json(text, source);
  if (!j.is_object() || j.value("format", "") != "host3r.trainer_state")
    core::throw_input_error("{}: not a trainer state (expected \"format\": \"host3r.trainer_state\")", source);
  TrainerState s;
  try {
    const int version = j.at("version").get<int>();
    if (version != kTrainerStateVersion)
      core::throw_input_error("{}: trainer state version {}, expected {}", source, version, kTrainerStateVersion);
    s.step = j.at("step").get<int64_t>();
    s.skipped_steps = j.at("skipped_steps").get<int64_t>();
    s.bad_in_row = j.at("bad_in_row").get<int>();
    s.pairs_seen = j.at("pairs_seen").get<int64_t>();
    s.elapsed_s = j.at("elapsed_s").get<double>();
    s.best_val_loss = j.at("best_val_loss").get<double>();
    s.best_step = j.at("best_step").get<int64_t>();
    s.seed = j.at("seed").get<uint64_t>();
    s.world_size = j.at("world_size").get<int>();
    s.threads = j.at("threads").get<int>();
    s.train_config_yaml = j.at("train_config").get<std::string>();
    s.model_config_yaml = j.at("model_config").get<std::string>();
    if (j.contains("files")) {
      for (const auto& [name, d] : j.at("files").items()) {
        if (name.empty() || name.find('/') != std::string::npos || name.find("..") != std::string::npos)
          core::throw_input_error("{}: 'files' names '{}', expected a file name of the checkpoint folder", source, name);
        const std::string hex = d.at("crc32").get<std::string>();
        char* end = nullptr;
        const unsigned long v = std::strtoul(hex.c_str(), &end, 16);
        if (hex.empty() || hex.size() > 8 || !end || *end != '\0')
          core::throw_input_error("{}: files.{}.crc32 is '{}', expected 8 hex digits", source, name, hex);
        s.files[name] = {d.at("bytes").get<uint64_t>(), static_cast<uint32_t>(v)};
      }
    }
  } catch (const core::InputError&) {
    throw;
  } catch (const std::exception& e) {
    core::throw_input_error("{}: bad trainer state: {}", source, e.what());
  }
  if (s.step < 0) core::throw_input_error("{}: key 'step' is {}, expected >= 0", source, s.step);
  return s;
}

namespace {

std::string checkpoint_name(int64_t step) { return fmt::format("step_{:08d}", step); }

TrainerState::FileDigest digest_of(const fs::path& file) {
  const std::string bytes = core::read_file_text(file);
  return {bytes.size(), core::crc32_of(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes.data()),
                                                                bytes.size()))};
}

}  // namespace

fs::path save_checkpoint(const fs::path& run_dir, const nn::PointmapNet& net, const TrainOptimizer& optimizer,
                         const TrainerState& state, int keep_last) {
  const fs::path root = run_dir / "checkpoints";
  core::ensure_directory(root);
  const std::string name = checkpoint_name(state.step);
  const fs::path final_dir = root / name;
  const fs::path tmp = root / fmt::format(".{}.tmp.{}", name, ::getpid());
  // Temp folders of earlier, killed invocations (".step_N.tmp.PID"): never complete, never read.
  for (const auto& e : fs::directory_iterator(root)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && n.rfind(".step_", 0) == 0 && n.find(".tmp.") != std::string::npos) fs::remove_all(e.path());
  }
  core::ensure_directory(tmp);
  save_model_file(net, tmp / "model.safetensors", state.step);
  optimizer.save(tmp / "optimizer.safetensors");
  TrainerState with_files = state;
  with_files.files.clear();
  for (const char* f : {"model.safetensors", "optimizer.safetensors"}) with_files.files[f] = digest_of(tmp / f);
  core::write_file_atomic(tmp / "trainer_state.json", trainer_state_to_json(with_files));
  if (fs::exists(final_dir)) {
    // Same step written again (e.g. a final checkpoint right after a periodic one).
    const fs::path old = root / fmt::format(".{}.old.{}", name, ::getpid());
    fs::remove_all(old);
    fs::rename(final_dir, old);
    fs::rename(tmp, final_dir);
    fs::remove_all(old);
  } else {
    fs::rename(tmp, final_dir);
  }
  const nlohmann::json latest = {{"checkpoint", name}, {"step", state.step}};
  core::write_file_atomic(root / "latest.json", latest.dump() + "\n");
  std::vector<fs::path> steps;
  for (const auto& e : fs::directory_iterator(root)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && n.rfind("step_", 0) == 0) steps.push_back(e.path());
  }
  std::sort(steps.begin(), steps.end());
  for (size_t i = 0; i + size_t(std::max(keep_last, 1)) < steps.size(); ++i)
    if (steps[i] != final_dir) fs::remove_all(steps[i]);
  return final_dir;
}

fs::path latest_checkpoint(const fs::path& run_dir) {
  const fs::path file = run_dir / "checkpoints" / "latest.json";
  if (!fs::exists(file)) core::throw_input_error("{}: no checkpoint to resume from (file missing)", file.string());
  const nlohmann::json j = core::read_json_file(file);
  if (!j.is_object() || !j.contains("checkpoint") || !j["checkpoint"].is_string())
    core::throw_input_error("{}: expected {{\"checkpoint\": \"step_N\", ...}}", file.string());
  // Only a checkpoint folder of this run: "step_" and digits, nothing that leaves checkpoints/.
  const std::string name = j["checkpoint"].get<std::string>();
  const bool step_name = name.size() > 5 && name.size() <= 5 + 19 && name.starts_with("step_") &&
                         std::all_of(name.begin() + 5, name.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!step_name)
    core::throw_input_error("{}: names '{}', expected a checkpoint folder of this run (step_ and digits)", file.string(),
                            name);
  const fs::path dir = run_dir / "checkpoints" / name;
  if (!fs::is_directory(dir)) {
    // A run killed between the two renames of a rewritten checkpoint (save_checkpoint) left the
    // complete previous version as .NAME.old.PID: put it back.
    for (const auto& e : fs::directory_iterator(run_dir / "checkpoints")) {
      const std::string n = e.path().filename().string();
      if (e.is_directory() && n.rfind("." + name + ".old.", 0) == 0 && fs::exists(e.path() / "trainer_state.json")) {
        HOST3R_LOG_WARN("train: {} was missing; restoring it from {} (a run was killed while rewriting it)",
                        dir.string(), e.path().string());
        fs::rename(e.path(), dir);
        return dir;
      }
    }
    core::throw_input_error("{}: names '{}', which does not exist", file.string(), dir.string());
  }
  return dir;
}

RunLock::RunLock(const fs::path& run_dir) {
  const fs::path path = run_dir / ".lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) core::throw_input_error("{}: cannot open the run's lock file ({})", path.string(), std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char holder[32] = {};
    const ssize_t n = ::pread(fd_, holder, sizeof(holder) - 1, 0);
    ::close(fd_);
    fd_ = -1;
    core::throw_input_error("{}: another host3r train (pid {}) is writing this run folder; wait for it or choose "
                            "another --out",
                            run_dir.string(), n > 0 ? std::string(holder, size_t(n)) : std::string("unknown"));
  }
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != ssize_t(pid.size()))
    HOST3R_LOG_WARN("train: cannot record the pid in {}", path.string());
}

RunLock::~RunLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the flock
}

int remove_stale_temp_files(const fs::path& run_dir) {
  const std::string mine = ".tmp." + std::to_string(::getpid()) + ".";
  int removed = 0;
  for (const fs::path& dir : {run_dir, run_dir / "checkpoints"}) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (e.is_regular_file() && n.find(".tmp.") != std::string::npos && n.find(mine) == std::string::npos) {
        fs::remove(e.path(), ec);
        if (!ec) ++removed;
      }
    }
  }
  return removed;
}

TrainerState read_trainer_state(const fs::path& dir) {
  const fs::path file = dir / "trainer_state.json";
  return trainer_state_from_json(core::read_file_text(file), file.string());
}

void load_checkpoint(const fs::path& dir, nn::PointmapNet& net, TrainOptimizer& optimizer, const TrainerState& state) {
  for (const auto& [name, want] : state.files) {
    const fs::path file = dir / name;
    if (!fs::exists(file))
      core::throw_input_error("{}: missing (trainer_state.json lists it with {} bytes)", file.string(), want.bytes);
    const TrainerState::FileDigest got = digest_of(file);
    if (got.bytes != want.bytes || got.crc32 != want.crc32)
      core::throw_input_error("{}: {} bytes, CRC-32 {:08x}; trainer_state.json recorded {} bytes, {:08x} when the "
                              "checkpoint was written: the file was changed or damaged since (restore it, or resume from "
                              "another checkpoint by editing checkpoints/latest.json)",
                              file.string(), got.bytes, got.crc32, want.bytes, want.crc32);
  }
  nn::load_safetensors(net, dir / "model.safetensors");
  optimizer.load(dir / "optimizer.safetensors", state.step - state.skipped_steps);
}

}  // namespace host3r::train
