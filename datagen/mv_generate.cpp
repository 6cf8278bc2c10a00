#include "datagen/mv_generate.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

#include "core/io/json.h"
#include "core/io/config.h"
#include "core/io/exr.h"
#include "core/io/image.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "core/util/progress.h"
#include "core/util/timer.h"
#include "datagen/mv_obman.h"
#include "datagen/mv_shard.h"
#include "render/renderer.h"

namespace host3r::datagen {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

fs::path shard_path(const fs::path& dir, int64_t s) { return dir / "shards" / fmt::format("shard_{:05d}.h5", s); }
fs::path sidecar_path(const fs::path& dir, int64_t s) { return dir / "shards" / fmt::format("shard_{:05d}.json", s); }

json sidecar_json(const MvShardInfo& i) {
  return {{"shard", i.shard},           {"first_scene", i.first_scene}, {"num_scenes", i.num_scenes},
          {"num_views", i.num_views},   {"checksum", fmt::format("{:016x}", i.checksum)},
          {"bytes", i.bytes},           {"config_hash", i.config_hash}};
}

// True when the shard file verifies against its sidecar and the expected layout.
bool shard_is_complete(const fs::path& dir, int64_t s, int64_t first, int64_t n, const std::string& config_hash,
                       std::string* why) {
  const fs::path h5 = shard_path(dir, s), side = sidecar_path(dir, s);
  if (!fs::exists(h5)) return *why = "missing", false;
  if (!fs::exists(side)) return *why = "no sidecar", false;
  try {
    const json j = core::read_json_file(side);
    const MvShardInfo info = verify_mv_shard(h5);
    const std::string sum = fmt::format("{:016x}", info.checksum);
    if (j.at("checksum").get<std::string>() != sum) return *why = "checksum mismatch", false;
    if (info.config_hash != config_hash || j.at("config_hash").get<std::string>() != config_hash)
      return *why = "other config", false;
    if (info.first_scene != first || info.num_scenes != n) return *why = "other scene range", false;
  } catch (const std::exception& e) {
    *why = e.what();
    return false;
  }
  return true;
}

void export_views(const fs::path& dir, const MvScene& s) {
  const fs::path sd = dir / "exr" / fmt::format("scene_{:08d}", s.spec.index);
  core::ensure_directory(sd);
  for (size_t v = 0; v < s.views.size(); ++v) {
    const MvView& mv = s.views[v];
    const int w = mv.camera.width, h = mv.camera.height;
    const core::Pointmap pm = view_pointmap(mv);
    core::ExrImage exr(w, h);
    exr.add("depth", mv.depth);
    for (int c = 0; c < 3; ++c) {
      std::vector<float> plane(size_t(w * h));
      for (size_t p = 0; p < plane.size(); ++p) plane[p] = pm.xyz[3 * p + size_t(c)];
      exr.add(std::string(1, "XYZ"[c]), std::move(plane));
    }
    exr.add("mask", std::vector<float>(mv.mask.begin(), mv.mask.end()));
    core::write_exr(sd / fmt::format("view_{:02d}.exr", v), exr);
    core::ImageU8 rgb(w, h, 3);
    rgb.data = mv.rgb;
    core::write_image(sd / fmt::format("view_{:02d}.png", v), rgb);
  }
}

}  // namespace

void parse_shard_spec(const std::string& text, int& index, int& count, const std::string& what) {
  const size_t slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    size_t p1 = 0, p2 = 0;
    index = std::stoi(text.substr(0, slash), &p1);
    count = std::stoi(text.substr(slash + 1), &p2);
    if (p1 != slash || p2 != text.size() - slash - 1) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    core::throw_input_error("{}: expected i/n (e.g. 0/4), got '{}'", what, text);
  }
  if (count < 1 || index < 0 || index >= count)
    core::throw_input_error("{}: expected 0 <= i < n, got '{}'", what, text);
}

void write_mv_manifest(const fs::path& dir, const MvObmanOptions& options) {
  const std::string config = core::config_to_yaml(options);
  const int64_t per = options.storage.scenes_per_shard;
  const int64_t total = (options.scenes + per - 1) / per;
  json shards = json::array();
  int64_t views = 0, scenes = 0;
  for (int64_t s = 0; s < total; ++s) {
    const fs::path side = sidecar_path(dir, s);
    if (!fs::exists(side) || !fs::exists(shard_path(dir, s))) continue;
    json j = core::read_json_file(side);
    j["file"] = shard_path(dir, s).filename().string();
    views += j.at("num_views").get<int64_t>();
    scenes += j.at("num_scenes").get<int64_t>();
    shards.push_back(std::move(j));
  }
  const json m = {{"format", "host3r.mv_obman.manifest"},
                  {"version", kMvShardVersion},
                  {"generator_version", kMvGeneratorVersion},
                  {"config", config},
                  {"config_hash", fnv1a_hex(config)},
                  {"scenes", options.scenes},
                  {"scenes_per_shard", per},
                  {"shards_total", total},
                  {"shards_complete", int64_t(shards.size())},
                  {"scenes_complete", scenes},
                  {"views", views},
                  {"shards", shards}};
  core::write_file_atomic(dir / "manifest.json", m.dump(2) + "\n");
}

