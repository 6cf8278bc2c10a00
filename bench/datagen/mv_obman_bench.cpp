// End-to-end Multi-View ObMan throughput: scene sampling (object, grasp synthesis, cameras),
// visibility passes, rendering, HDF5 compression and writing, per resolution.
//
//   bench_mv_obman [--scenes N] [--views V] [--workers K] [--repeats R] [--config FILE]
//                  [--out DIR] [--res WxH ...] [--keep]
//
// Each repeat generates N scenes x V views into a fresh folder with generate_mv_obman (the
// same code path as `host3r datagen generate`) and times the whole run. Prints, per
// resolution, median / min / max views/s over the repeats, the share of the time spent in
// scene sampling alone (measured separately, single-threaded) and the disk size per 1k views.
// --keep leaves the last run's folder and writes its inspection and contact sheet.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/config.h"
#include "core/util/timer.h"
#include "core/util/stats.h"
#include "datagen/mv_generate.h"
#include "datagen/mv_obman.h"

namespace {

using namespace host3r;
namespace fs = std::filesystem;

}  // namespace

int main(int argc, char** argv) {
  int scenes = 8, views = 16, workers = 2, repeats = 3;
  bool keep = false;
  std::string config, out = (fs::temp_directory_path() / "host3r_bench_mv").string();
  std::vector<std::array<int, 2>> sizes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        fmt::print(stderr, "{} needs a value\n", a);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scenes") scenes = std::stoi(next());
    else if (a == "--views") views = std::stoi(next());
    else if (a == "--workers") workers = std::stoi(next());
    else if (a == "--repeats") repeats = std::stoi(next());
    else if (a == "--config") config = next();
    else if (a == "--out") out = next();
    else if (a == "--keep") keep = true;
    else if (a == "--res") {
      const std::string r = next();
      const size_t x = r.find('x');
      sizes.push_back({std::stoi(r.substr(0, x)), std::stoi(r.substr(x + 1))});
    } else {
      fmt::print(stderr, "unknown argument {}\n", a);
      return 2;
    }
  }
  if (sizes.empty()) sizes = {{224, 224}, {512, 384}};
  datagen::MvObmanOptions base = config.empty() ? datagen::MvObmanOptions{} : core::load_config<datagen::MvObmanOptions>(config);
  base.scenes = scenes;
  base.cameras.views_per_scene = views;
  base.storage.scenes_per_shard = std::max(1, scenes / 4);
  fmt::print("bench_mv_obman: {} scenes x {} views, {} workers, {} repeats, deflate {}\n", scenes, views, workers,
             repeats, base.storage.deflate_level);
  fmt::print("{:>9} {:>10} {:>10} {:>10} {:>14} {:>16}\n", "size", "median v/s", "min v/s", "max v/s",
             "sampling s/scn", "MB per 1k views");
  for (const auto& s : sizes) {
    datagen::MvObmanOptions o = base;
    o.intrinsics.resolutions = {s};
    std::vector<double> rates;
    double mb_per_1k = 0;
    for (int r = 0; r < repeats; ++r) {
      fs::remove_all(out);
      datagen::MvRunOptions run{.out = out, .workers = workers, .progress = false};
      const datagen::MvRunReport rep = datagen::generate_mv_obman(o, run);
      rates.push_back(rep.views_written / rep.seconds);
      mb_per_1k = rep.bytes_written / 1e6 / rep.views_written * 1000.0;
    }
    // Scene sampling alone (objects, distance structure, grasp synthesis), one thread.
    const datagen::MvSceneGenerator gen(o);
    core::Timer t;
    for (int i = 0; i < scenes; ++i) gen.sample_spec(uint64_t(i), 0);
    const double sampling = t.seconds() / scenes;
    fmt::print("{:>9} {:>10.1f} {:>10.1f} {:>10.1f} {:>14.3f} {:>16.1f}\n", fmt::format("{}x{}", s[0], s[1]),
               core::upper_median(rates), *std::min_element(rates.begin(), rates.end()),
               *std::max_element(rates.begin(), rates.end()), sampling, mb_per_1k);
  }
  if (keep) {
    fs::path sheet;
    fmt::print("{}", datagen::inspect_mv_obman(out, 32, 160, &sheet));
    fmt::print("contact sheet: {}\n", sheet.string());
  } else {
    fs::remove_all(out);
  }
  return 0;
}
