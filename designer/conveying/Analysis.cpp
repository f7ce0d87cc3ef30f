#include "designer/conveying/Analysis.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "designer/conveying/ConveyingCase.hpp"
#include "designer/conveying/Section.hpp"
#include "designer/core/Text.hpp"

namespace designer::conveying {

using namespace detail;

namespace {

namespace fs = std::filesystem;
using core::format_number;

// Batches of m_rev's interval at most (each at least one revolution), and of the outlet's
// interval over the same window beside it.
constexpr int kMaxBatches = 10;

// The series the template writes: time, cumulative outflow (mass and count), particles in
// the domain, particles removed from inside the screw and particles lost through the walls
// (both cumulative; runs from before these columns read as none). A partly written last
// line (the engine is still writing) is ignored.
struct Series {
  std::vector<double> time, out, out_n, inside_n, screw_n, lost_n;
  /// kg through the section's mean cross-section in each sample (the section flux); empty
  /// for runs recorded before it was (2026-12-21), whose m_rev comes from the outlet.
  std::vector<double> section;
};

Series read_series(const fs::path& path) {
  Series s;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (!detail::is_sample_line(line)) continue;  // title
    std::istringstream row(line);
    double t = 0, out = 0, out_n = 0, inside = 0, inside_n = 0, screw_n = 0, lost_n = 0;
    if (!(row >> t >> out >> out_n >> inside >> inside_n)) break;
    if (!(row >> screw_n >> lost_n)) screw_n = lost_n = 0;
    if (double section = 0; row >> section) s.section.push_back(section);
    s.time.push_back(t);
    s.out.push_back(out);
    s.out_n.push_back(out_n);
    s.inside_n.push_back(inside_n);
    s.screw_n.push_back(screw_n);
    s.lost_n.push_back(lost_n);
  }
  if (s.section.size() != s.time.size()) s.section.clear();  // all samples carry it, or none counts
  return s;
}

// The series as the stop rule saw it (all of it when the run ended at its limit).
Series decided_series(const fs::path& folder) {
  Series s = read_series(folder / kSeries);
  std::ifstream in(folder / kStopRecord);
  size_t samples = 0;
  if (in >> samples && samples > 0 && samples < s.time.size()) {
    s.time.resize(samples);
    s.out.resize(samples);
    s.out_n.resize(samples);
    s.inside_n.resize(samples);
    s.screw_n.resize(samples);
    s.lost_n.resize(samples);
    if (!s.section.empty()) s.section.resize(samples);
  }
  return s;
}

// The spin-up's record (spinup.txt, one line: steps, particles before and after it, kg out
// meanwhile); none for a run without one, or still in it.
struct Spinup {
  double steps = 0, particles_before = 0, particles_after = 0, out = 0;
};

Spinup read_spinup(const fs::path& folder) {
  Spinup s;
  std::ifstream in(folder / "spinup.txt");
  if (!(in >> s.steps >> s.particles_before >> s.particles_after >> s.out)) return {};
  return s;
}

// The outlet's mass per sample interval, expressed per revolution (kg/rev), from the
// cumulative outflow.
std::vector<double> outlet_rates(const Series& s, const Request& r) {
  if (s.time.empty()) return {};
  std::vector<double> time{0.0}, out{0.0};
  time.insert(time.end(), s.time.begin(), s.time.end());
  out.insert(out.end(), s.out.begin(), s.out.end());
  const int n = r.settings.samples_per_revolution;
  auto x = metrics::increments_per_period(time, out, revolution_period(r.rpm) / n);
  for (double& v : x) v *= n;
  return x;
}

// The rates m_rev is estimated from: the section flux per sample, per revolution (kg/rev);
// the outlet's for runs recorded without the flux.
std::vector<double> sample_rates(const Series& s, const Request& r) {
  if (s.section.empty()) return outlet_rates(s, r);
  std::vector<double> x = s.section;
  for (double& v : x) v *= r.settings.samples_per_revolution;
  return x;
}

// Where the outflow has come up: the first sample at half the typical rate of the series'
// second half (a few stray particles before the channel is full do not count). The filling
// before it is no candidate for the steady window, and MSER-5 then only has to find the
// end of the ramp.
size_t flow_start(const std::vector<double>& x) {
  if (x.empty()) return 0;
  std::vector<double> late(x.begin() + static_cast<long>(x.size() / 2), x.end());
  std::nth_element(late.begin(), late.begin() + static_cast<long>(late.size() / 2), late.end());
  const double typical = late[late.size() / 2];
  if (typical <= 0) return x.size();
  const auto it = std::find_if(x.begin(), x.end(), [&](double v) { return v >= 0.5 * typical; });
  return static_cast<size_t>(it - x.begin());
}

metrics::SteadyEstimate steady_part(const std::vector<double>& x, const Request& r) {
  const size_t from = flow_start(x);
  if (from >= x.size()) {
    metrics::SteadyEstimate e;
    e.reason = "no flow";
    return e;
  }
  auto e = metrics::estimate_steady(std::vector<double>(x.begin() + static_cast<long>(from), x.end()), kMaxBatches,
                                    r.settings.samples_per_revolution);
  e.start += from;
  return e;
}

// Leaks this far beyond the tolerance, summed from the start of the time axis, stop a run
// after its first revolution: no steady window would bring them under the tolerance, and
// the run would only spend its hours on a number it may not report (superquadric platelets
// at `fast`: docs/lab/2026-12-18-superquadrics-fast.md).
constexpr double kRunawayLeakFactor = 10;

// Why a run leaks beyond rescue, or empty.
std::string runaway_leak(const Series& s, const Request& r) {
  if (s.time.empty() || !std::isfinite(r.settings.max_leak_share)) return "";
  const double revolutions = s.time.back() / revolution_period(r.rpm);
  const double lost = s.lost_n.back(), screw = s.screw_n.back(), out = s.out_n.back();
  const double allowed = kRunawayLeakFactor * r.settings.max_leak_share;
  if (revolutions < 1 || lost + screw <= allowed * std::max(out, 1.0)) return "";
  return fmt::format(
      "in the first {:.2f} revolutions {:.0f} particles left through the walls and {:.0f} were pushed into the "
      "screw, against {:.0f} through the outlet: more than {:.0f} x the {:.0f} % allowed, so the run stopped early",
      revolutions, lost, screw, out, kRunawayLeakFactor, 100 * r.settings.max_leak_share);
}

// The series as the result carries it, the work it took (particle-steps, the spin-up's and
// a continued run's relaxation included) and the steady part's estimate.
Result series_result(const fs::path& folder, const Series& s, const Request& q) {
  Result r;
  r.folder = folder;
  const double period = revolution_period(q.rpm);
  const auto st = stepping(q);
  r.sample_time = s.time;
  r.sample_out = s.out;
  r.sample_particles = s.inside_n;
  r.sample_rate = sample_rates(s, q);
  r.sample_outlet_rate = outlet_rates(s, q);
  r.rate_source = s.section.empty() ? "outlet" : Result::kSectionFlux;
  r.simulated_time = s.time.empty() ? 0 : s.time.back();
  r.revolutions = r.simulated_time / period;
  for (double n : s.inside_n) r.particle_steps += n * st.chunk_steps;
  const Spinup spin = read_spinup(folder);
  if (spin.steps > 0) {
    r.spinup_revolutions = spinup_turns(q.settings);
    r.particle_steps += spin.steps * (spin.particles_before + spin.particles_after) / 2;
  }
  // A continued run's relaxation, at about its first sample's count.
  if (continued(q.settings) && !s.inside_n.empty()) {
    r.particle_steps += static_cast<double>(relaxation(q).steps) * s.inside_n.front();
  }
  r.estimate = steady_part(r.sample_rate, q);
  return r;
}

// Sets why the run gives no number, if it gives none: nothing came out, it leaks beyond
// rescue, or it never settled. Returns whether it gives none.
bool without_number(const Series& s, const Request& q, Result& r) {
  if (s.out.empty() || s.out.back() <= 0) {
    r.status = Status::jammed;
    r.reason = fmt::format("no mass left through the outlet in {} revolutions", format_number(r.revolutions));
    return true;
  }
  if (const std::string leak = runaway_leak(s, q); !leak.empty()) {
    r.status = Status::lost_atoms;
    r.reason = leak;
    return true;
  }
  if (!r.estimate.steady) {
    r.status = Status::not_steady;
    r.reason = r.estimate.reason;
    return true;
  }
  return false;
}

// m_rev over the steady window with its interval, the outlet's beside it, the mass flow and
// eta, and whether the interval met its target.
void steady_numbers(const Request& q, Result& r) {
  const auto& e = r.estimate;
  const double per_sample = 1.0 / q.settings.samples_per_revolution;
  r.status = Status::ok;
  r.m_rev = e.mean;
  r.m_rev_half_width = e.half_width;
  const auto outlet =
      metrics::batch_means(r.sample_outlet_rate, e.start, kMaxBatches, q.settings.samples_per_revolution);
  r.m_rev_outlet = outlet.mean;
  r.m_rev_outlet_half_width = outlet.half_width;
  r.mass_flow = r.m_rev / revolution_period(q.rpm);
  const auto spec = simulated_design(q.design, q.settings);
  r.eta = r.m_rev / (q.material.bulk_density_estimate * params::free_area(spec) * spec.screw.pitch);
  r.ci_target_met = metrics::precise_enough(e, q.settings.ci_target) && e.batches >= q.settings.min_batches;
  if (!r.ci_target_met) {
    r.reason =
        fmt::format("the 95 % interval (±{:.1f} % from {} batches) misses the target ±{:.1f} % from {}",
                    100 * e.relative_half_width(), e.batches, 100 * q.settings.ci_target, q.settings.min_batches);
  }
  r.window_start_rev = static_cast<double>(e.start) * per_sample;
  r.window_end_rev = static_cast<double>(r.sample_rate.size()) * per_sample;
}

// Over the window, per revolution: the particles in the domain, out through the outlet,
// pushed into the screw and lost through the walls (sample i ends at time[i]; the window
// starts after sample start-1). The balance may dip below zero while counted particles wait
// for removal.
void window_particles(const Series& s, Result& r) {
  const auto& e = r.estimate;
  double sum = 0;
  size_t count = 0;
  for (size_t i = e.start; i < s.inside_n.size(); ++i) sum += s.inside_n[i], ++count;
  r.particles = count ? sum / static_cast<double>(count) : 0;
  const double window_revs = r.window_end_rev - r.window_start_rev;
  if (window_revs > 0 && !s.out_n.empty()) {
    const size_t last = std::min(s.out_n.size(), r.sample_rate.size()) - 1;
    const auto before = [&](const std::vector<double>& v) { return e.start > 0 ? v[e.start - 1] : 0.0; };
    r.outflow_particles_per_rev = (s.out_n[last] - before(s.out_n)) / window_revs;
    r.screw_particles_per_rev = (s.screw_n[last] - before(s.screw_n)) / window_revs;
    r.lost_particles_per_rev = std::max(0.0, s.lost_n[last] - before(s.lost_n)) / window_revs;
  }
}

// A number whose window leaked more than the settings allow is none.
void refuse_leaks(const Request& q, Result& r) {
  if (r.leak_share() > q.settings.max_leak_share) {
    r.status = Status::lost_atoms;
    r.reason = fmt::format(
        "per revolution {:.1f} particles left through the walls and {:.1f} were pushed into the screw: {:.1f} % of "
        "the {:.0f} through the outlet (at most {:.0f} %)",
        r.lost_particles_per_rev, r.screw_particles_per_rev, 100 * r.leak_share(), r.outflow_particles_per_rev,
        100 * q.settings.max_leak_share);
  }
}

}  // namespace