MvRunReport generate_mv_obman(const MvObmanOptions& options, const MvRunOptions& run) {
  core::Timer timer;
  options.check();
  if (run.shard_count < 1 || run.shard_index < 0 || run.shard_index >= run.shard_count)
    core::throw_input_error("shard {}/{}: expected 0 <= i < n", run.shard_index, run.shard_count);
  if (run.workers < 1) core::throw_input_error("workers must be >= 1, got {}", run.workers);
  const fs::path& dir = run.out;
  core::ensure_directory(dir / "shards");
  const std::string config = core::config_to_yaml(options);
  const std::string config_hash = fnv1a_hex(config);
  const fs::path config_path = dir / "config.yaml";
  if (fs::exists(config_path) && core::read_file_text(config_path) != config) {
    core::throw_input_error("{}: the folder holds a dataset generated with other options; use another --out or "
                            "remove it", config_path.string());
  }
  if (!fs::exists(config_path)) core::save_config(config_path, options);

  const int64_t per = options.storage.scenes_per_shard;
  MvRunReport report;
  report.shards_total = (options.scenes + per - 1) / per;

  struct Slot {
    int64_t shard = 0, first = 0, n = 0;
    std::vector<MvScene> scenes;
    int64_t remaining = 0;
  };
  std::vector<Slot> slots;
  for (int64_t s = run.shard_index; s < report.shards_total; s += run.shard_count) {
    ++report.shards_assigned;
    const int64_t first = s * per, n = std::min(per, options.scenes - first);
    std::string why;
    if (shard_is_complete(dir, s, first, n, config_hash, &why)) {
      ++report.shards_skipped;
      continue;
    }
    if (fs::exists(shard_path(dir, s))) HOST3R_LOG_INFO("shard {}: regenerating ({})", s, why);
    std::error_code ec;
    fs::remove(sidecar_path(dir, s), ec);
    slots.push_back(Slot{s, first, n, std::vector<MvScene>(size_t(n)), n});
  }
  std::vector<std::pair<size_t, int64_t>> items;  // (slot, scene offset)
  for (size_t k = 0; k < slots.size(); ++k)
    for (int64_t i = 0; i < slots[k].n; ++i) items.emplace_back(k, i);

  if (!items.empty()) {
    const MvSceneGenerator generator(options);
    core::Progress progress("scenes", int64_t(items.size()), core::ProgressOptions{.enabled = run.progress});
    std::atomic<size_t> next{0};
    std::atomic<bool> failed{false};
    std::mutex slot_mutex, write_mutex;
    std::exception_ptr error;
    auto worker = [&]() {
      try {
        render::Renderer renderer;
        while (!failed) {
          const size_t it = next++;
          if (it >= items.size()) break;
          const auto [k, offset] = items[it];
          Slot& slot = slots[k];
          MvScene scene = generator.generate(renderer, uint64_t(slot.first + offset));
          if (run.export_exr) export_views(dir, scene);
          bool last = false;
          {
            std::lock_guard lock(slot_mutex);
            report.scene_redraws += scene.spec.attempt;
            slot.scenes[size_t(offset)] = std::move(scene);
            last = --slot.remaining == 0;
          }
          progress.advance();
          if (last) {
            std::lock_guard lock(write_mutex);  // HDF5 is not thread-safe
            const MvShardInfo info =
                write_mv_shard(shard_path(dir, slot.shard), slot.scenes, slot.shard, slot.first, config_hash,
                               options.storage.deflate_level);
            core::write_file_atomic(sidecar_path(dir, slot.shard), sidecar_json(info).dump(2) + "\n");
            std::lock_guard lock2(slot_mutex);
            ++report.shards_written;
            report.scenes_written += info.num_scenes;
            report.views_written += info.num_views;
            report.bytes_written += info.bytes;
            slot.scenes.clear();
            slot.scenes.shrink_to_fit();
          }
        }
      } catch (...) {
        std::lock_guard lock(slot_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    };
    std::vector<std::thread> threads;
    for (int w = 0; w < run.workers; ++w) threads.emplace_back(worker);
    for (auto& t : threads) t.join();
    if (error) std::rethrow_exception(error);
    progress.finish();
  }
  write_mv_manifest(dir, options);
  report.seconds = timer.seconds();
  return report;
}

namespace {

std::string histogram(const std::string& title, const std::vector<double>& values, double lo, double hi, int bins) {
  std::vector<int64_t> count(size_t(bins), 0);
  for (double v : values) {
    const int b = std::clamp(int(std::floor((v - lo) / (hi - lo) * bins)), 0, bins - 1);
    ++count[size_t(b)];
  }
  const int64_t peak = std::max<int64_t>(1, *std::max_element(count.begin(), count.end()));
  std::string out = fmt::format("{} ({} values)\n", title, values.size());
  for (int b = 0; b < bins; ++b) {
    const double a = lo + (hi - lo) * b / bins, z = lo + (hi - lo) * (b + 1) / bins;
    out += fmt::format("  [{:7.3f}, {:7.3f}) {:8d} {}\n", a, z, count[size_t(b)],
                       std::string(size_t(40 * count[size_t(b)] / peak), '#'));
  }
  return out;
}

}  // namespace

std::string inspect_mv_obman(const fs::path& dir, int tiles, int tile_width, fs::path* contact_sheet) {
  if (!fs::is_directory(dir / "shards")) core::throw_input_error("{}: no shards/ folder (not a generator output)", dir.string());
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir / "shards"))
    if (e.path().extension() == ".h5") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<double> hand_vis, obj_vis, fov, dist;
  int64_t scenes = 0, views = 0, bad = 0, forearms = 0;
  std::map<std::string, int64_t> categories, resolutions;
  std::vector<MvView> sheet;
  std::string problems;
  for (const auto& f : files) {
    try {
      MvShardReader reader(f);
      for (int64_t i = 0; i < reader.num_scenes(); ++i) {
        const MvScene s = reader.read_scene(i, false);
        ++scenes;
        forearms += s.spec.has_forearm;
        ++categories[s.spec.category];
        ++resolutions[fmt::format("{}x{}", s.spec.resolution[0], s.spec.resolution[1])];
        for (size_t v = 0; v < s.views.size(); ++v) {
          const MvView& mv = s.views[v];
          ++views;
          hand_vis.push_back(mv.hand_visibility);
          obj_vis.push_back(mv.object_visibility);
          fov.push_back(mv.fov_deg);
          dist.push_back(mv.distance_m);
          if (int(sheet.size()) < tiles && v < 4) sheet.push_back(reader.read_view(i, int(v)));
        }
      }
    } catch (const core::InputError& e) {
      ++bad;
      problems += fmt::format("  {}\n", e.what());
    }
  }
  std::string out = fmt::format("{}: {} shard files ({} unreadable or partial), {} scenes, {} views, {} with a forearm\n",
                                dir.string(), files.size(), bad, scenes, views, forearms);
  out += problems;
  out += "categories:";
  for (const auto& [k, n] : categories) out += fmt::format(" {} {}", k.empty() ? "(none)" : k, n);
  out += "\nresolutions:";
  for (const auto& [k, n] : resolutions) out += fmt::format(" {} {}", k, n);
  out += "\n";
  out += histogram("hand visibility", hand_vis, 0, 1, 10);
  out += histogram("object visibility", obj_vis, 0, 1, 10);
  const auto [fmin, fmax] = fov.empty() ? std::pair(0.0, 1.0) : std::pair(*std::min_element(fov.begin(), fov.end()), *std::max_element(fov.begin(), fov.end()) + 1e-9);
  out += histogram("horizontal field of view (deg)", fov, fmin, fmax, 10);
  const auto [dmin, dmax] = dist.empty() ? std::pair(0.0, 1.0) : std::pair(*std::min_element(dist.begin(), dist.end()), *std::max_element(dist.begin(), dist.end()) + 1e-9);
  out += histogram("camera distance to the centroid (m)", dist, dmin, dmax, 10);

  if (!sheet.empty() && contact_sheet != nullptr) {
    const int cols = std::min<int>(8, int(sheet.size()));
    const int rows = (int(sheet.size()) + cols - 1) / cols;
    const int th = tile_width * 3 / 4;
    core::ImageU8 img(cols * tile_width, rows * th, 3, 0);
    for (size_t t = 0; t < sheet.size(); ++t) {
      const MvView& mv = sheet[t];
      const int w = mv.camera.width, h = mv.camera.height;
      const double scale = std::max(double(w) / tile_width, double(h) / th);
      const int ox = int(t % size_t(cols)) * tile_width, oy = int(t / size_t(cols)) * th;
      for (int y = 0; y < th; ++y)
        for (int x = 0; x < tile_width; ++x) {
          const int sx = int((x + 0.5) * scale), sy = int((y + 0.5) * scale);
          if (sx >= w || sy >= h) continue;
          for (int c = 0; c < 3; ++c) img.at(ox + x, oy + y, c) = mv.rgb[(size_t(sy) * w + sx) * 3 + size_t(c)];
        }
    }
    *contact_sheet = dir / "contact_sheet.png";
    core::write_image(*contact_sheet, img);
  }
  return out;
}

}  // namespace host3r::datagen
