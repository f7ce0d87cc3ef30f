// designer bench geometry: time and peak memory of building and exporting a feed zone
// (all solids, STEP + STL at 7 mm, all mesh checks): the default study and the largest
// feed zone of the paper's series (D_Z,max 65 mm at phi_Z 5 deg, the longest cone).

#include <fmt/format.h>
#include <sys/resource.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <numbers>
#include <thread>

#include "Commands.hpp"
#include "designer/geometry/FeedZoneExport.hpp"

namespace designer::cli {
namespace {

namespace fs = std::filesystem;

struct BenchArgs {
  int repeat = 3;
};

struct Sample {
  double wall_s;
  long peak_kib;  // parent + all workers (they run at the same time: an upper bound)
  size_t triangles;
};

Sample run_once(const params::FeedZoneSpec& spec, const fs::path& dir) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto start = std::chrono::steady_clock::now();
  const auto result = geometry::export_feed_zone(spec, geometry::ExportOptions{}, dir);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rusage self{};
  getrusage(RUSAGE_SELF, &self);
  long peak = self.ru_maxrss;
  for (const auto& w : result.workers) peak += w.max_rss_kib;
  size_t triangles = 0;
  for (const auto& m : result.meshes) triangles += m.triangles;
  return {wall, peak, triangles};
}

}  // namespace

Runner add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* bench = app.add_subcommand("bench", "benchmarks that print speed and memory figures");
  bench->require_subcommand(1);
  auto* geometry_bench = bench->add_subcommand(
      "geometry",
      "build and export the default feed zone (STEP + STL at 7 mm + all checks) and the largest one; "
      "target for the default: <= 3 s and <= 500 MB");
  geometry_bench->add_option("--repeat", args->repeat, "runs per feed zone (the median is reported)")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
  return [args] {
    const fs::path dir = fs::temp_directory_path() / fmt::format("designer-bench-{}", ::getpid());
    fmt::print("designer bench geometry: default feed zone, STEP + STL (7 mm) + checks, {} run(s) each, {} cores\n",
               args->repeat, std::thread::hardware_concurrency());
    fmt::print("{:<22} {:>9} {:>7} {:>7} {:>14} {:>10}  {}\n", "feed zone", "median s", "min s", "max s",
               "peak MB (sum)", "triangles", "target");
    for (const bool largest : {false, true}) {
      params::FeedZoneSpec spec;
      if (largest) {
        spec.barrel.d_z_max = 65e-3;
        spec.barrel.phi_z = 5.0 * std::numbers::pi / 180.0;
      }
      std::vector<Sample> samples;
      for (int i = 0; i < args->repeat; ++i) samples.push_back(run_once(spec, dir));
      std::sort(samples.begin(), samples.end(), [](auto& a, auto& b) { return a.wall_s < b.wall_s; });
      long peak = 0;
      for (const auto& s : samples) peak = std::max(peak, s.peak_kib);
      const double median = samples[samples.size() / 2].wall_s;
      const std::string target = largest ? "(no target)"
                                         : fmt::format("{} <= 3 s, {} <= 500 MB", median <= 3.0 ? "met" : "MISSED",
                                                       double(peak) / 1024.0 <= 500 ? "met" : "MISSED");
      fmt::print("{:<22} {:>9.2f} {:>7.2f} {:>7.2f} {:>14.0f} {:>10}  {}\n",
                 largest ? "D_Z,max 65, phi_Z 5" : "default (50 mm, 10 deg)", median, samples.front().wall_s,
                 samples.back().wall_s, double(peak) / 1024.0, samples.front().triangles, target);
    }
    fs::remove_all(dir);
    return 0;
  };
}

}  // namespace designer::cli