std::string_view status_name(Status status) {
  switch (status) {
    case Status::ok:
      return "ok";
    case Status::not_steady:
      return "not steady";
    case Status::jammed:
      return "jammed";
    case Status::lost_atoms:
      return "lost atoms";
    case Status::failed:
      return "failed";
    case Status::interrupted:
      return "interrupted";
  }
  return "?";
}

Result analyse(const fs::path& folder, const Request& q) {
  const Series s = decided_series(folder);
  Result r = series_result(folder, s, q);
  if (without_number(s, q, r)) return r;
  steady_numbers(q, r);
  window_particles(s, r);
  refuse_leaks(q, r);
  return r;
}

namespace detail {

bool is_sample_line(const std::string& line) {
  return !line.empty() && (std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-');
}

bool should_stop(const fs::path& work_dir, const Request& r, std::string& why) {
  const Series s = read_series(work_dir / kSeries);
  if (s.time.empty()) return false;
  if (!runaway_leak(s, r).empty()) {
    why = "leaking";
    return true;
  }
  const double revolutions = s.time.back() / revolution_period(r.rpm);
  if (s.out.back() <= 0 && revolutions >= r.settings.jam_revolutions) {
    why = "jammed";
    return true;
  }
  if (revolutions < r.settings.min_revolutions) return false;
  const auto e = steady_part(sample_rates(s, r), r);
  if (metrics::precise_enough(e, r.settings.ci_target) && e.batches >= r.settings.min_batches) {
    why = "precise";
    return true;
  }
  return false;
}

void request_stop(const fs::path& work_dir, const std::string& why) {
  const size_t samples = read_series(work_dir / kSeries).time.size();
  core::write_file_atomic(work_dir / kStopRecord, fmt::format("{} {}\n", samples, why));
  core::write_file_atomic(work_dir / kControl,
                          fmt::format("# written by designer: stop ({})\nvariable keep_running equal 0\n", why));
}

}  // namespace detail
}  // namespace designer::conveying
