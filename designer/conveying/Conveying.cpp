#include "designer/conveying/Conveying.hpp"
#include "designer/conveying/Diagnostics.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "designer/core/Error.hpp"
#include "designer/core/Hash.hpp"
#include "designer/core/Interrupt.hpp"
#include "designer/core/StagingDir.hpp"
#include "designer/core/Text.hpp"
#include "designer/dem/Checkpoints.hpp"
#include "designer/dem/Engine.hpp"
#include "designer/dem/MaterialBlock.hpp"
#include "designer/geometry/FeedZoneExport.hpp"
#include "designer/params/Study.hpp"
#include "designer/report/LinePlot.hpp"

namespace designer::conveying {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using core::format_number;
using materials::Material;
using params::Fidelity;

constexpr double kFeedSpeed = 0.2;    ///< m/s, particles leave the insertion face downwards
constexpr double kFeedFactor = 10.0;  ///< feed rate over the screw's capacity at eta = 1
constexpr double kCurvatureDeg = 10;  ///< mesh curvature for contact history (docs/engine.md)
/// Of the centres' space; insert/pack places what fits (random placement jams near 0.3-0.4),
/// and the rounds after settling fill the room above (2026-12-17: 0.4 and four rounds left
/// the channel at about 60 % of its steady particle count, the cone empty).
constexpr double kPrefillFraction = 0.55;
constexpr double kSettleTau = 0.03;  ///< s, drag time constant while the pre-fill settles
constexpr const char* kSeries = "throughput.txt";
constexpr const char* kControl = "control.in";
constexpr const char* kMetrics = "metrics.json";
constexpr const char* kSpunUp = "spunup.restart";     ///< a fresh run's state after its spin-up
constexpr const char* kDonorState = "donor.restart";  ///< a continued run's copy of its donor's
constexpr const char* kStopRecord = "stop.txt";       ///< "<samples> <reason>": what the stop rule saw
// resume.in of a fresh start: the time axis' counters from zero. templates/checkpoint.in
// writes the same variables with a checkpoint's values, and designer puts them here to resume.
constexpr const char* kFreshStart =
    "# a fresh start (designer puts a checkpoint's state.in here to resume from it)\n"
    "variable resumed equal 0\n"
    "variable resume_restart string none\n"
    "variable resume_samples equal 0\n"
    "variable resume_steps equal 0\n"
    "variable resume_chunk equal 1\n"
    "variable resume_out_kg equal 0\n"
    "variable resume_out_n equal 0\n"
    "variable resume_fed_n equal 0\n"
    "variable resume_trapped_n equal 0\n"
    "variable resume_lost_n equal 0\n"
    "variable record_mode string file\n"
    "variable checkpoint_done equal 0\n";

double revolution_period(double rpm) {
  return 60.0 / rpm;
}

/// Even: each round settles for half a sample, and the samples must start on a multiple of
/// the sample's steps (fix print writes on those).
constexpr int kPrefillRounds = 6;
// Batches of m_rev's interval at most (each at least one revolution), and of the outlet's
// interval over the same window beside it.
constexpr int kMaxBatches = 10;
static_assert(kPrefillRounds % 2 == 0);

// LIGGGHTS seeds of one replicate (primes > 10000, all derived from --seed; the material
// block derives its template and distribution seeds the same way).
int insertion_seed(int seed) {
  return dem::seed_prime(100 * seed + 71);
}
int prefill_seed(int seed, int round) {
  return dem::seed_prime(100 * seed + 71 + round);
}

// Time step: the fraction of the contact time of the stiffest spring at the scaled
// stiffness, rounded down so that a whole number of steps makes one sample.
struct Stepping {
  double dt = 0;             ///< s, on the time axis
  int chunk_steps = 0;       ///< steps per sample on the time axis
  double fill_dt = 0;        ///< s, of the pre-fill and the spin-up
  int fill_chunk_steps = 0;  ///< steps of one sample's time at fill_dt (even: two settling rounds)
};

// The spin-up's turns: whole samples' time at its speed.
int spinup_samples(const Settings& s) {
  if (s.spinup_revolutions <= 0) return 0;
  return static_cast<int>(std::ceil(s.spinup_revolutions * s.samples_per_revolution / s.spinup_speed_factor - 1e-9));
}
double spinup_turns(const Settings& s) {
  return spinup_samples(s) * s.spinup_speed_factor / s.samples_per_revolution;
}

// Steps of settling per pre-fill round (half a sample at the fill's step).
int settle_steps(const Stepping& st) {
  return st.fill_chunk_steps / 2;
}
// Steps of the spin-up: its samples at the fill's step, and as many more as make the time axis
// start on a multiple of the time axis' sample (fix print writes on those); none more when
// both steps are the same.
int spinup_steps(const Settings& s, const Stepping& st) {
  const long before = static_cast<long>(kPrefillRounds) * settle_steps(st) + spinup_samples(s) * st.fill_chunk_steps;
  const long padded = (before + st.chunk_steps - 1) / st.chunk_steps * st.chunk_steps;
  return static_cast<int>(padded - static_cast<long>(kPrefillRounds) * settle_steps(st));
}

// The step at which a fresh run's time axis starts: after the pre-fill rounds and the spin-up.
long time_axis_start(const Settings& s, const Stepping& st) {
  return static_cast<long>(kPrefillRounds) * settle_steps(st) + spinup_steps(s, st);
}

// Steps of one sample at `dt_max` at most: even, so that the pre-fill rounds of half a sample
// each end on a sample boundary.
int sample_steps(double sample_time, double dt_max) {
  return 2 * static_cast<int>(std::ceil(sample_time / dt_max / 2));
}

Stepping stepping(const Request& r);

// A continued run goes on from its donor's step count after the donor's spin-up. It relaxes
// for its turns at the fill's step, padded so that its time axis starts on a multiple of its
// own sample (fix print writes on those).
struct Relaxation {
  long from_step = 0;  ///< the donor's step at its spin-up's end
  long steps = 0;
};
Relaxation relaxation(const Request& q) {
  const Request donor = donor_request(q);
  const Stepping st = stepping(q);
  Relaxation out;
  out.from_step = time_axis_start(donor.settings, stepping(donor));
  const long wanted = std::lround(q.settings.relax_revolutions * q.settings.samples_per_revolution) *
                      static_cast<long>(st.fill_chunk_steps);
  const long end = (out.from_step + wanted + st.chunk_steps - 1) / st.chunk_steps * st.chunk_steps;
  out.steps = end - out.from_step;
  return out;
}

// The step at which the time axis starts: after the pre-fill and spin-up, or after a
// continued run's relaxation.
long time_axis_start(const Request& q) {
  if (!continued(q.settings)) return time_axis_start(q.settings, stepping(q));
  const Relaxation relax = relaxation(q);
  return relax.from_step + relax.steps;
}

Stepping stepping(const Request& r) {
  const auto& s = r.settings;
  const double mass_scale = 1.0 / s.stiffness_scale;
  const double sample_time = revolution_period(r.rpm) / s.samples_per_revolution;
  Stepping out;
  // The pre-fill places particles into each other and into the flights, far past the knee:
  // it always runs at the step of the law's stiffest spring.
  out.fill_chunk_steps =
      sample_steps(sample_time, s.dt_fraction * materials::contact_time(r.material, r.shape, mass_scale));
  out.fill_dt = sample_time / out.fill_chunk_steps;
  out.chunk_steps = sample_steps(
      sample_time, s.dt_fraction * materials::contact_time(r.material, r.shape, mass_scale, s.below_knee_step == 1));
  out.dt = sample_time / out.chunk_steps;
  return out;
}

std::string spec_text(const params::FeedZoneSpec& spec) {
  params::Study study;
  study.name = "simulated";
  study.geometry = spec;
  return params::dump_study(study);
}

// The meshes of the simulated section, built once per section (geometry/<hash>/).
fs::path meshes_for(const params::FeedZoneSpec& spec, const Context& c) {
  const fs::path dir = c.out / "geometry" / core::content_hash(spec_text(spec));
  if (fs::exists(dir / "mesh_report.json")) return dir;
  if (c.say) c.say(fmt::format("building the section's meshes -> {}", dir.string()));
  fs::create_directories(dir.parent_path());
  core::StagingDir staging(dir);
  geometry::ExportOptions options;
  options.step = false;  // the simulation needs meshes; `designer export` writes the CAD files
  (void)geometry::export_feed_zone(spec, options, staging.path());
  core::write_file_atomic(staging.path() / "study.toml", spec_text(spec));
  staging.commit();
  return dir;
}

struct Box {
  double lo[3] = {INFINITY, INFINITY, INFINITY};
  double hi[3] = {-INFINITY, -INFINITY, -INFINITY};
};

// Bounding box (m) of every mesh in mesh_report.json, by name.
std::map<std::string, Box> mesh_boxes(const fs::path& geometry_dir) {
  const json report = json::parse(core::read_text_file(geometry_dir / "mesh_report.json", "mesh report"));
  std::map<std::string, Box> boxes;
  for (const auto& m : report.at("meshes")) {
    Box& box = boxes[m.at("name").get<std::string>()];
    for (int i = 0; i < 3; ++i) {
      box.lo[i] = m.at("bbox_mm").at("min")[i].get<double>() * 1e-3;
      box.hi[i] = m.at("bbox_mm").at("max")[i].get<double>() * 1e-3;
    }
  }
  return boxes;
}

// Union of the bounding boxes of the meshes particles can reach.
Box mesh_box(const std::map<std::string, Box>& boxes, const fs::path& geometry_dir) {
  Box box;
  for (const char* name : {"barrel_bore", "hopper_walls", "screw", "insertion"}) {
    const auto it = boxes.find(name);
    if (it == boxes.end()) continue;
    for (int i = 0; i < 3; ++i) {
      box.lo[i] = std::min(box.lo[i], it->second.lo[i]);
      box.hi[i] = std::max(box.hi[i], it->second.hi[i]);
    }
  }
  if (!std::isfinite(box.lo[0])) {
    throw core::DesignError(
        fmt::format("{}: no barrel, hopper or screw mesh", (geometry_dir / "mesh_report.json").string()));
  }
  return box;
}

// How far the hopper walls (their feed column) reach above the insertion face, m.
double insertion_headroom(const std::map<std::string, Box>& boxes) {
  const auto walls = boxes.find("hopper_walls"), face = boxes.find("insertion");
  if (walls == boxes.end() || face == boxes.end()) return -INFINITY;
  return walls->second.hi[1] - face->second.hi[1];
}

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
    if (line.empty() || !(std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-')) continue;  // title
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
// the run would only spend its hours on a number it may not report (superquadric regrind
// platelets at `fast` left through the walls 4 x as often as through the outlet).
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

// The stop rule, checked while the engine runs: the interval is tight, nothing came out
// long after it should have, or the run leaks beyond rescue.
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

// The engine stops at its next sample; the record keeps the samples the decision was made
// on, so that the reported interval is the one that met the target.
void request_stop(const fs::path& work_dir, const std::string& why) {
  const size_t samples = read_series(work_dir / kSeries).time.size();
  core::write_file_atomic(work_dir / kStopRecord, fmt::format("{} {}\n", samples, why));
  core::write_file_atomic(work_dir / kControl,
                          fmt::format("# written by designer: stop ({})\nvariable keep_running equal 0\n", why));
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

std::string iso_time_now() {
  const std::time_t now = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buffer;
}

Status from_run(dem::RunStatus s) {
  switch (s) {
    case dem::RunStatus::finished:
      return Status::ok;
    case dem::RunStatus::lost_atoms:
      return Status::lost_atoms;
    case dem::RunStatus::interrupted:
      return Status::interrupted;
    default:
      return Status::failed;
  }
}

json settings_json(const Settings& s) {
  return {{"fidelity", std::string(params::fidelity_name(s.fidelity))},
          {"section_beyond_cone_m", s.section_beyond_cone},
          {"hopper_height_m", s.hopper_height},
          {"filling_length_m", s.filling_length},
          {"points_per_circle", s.points_per_circle},
          {"stiffness_scale", s.stiffness_scale},
          {"dt_fraction", s.dt_fraction},
          {"below_knee_step", s.below_knee_step},
          {"samples_per_revolution", s.samples_per_revolution},
          {"min_revolutions", s.min_revolutions},
          {"max_revolutions", s.max_revolutions},
          {"ci_target", s.ci_target},
          {"min_batches", s.min_batches},
          {"jam_revolutions", s.jam_revolutions},
          {"spinup_revolutions", s.spinup_revolutions},
          {"spinup_speed_factor", s.spinup_speed_factor},
          {"continue_from", s.continue_from},
          {"relax_revolutions", s.relax_revolutions},
          {"max_leak_share", s.max_leak_share},
          {"changed_from_preset", s.changed}};
}

json metrics_json(const Result& r, const Request& q) {
  return {{"status", std::string(status_name(r.status))},
          {"reason", r.reason},
          {"material", q.material.name},
          {"shape", std::string(materials::shape_name(q.shape))},
          {"fidelity", std::string(params::fidelity_name(q.settings.fidelity))},
          {"fidelity_changed", q.settings.changed},
          {"rpm", q.rpm},
          {"seed", q.seed},
          {"m_rev_g", r.m_rev * 1e3},
          {"m_rev_ci95_g", r.m_rev_half_width * 1e3},
          {"m_rev_ci95_relative", r.m_rev > 0 ? r.m_rev_half_width / r.m_rev : 0.0},
          {"m_rev_source", r.rate_source},
          {"m_rev_outlet_g", r.m_rev_outlet * 1e3},
          {"m_rev_outlet_ci95_g", r.m_rev_outlet_half_width * 1e3},
          {"ci_target", q.settings.ci_target},
          {"ci_target_met", r.ci_target_met},
          {"mass_flow_kg_h", r.mass_flow * 3600},
          {"eta", r.eta},
          {"simulated_time_s", r.simulated_time},
          {"revolutions", r.revolutions},
          {"window_revolutions", {r.window_start_rev, r.window_end_rev}},
          {"batches", r.estimate.batches},
          {"drift_half_widths", r.estimate.drift},
          {"trend_t", r.estimate.trend_t},
          {"particles_in_domain", r.particles},
          {"outflow_particles_per_rev", r.outflow_particles_per_rev},
          {"screw_particles_per_rev", r.screw_particles_per_rev},
          {"lost_particles_per_rev", r.lost_particles_per_rev},
          {"spinup_revolutions", r.spinup_revolutions},
          {"particle_steps", r.particle_steps},
          {"engine_wall_s", r.engine_wall_s},
          {"total_wall_s", r.total_wall_s}};
}

std::string series_csv(const Result& r, double rpm) {
  // rate_g_per_rev is what m_rev is the mean of (the section flux, or the outlet's count for
  // older runs); outlet_rate_g_per_rev is the outlet's count either way.
  std::string out = "time_s,revolutions,out_g,rate_g_per_rev,outlet_rate_g_per_rev,in_window\n";
  const double period = revolution_period(rpm);
  const size_t n = r.sample_rate.size();
  const auto at = [](const std::vector<double>& v, size_t i) { return i < v.size() ? format_number(v[i] * 1e3) : ""; };
  for (size_t i = 0; i < r.sample_time.size(); ++i) {
    const bool window = r.status == Status::ok && i >= r.estimate.start && i < n;
    out += fmt::format("{},{},{},{},{},{}\n", format_number(r.sample_time[i]), format_number(r.sample_time[i] / period),
                       format_number(r.sample_out[i] * 1e3), at(r.sample_rate, i), at(r.sample_outlet_rate, i),
                       window ? 1 : 0);
  }
  return out;
}

std::string series_svg(const Result& r, const Request& q) {
  const double period = revolution_period(q.rpm);
  report::PlotSpec plot;
  std::string fidelity(params::fidelity_name(q.settings.fidelity));
  if (const auto changed = changed_description(q.settings); !changed.empty()) fidelity += " with " + changed;
  // A no-break space keeps "100 rpm" on one line when a long title wraps.
  plot.title = fmt::format(
      "{} ({}, {}, {}\u00a0rpm): {}", q.material.name, materials::shape_name(q.shape), fidelity, format_number(q.rpm),
      r.status == Status::ok ? fmt::format("m_rev = {:.3f} ± {:.3f} g/rev", r.m_rev * 1e3, r.m_rev_half_width * 1e3)
                             : std::string(status_name(r.status)));
  plot.x_label = "screw revolutions";
  plot.legend_left = true;
  plot.y_label = "cumulative outflow / 10 [g]   and   rate [g/rev]";
  report::Series cumulative{"cumulative outflow / 10 [g]", {}, {}, "#1f77b4"};
  for (size_t i = 0; i < r.sample_time.size(); ++i) {
    cumulative.x.push_back(r.sample_time[i] / period);
    cumulative.y.push_back(r.sample_out[i] * 1e3 / 10);
  }
  const std::string per = " per 1/" + std::to_string(q.settings.samples_per_revolution) + " rev [g/rev]";
  const bool flux = r.from_section_flux();
  report::Series rate{(flux ? "section flux" : "outlet rate") + per, {}, {}, "#ff7f0e", true};
  report::Series outlet_rate{"outlet rate" + per, {}, {}, "#9467bd", true};
  const double step = 1.0 / q.settings.samples_per_revolution;
  for (size_t i = 0; i < r.sample_rate.size(); ++i) {
    rate.x.push_back(static_cast<double>(i + 1) * step);
    rate.y.push_back(r.sample_rate[i] * 1e3);
  }
  for (size_t i = 0; flux && i < r.sample_outlet_rate.size(); ++i) {
    outlet_rate.x.push_back(static_cast<double>(i + 1) * step);
    outlet_rate.y.push_back(r.sample_outlet_rate[i] * 1e3);
  }
  plot.series = {cumulative, rate};
  if (flux) plot.series.push_back(outlet_rate);
  if (r.status == Status::ok) {
    double top =
        std::max(*std::max_element(rate.y.begin(), rate.y.end()), cumulative.y.empty() ? 0.0 : cumulative.y.back());
    for (double v : outlet_rate.y) top = std::max(top, v);
    report::Series window{"steady window", {r.window_start_rev, r.window_start_rev}, {0, top}, "#2ca02c"};
    window.dashed = true;
    report::Series window_end{"", {r.window_end_rev, r.window_end_rev}, {0, top}, "#2ca02c"};
    window_end.dashed = true;
    const double lo = (r.m_rev - r.m_rev_half_width) * 1e3, hi = (r.m_rev + r.m_rev_half_width) * 1e3;
    report::Series band_lo{"95 % interval of m_rev", {r.window_start_rev, r.window_end_rev}, {lo, lo}, "#d62728"};
    report::Series band_hi{"", {r.window_start_rev, r.window_end_rev}, {hi, hi}, "#d62728"};
    plot.series.insert(plot.series.end(), {window, window_end, band_lo, band_hi});
  }
  return report::line_plot(plot);
}

// Cuts a run folder's outputs back to a checkpoint before the engine goes on from it: the
// series to the checkpoint's samples (the engine appends after them), and no stop decision
// (the stop rule decides again on the same data).
void rewind_to_checkpoint(const fs::path& work_dir, const fs::path& checkpoint) {
  const std::string state = core::read_text_file(checkpoint / "state.in", "checkpoint state");
  const std::string key = "variable resume_samples equal ";
  const auto at = state.find(key);
  const long samples = at == std::string::npos ? -1 : std::strtol(state.c_str() + at + key.size(), nullptr, 10);
  if (samples < 0)
    throw std::runtime_error(fmt::format("{}: no resume_samples line", (checkpoint / "state.in").string()));
  std::ifstream in(work_dir / kSeries);
  std::string kept, line;
  long rows = 0;
  while (std::getline(in, line) && rows < samples) {
    const bool data = !line.empty() && (std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-');
    if (data) ++rows;
    kept += line + "\n";
  }
  if (rows < samples) {
    throw std::runtime_error(fmt::format("{} has {} samples, its checkpoint {}: the series is not the checkpoint's",
                                         (work_dir / kSeries).string(), rows, samples));
  }
  core::write_file_atomic(work_dir / kSeries, kept);
  std::error_code ignored;
  fs::remove(work_dir / kStopRecord, ignored);
  core::write_file_atomic(work_dir / kControl,
                          "# designer rewrites this file to stop the run\nvariable keep_running equal 1\n");
}

// "ETA ~12 min (to about revolution 7.5), at most 40 min": when the interval will likely be
// tight (its half-width shrinks with the square root of the window), and the revolution limit.
std::string eta_text(const Result& now, const Request& q, double revolutions_per_s) {
  if (!(revolutions_per_s > 0)) return "";
  const auto& s = q.settings;
  double likely = s.min_revolutions;
  if (now.status == Status::ok && now.m_rev > 0) {
    const double window = now.window_end_rev - now.window_start_rev;
    const double ratio = now.m_rev_half_width / now.m_rev / s.ci_target;
    likely = std::max({likely, now.window_start_rev + window * ratio * ratio, now.window_start_rev + s.min_batches});
  } else {
    likely = std::max(likely, now.revolutions + s.min_batches);
  }
  likely = std::min(std::max(likely, now.revolutions), s.max_revolutions);
  const double minutes = (likely - now.revolutions) / revolutions_per_s / 60;
  const double most = (s.max_revolutions - now.revolutions) / revolutions_per_s / 60;
  return fmt::format("; ETA ~{:.0f} min (to about revolution {:.1f}), at most {:.0f} min", minutes, likely, most);
}

// "checkpoint 3, 4 min ago" for the progress line; "" without one.
std::string checkpoint_text(const fs::path& work_dir) {
  const auto all = dem::list_checkpoints(work_dir);
  if (all.empty()) return "";
  std::error_code ec;
  const auto written = fs::last_write_time(all.back().folder, ec);
  if (ec) return "";
  const double age = std::chrono::duration<double>(fs::file_time_type::clock::now() - written).count();
  return age < 120 ? fmt::format("; checkpoint {} {:.0f} s ago", all.back().number, age)
                   : fmt::format("; checkpoint {} {:.0f} min ago", all.back().number, age / 60);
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

double default_timeout_s(const Settings& settings) {
  double base = 14 * 86400;
  switch (settings.fidelity) {
    case Fidelity::smoke:
      base = 1800;
      break;
    case Fidelity::fast:
      base = 3 * 3600;
      break;
    case Fidelity::paper:
      break;
  }
  // Stiffer contacts and shorter steps take more steps per revolution (dt ~ 1/sqrt(k)).
  const Settings preset = settings_for(settings.fidelity);
  const double steps =
      std::sqrt(settings.stiffness_scale / preset.stiffness_scale) * preset.dt_fraction / settings.dt_fraction;
  return base * std::max(1.0, steps);
}

std::string spinup_description(const Settings& s) {
  const double turns = spinup_turns(s);
  if (turns <= 0) return "";
  return fmt::format("{} turn{} at {} x the speed", format_number(turns), turns == 1 ? "" : "s",
                     format_number(s.spinup_speed_factor));
}

Settings settings_for(Fidelity fidelity) {
  Settings s;
  s.fidelity = fidelity;
  switch (fidelity) {
    case Fidelity::smoke:
      // Mechanics only: a short filling zone under a low hopper, the cone and half a
      // diameter of grooved bore, coarser curved faces, very soft contacts, a few turns.
      s.section_beyond_cone = 17.5e-3;
      s.filling_length = 40e-3;
      s.hopper_height = 15e-3;
      s.points_per_circle = 16;
      s.stiffness_scale = 1e-5;
      s.dt_fraction = 0.15;
      s.min_revolutions = 4;
      // Room for a slow start-up: the regrind's transient can take 3-4 of these turns, and
      // a run that stops steady-looking earlier stops there (2026-12-17: 6 left the lighter
      // regrind spheres "too short" in the tests' 38 mm feed zone).
      s.max_revolutions = 8;
      s.ci_target = 0.5;
      s.min_batches = 3;
      s.jam_revolutions = 3;
      // One turn, so that the tests run the spin-up (with particles leaving meanwhile): three,
      // as at fast, left the short smoke section no sooner steady (the window started after
      // 2.5 turns at 100 rpm instead of 1.5 without) and cost 50 s instead of 36 s for the
      // conveying test's run (2026-12-18).
      s.spinup_revolutions = 1;
      // Reported, not judged: at 1e-5 of the stiffness the regrind's particles are pressed
      // through the walls and flights about as often as they leave through the outlet.
      s.max_leak_share = std::numeric_limits<double>::infinity();
      break;
    case Fidelity::fast:
      // The realistic section: the whole filling zone, the cone and one diameter of
      // grooved bore under a low hopper; 1/4000 of the calibrated stiffness; stop at ±3 %
      // (docs/conveying.md says what each choice does).
      s.section_beyond_cone = 35e-3;
      s.hopper_height = 15e-3;
      s.points_per_circle = 16;
      s.stiffness_scale = 2.5e-4;
      // 0.3 of the contact time of the law's stiffest spring on the lightest particle pair,
      // about half of velocity-Verlet's stability limit (2/pi = 0.64). On the default design
      // it moved both materials by 2.6-3.5 % against 0.2 and by 1.6-1.7 % against paper's 0.05,
      // within their intervals, R by -0.010, and cut the wall time per turn by a third: both
      // evaluations of the pair under 5 min (2026-12-21, docs/conveying.md).
      s.dt_fraction = 0.3;
      s.min_revolutions = 4;
      s.max_revolutions = 16;
      s.ci_target = 0.03;
      s.jam_revolutions = 8;
      // Three turns at 200 rpm after the pre-fill, for the steps of one and a half: at 100
      // rpm the outflow came up only after 1-2 turns and levelled off after 3-7 (the longer
      // the cone, the later), and the steady window had to wait for that (2026-12-17, the
      // main job: windows from 2.5-7 turns, 7.5-12 turns in all). After the spin-up the
      // 10 deg case conveyed at its steady rate from the first turn at 100 rpm.
      s.spinup_revolutions = 3;
      // A leak is a sink that can lower m_rev by at most its share of the outflow; up to the
      // interval's own target (3 %) it cannot matter more than the interval does. Both
      // materials leak alike (1-2 %), so R moves less. (2 % refused the main job's 5° virgin
      // run at 2.1 %, 2026-12-16.)
      s.max_leak_share = 0.03;
      break;
    case Fidelity::paper:
      // The published set-up: the design as it is, the calibrated stiffness, 32 turns at most.
      s.stiffness_scale = 1;
      s.dt_fraction = 0.05;
      s.samples_per_revolution = 4;
      s.min_revolutions = 12;
      s.max_revolutions = 32;
      s.ci_target = 0.02;
      s.min_batches = 8;
      s.jam_revolutions = 12;
      s.max_leak_share = 0.005;
      break;
  }
  return s;
}

namespace {

// A setting apply_setting can change: its name, range, unit factor (the name's unit to the
// field's SI one), and the field. Only settings that change the case, so that a changed run
// has its own run folder (the stopping rules are not in the case, hence not here).
struct SettingField {
  const char* name;
  const char* meaning;
  double lo, hi;
  double to_si;
  double Settings::*real;
  int Settings::*count;
};

const std::vector<SettingField>& setting_fields() {
  static const std::vector<SettingField> fields = {
      {"section_beyond_cone_mm", "grooved bore kept beyond the cone; paper: the design's whole length", 5, 2000, 1e-3,
       &Settings::section_beyond_cone, nullptr},
      {"hopper_height_mm", "funnel height; paper: the design's hopper", 5, 1000, 1e-3, &Settings::hopper_height,
       nullptr},
      {"filling_length_mm", "filling-zone length; paper: the design's", 10, 1000, 1e-3, &Settings::filling_length,
       nullptr},
      {"points_per_circle", "mesh edges per full circle on curved faces; paper: the design's (40)", 8, 360, 1, nullptr,
       &Settings::points_per_circle},
      {"stiffness_scale", "factor on the calibrated k11 and F12; paper: 1", 1e-6, 1, 1, &Settings::stiffness_scale,
       nullptr},
      {"dt_fraction", "time step as a fraction of the contact time; paper: 0.05", 0.005, 0.3, 1, &Settings::dt_fraction,
       nullptr},
      {"below_knee_step",
       "1: the contact time of the springs below the knee (k11, k22), and a contact past the knee stops the run; "
       "paper: 0",
       0, 1, 1, nullptr, &Settings::below_knee_step},
      {"spinup_revolutions", "turns at the spin-up speed before the time axis; paper: 0", 0, 10, 1,
       &Settings::spinup_revolutions, nullptr},
      {"continue_from",
       "start from the spun-up state of the same run at this softer stiffness_scale (0: from scratch); paper: 0", 0, 1,
       1, &Settings::continue_from, nullptr},
      {"relax_revolutions", "a continued run's turns at its own stiffness before its time axis; paper: 1", 0.25, 10, 1,
       &Settings::relax_revolutions, nullptr},
      // The longest run is in the case (its sample count), unlike the rest of the stop rule.
      {"max_revolutions", "the run stops here at the latest; paper: 32 (19.2 s at 100 rpm)", 1, 1000, 1,
       &Settings::max_revolutions, nullptr},
  };
  return fields;
}

}  // namespace

std::string settings_problem(const Settings& s) {
  if (s.continue_from > 0 && s.continue_from >= s.stiffness_scale) {
    return fmt::format("continue_from = {}: must be below the run's stiffness_scale {} (or 0: from scratch)",
                       format_number(s.continue_from), format_number(s.stiffness_scale));
  }
  return {};
}

bool continued(const Settings& s) {
  return s.continue_from > 0;
}

Request donor_request(const Request& q) {
  Request donor = q;
  donor.settings.stiffness_scale = q.settings.continue_from;
  donor.settings.continue_from = 0;
  donor.settings.relax_revolutions = settings_for(q.settings.fidelity).relax_revolutions;
  // Its record names its own changes: the stiffness, not the continuation.
  donor.settings.changed.clear();
  for (const auto& assignment : q.settings.changed) {
    if (assignment.starts_with("continue_from=") || assignment.starts_with("relax_revolutions=") ||
        assignment.starts_with("stiffness_scale=")) {
      continue;
    }
    donor.settings.changed.push_back(assignment);
  }
  if (donor.settings.stiffness_scale != settings_for(q.settings.fidelity).stiffness_scale) {
    donor.settings.changed.push_back("stiffness_scale=" + format_number(donor.settings.stiffness_scale));
  }
  return donor;
}

std::string changed_description(const Settings& settings) {
  return fmt::format("{}", fmt::join(settings.changed, ", "));
}

std::string r_bias_caveat(const Settings& settings) {
  // The stiffest rung measured in both the 38 and the 50 mm design, where R stopped moving by
  // more than its interval per step (docs/lab/2026-12-22-stiffness-ladder.md); not yet the
  // ladder's verdict, which needs the rungs above it.
  constexpr double settled_scale = 1.6e-2;
  if (settings.stiffness_scale >= settled_scale) return "";
  return fmt::format(
      "contacts {} x the calibrated stiffness: R reads too close to 1 (spheres at phi_Z 10 deg: R 0.96 at fast's "
      "2.5e-4 and 0.74 at 1.6e-2 in the standard 38 mm feed zone, 1.03 and 0.73 in the 50 mm design; "
      "docs/conveying.md); for R to choose a design by, add --setting stiffness_scale=1.6e-2 (3.5-5.5 x the time "
      "per evaluation)",
      format_number(settings.stiffness_scale));
}

std::vector<std::string> setting_help() {
  // The presets' own values, so that a user picks a change knowing what it changes from.
  const auto preset_value = [](const SettingField& f, Fidelity fidelity) {
    const Settings preset = settings_for(fidelity);
    const double value = f.real != nullptr ? preset.*(f.real) / f.to_si : preset.*(f.count);
    return value < 0 || (f.count != nullptr && value == 0) ? std::string("the design's") : format_number(value);
  };
  std::vector<std::string> lines;
  for (const auto& f : setting_fields()) {
    lines.push_back(fmt::format("{}={}..{} or paper: {}; smoke {}, fast {}", f.name, format_number(f.lo),
                                format_number(f.hi), f.meaning, preset_value(f, Fidelity::smoke),
                                preset_value(f, Fidelity::fast)));
  }
  return lines;
}

std::string apply_setting(Settings& settings, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const std::string name = assignment.substr(0, eq);
  const auto& fields = setting_fields();
  const auto field = std::find_if(fields.begin(), fields.end(), [&](const auto& f) { return name == f.name; });
  if (field == fields.end() || eq == std::string::npos) {
    std::string names;
    for (const auto& f : fields) names += (names.empty() ? "" : ", ") + std::string(f.name);
    return fmt::format("= {}: expected name=value or name=paper with a name of {}", assignment, names);
  }
  const std::string text = assignment.substr(eq + 1);
  if (text == "paper") {
    const Settings paper = settings_for(Fidelity::paper);
    if (field->real != nullptr) settings.*(field->real) = paper.*(field->real);
    if (field->count != nullptr) settings.*(field->count) = paper.*(field->count);
  } else {
    const auto parsed = core::parse_number(text);
    const double value = parsed.value_or(NAN);
    const bool integral = field->count == nullptr || value == std::floor(value);
    if (!(value >= field->lo && value <= field->hi) || !integral) {
      return fmt::format("= {}: {} must be {} in {}..{}, or paper", assignment, field->name,
                         field->count != nullptr ? "a whole number" : "a number", format_number(field->lo),
                         format_number(field->hi));
    }
    if (field->real != nullptr) settings.*(field->real) = value * field->to_si;
    if (field->count != nullptr) settings.*(field->count) = static_cast<int>(value);
  }
  settings.changed.push_back(assignment);
  return {};
}

params::FeedZoneSpec simulated_design(const params::FeedZoneSpec& design, const Settings& s) {
  params::FeedZoneSpec spec = design;
  if (s.filling_length > 0 && s.filling_length < spec.barrel.filling_length) {
    spec.barrel.filling_length = s.filling_length;
    spec.hopper.opening_length = std::min(spec.hopper.opening_length, 0.75 * s.filling_length);
    spec.hopper.top_length = std::min(spec.hopper.top_length, 2 * spec.hopper.opening_length);
  }
  if (s.hopper_height > 0 && s.hopper_height < spec.hopper.height) {
    // A lower funnel with the same wall slopes (its top shrinks with it).
    auto& h = spec.hopper;
    const double f = s.hopper_height / h.height;
    h.top_width = h.opening_width + f * (h.top_width - h.opening_width);
    h.top_length = h.opening_length + f * (h.top_length - h.opening_length);
    h.height = s.hopper_height;
  }
  if (s.section_beyond_cone >= 0) {
    const double end = params::cone_end(spec.barrel) + s.section_beyond_cone;
    spec.barrel.length = std::min(spec.barrel.length, end);
    spec.screw.length = std::min(spec.screw.length, spec.barrel.length);
    // Grooves longer than the section run to its outlet.
    auto& grooves = spec.barrel.grooves;
    grooves.length_beyond_cone =
        std::min(grooves.length_beyond_cone, spec.barrel.length - params::cone_end(spec.barrel));
  }
  if (s.points_per_circle > 0) spec.mesh.points_per_circle = s.points_per_circle;
  return spec;
}

double free_area(const params::FeedZoneSpec& d) {
  const double root = params::screw_root_diameter(d);
  const double annulus = std::numbers::pi / 4 * (d.barrel.d * d.barrel.d - root * root);
  const auto& g = d.barrel.grooves;
  const bool grooves_at_outlet = g.count > 0 && params::groove_end(d.barrel) >= d.barrel.length - 1e-9;
  return annulus * std::max(0.0, 1.0 - d.screw.flights * d.screw.flight_width / d.screw.pitch) +
         (grooves_at_outlet ? g.count * g.width * g.depth : 0.0);
}

namespace {

// Where the section flux is measured: from the downstream edge of the hopper opening (no
// material enters below it, so every cross-section carries the same steady flow) to just
// before the outlet, cut to whole leads of the flight from the outlet back, so that the
// flights' share of the zone does not pulse as the screw turns. A section shorter than one
// lead keeps what there is.
struct FluxZone {
  double zlo = 0, zhi = 0;
  [[nodiscard]] double length() const { return zhi - zlo; }
};

FluxZone flux_zone(const params::FeedZoneSpec& spec, double r_max) {
  FluxZone zone;
  zone.zhi = spec.barrel.length - r_max;
  const double from = std::max(params::hopper_opening_start(spec) + spec.hopper.opening_length, 0.0);
  const double room = zone.zhi - from;
  if (room <= 0) {
    throw core::DesignError(fmt::format(
        "the simulated section ends {:.1f} mm after the hopper opening: no room to measure the throughput in",
        1e3 * (spec.barrel.length - from)));
  }
  const double leads = std::floor(room / spec.screw.pitch);
  zone.zlo = zone.zhi - (leads >= 1 ? leads * spec.screw.pitch : room);
  return zone;
}

}  // namespace

dem::CaseWriter conveying_case(const Request& r, const fs::path& geometry_dir) {
  const auto spec = simulated_design(r.design, r.settings);
  const bool sq = r.shape == materials::Shape::superquadric;
  const double r_max = dem::largest_radius(r.material, r.shape);
  const auto st = stepping(r);
  const auto boxes = mesh_boxes(geometry_dir);
  const Box box = mesh_box(boxes, geometry_dir);
  const double margin = 2 * r_max;
  const double extrude_length = 3.5 * r_max;  // the insertion volume reaches this far above the face
  if (const double headroom = insertion_headroom(boxes); extrude_length + r_max > headroom) {
    throw core::DesignError(fmt::format(
        "{}: the insertion volume ({:.1f} mm above the insertion face, for particles of up to {:.1f} mm radius) "
        "reaches above the hopper walls ({:.1f} mm above the face); particles would spill over the rim",
        r.material.name, extrude_length * 1e3, r_max * 1e3, headroom * 1e3));
  }
  const double period = revolution_period(r.rpm);
  const double capacity = r.material.bulk_density_estimate * free_area(spec) * spec.screw.pitch / period;
  const int max_chunks = static_cast<int>(std::ceil(r.settings.max_revolutions * r.settings.samples_per_revolution));

  dem::CaseWriter w("conveying.in");
  w.text("atom_style", sq ? "superquadric" : "granular", "particle shape");
  w.text("integrator", sq ? "nve/superquadric integration_scheme 1" : "nve/sphere", "time integration");
  w.text("surface", sq ? "surface superquadric" : "", "contact detection option of pair and walls");
  // The guard holds on the time axis: the pre-fill places particles into walls and flights.
  w.text("knee_guard", r.settings.below_knee_step == 1 ? fmt::format("kneeGuardFrom {}", time_axis_start(r)) : "",
         "contact law option: a contact past the knee on the time axis stops the run (the step resolves only k11 "
         "and k22)");
  w.number("xlo", box.lo[0] - margin, "m, box: the meshes' extent and two particle radii");
  w.number("xhi", box.hi[0] + margin, "m");
  w.number("ylo", box.lo[1] - margin, "m");
  w.number("yhi", box.hi[1] + extrude_length + margin, "m, above the insertion volume");
  w.number("lid_y", boxes.at("hopper_walls").hi[1], "m, the lid over the feed column: the hopper walls' top");
  w.number("zlo", box.lo[2] - margin, "m");
  w.number("zhi", box.hi[2] + margin, "m, beyond the outlet: particles are removed when they cross it");
  w.number("skin", r_max, "m, neighbour skin (the largest bounding radius: fewer list rebuilds)");
  w.number("dt_fill", st.fill_dt, "s, time step of the pre-fill and the spin-up (the law's stiffest spring)");
  w.number("dt", st.dt,
           fmt::format("s, at most {} x the contact time at stiffness x{}", format_number(r.settings.dt_fraction),
                       format_number(r.settings.stiffness_scale)));
  w.number("rpm", r.rpm, "screw speed, 1/min");
  w.number("period", period, "s, one screw revolution");
  w.number("curvature", kCurvatureDeg, "degrees, mesh curvature for contact history across facets");
  // One-sided walls, engine patch 0007 (superquadrics only): a particle wholly behind a facet
  // still touches it while its centre is this deep. Half of each mesh's thinnest solid, so
  // that a particle on the far side of a flight is never pushed from its near face.
  w.number("barrel_solid", (spec.barrel.wall_thickness - spec.barrel.grooves.depth) / 2,
           "m, one-sided walls: the barrel is solid this deep (half its wall under the grooves)");
  w.number("hopper_solid", spec.hopper.wall_thickness / 2, "m, the hopper: half its wall");
  w.number("screw_solid", spec.screw.flight_width / 2, "m, the screw: half its flight's width");
  w.number("feed_rate", kFeedFactor * capacity,
           fmt::format("kg/s, {} x the channel's capacity at eta = 1 ({} kg/m3 bulk)", format_number(kFeedFactor),
                       format_number(r.material.bulk_density_estimate)));
  w.number("feed_speed", kFeedSpeed, "m/s, speed of the particles leaving the insertion face");
  w.number("extrude_length", extrude_length, "m, height of the insertion volume above the face");
  w.number("seed_insert", insertion_seed(r.seed), "insertion seed (prime > 10000)");
  w.number("prefill_fraction", kPrefillFraction, "volume fraction of the random pre-fill (insert/pack)");
  w.number("prefill_r_bore", spec.barrel.d / 2 - r_max, "m, pre-fill: inside the nominal bore");
  w.number("prefill_r_fill", spec.barrel.d_z_max / 2 - r_max, "m, pre-fill: inside the filling zone");
  // The nominal root, the largest: a conical root's deeper channel is not pre-filled below it.
  w.number("prefill_r_root", params::screw_root_diameter(spec) / 2 + r_max, "m, pre-fill: outside the screw root");
  // The root's smallest radius (under the filling zone when the root is conical).
  w.number("screw_core_r", params::screw_filling_root_diameter(spec) / 2 - r_max / 2,
           "m, a particle centre this close to the axis is inside the screw");
  w.number("prefill_zlo", r_max, "m, pre-fill: off the back wall");
  w.number("prefill_z_fill", spec.barrel.filling_length, "m, pre-fill: end of the filling zone");
  w.number("prefill_zhi", spec.barrel.length - r_max, "m, pre-fill: before the outlet");
  // region cone refuses a zero length: without a cone (D_Z,max = D) a sliver of the nominal
  // bore stands in for it.
  w.number("prefill_z_cone", std::max(params::cone_end(spec.barrel), spec.barrel.filling_length + 1e-4),
           "m, pre-fill: end of the cone");
  const double z_open = params::hopper_opening_start(spec);
  w.number("prefill_xlo", -spec.hopper.opening_width / 2 + r_max, "m, pre-fill: under the hopper opening");
  w.number("prefill_xhi", spec.hopper.opening_width / 2 - r_max, "m");
  w.number("prefill_ylo", 0.0, "m, pre-fill: from the axis up (the root region excludes the screw)");
  w.number("prefill_yhi", params::barrel_outer_diameter(spec.barrel) / 2 + spec.hopper.height - r_max,
           "m, pre-fill: up to the hopper top");
  w.number("prefill_z_open", z_open + r_max, "m");
  w.number("prefill_z_close", z_open + spec.hopper.opening_length - r_max, "m");
  std::vector<double> prefill_seeds;
  for (int round = 1; round <= kPrefillRounds; ++round) prefill_seeds.push_back(prefill_seed(r.seed, round));
  w.list("prefill_seed", prefill_seeds, "pre-fill placement seeds, one round each (primes > 10000)");
  w.number("drag_gamma", materials::mean_particle_mass(r.material, r.shape) / kSettleTau,
           fmt::format("kg/s, settling drag: mean particle mass / {} s", format_number(kSettleTau)));
  w.number("settle_steps", settle_steps(st), "steps of settling per pre-fill round: half a sample");
  w.number("spinup_factor", r.settings.spinup_speed_factor, "spin-up: times the screw speed");
  w.number("spinup_turns", spinup_turns(r.settings), "spin-up: turns of the screw");
  w.number("spinup_period", period / r.settings.spinup_speed_factor, "s, spin-up: one revolution");
  w.number("spinup_steps", spinup_steps(r.settings, st), "spin-up: steps (to a whole number of samples)");
  if (continued(r.settings)) {
    // The donor is named by its case's hash: its restart file is copied in by simulate().
    const Request donor = donor_request(r);
    const Relaxation relax = relaxation(r);
    w.number("continued", 1,
             fmt::format("the run starts from its donor's state after the spin-up, at stiffness x{}",
                         format_number(donor.settings.stiffness_scale)));
    w.text("donor_case", core::content_hash(conveying_case(donor, geometry_dir).fingerprint()),
           "the donor's run folder (runs/<hash>)");
    w.text("continue_restart", kDonorState, "the donor's state after its spin-up (its spunup.restart)");
    w.number("relax_turns", static_cast<double>(relax.steps) * st.fill_dt / period,
             "turns at the case's own contact law before the time axis");
    w.number("relax_steps", static_cast<double>(relax.steps), "their steps (to a whole sample of the time axis)");
  } else {
    w.number("continued", 0, "1: the run starts from continue_restart, another run's state after its spin-up");
    w.text("continue_restart", "none", "that state's restart file");
    w.number("relax_turns", 0, "turns at the case's own contact law before the time axis of a continued run");
    w.number("relax_steps", 0, "their steps");
  }
  const FluxZone flux = flux_zone(spec, r_max);
  w.number("flux_zlo", flux.zlo, "m, section flux: from the hopper opening's downstream edge (whole leads)");
  w.number("flux_zhi", flux.zhi, "m, section flux: to just before the outlet");
  w.number("flux_length", flux.length(), "m, section flux: the zone's length");
  w.number("chunk_steps", st.chunk_steps,
           fmt::format("steps per sample: 1/{} revolution", r.settings.samples_per_revolution));
  w.number("thermo_every", st.chunk_steps, "steps between log lines");
  w.number("max_chunks", max_chunks,
           fmt::format("samples at most: {} revolutions", format_number(r.settings.max_revolutions)));
  w.block("materials.in", dem::material_block(r.material, {r.shape, 1.0, r.seed, r.settings.stiffness_scale}));
  w.block(kControl, "# designer rewrites this file to stop the run\nvariable keep_running equal 1\n");
  w.block(dem::kResumeFile, kFreshStart);
  w.block(dem::kCheckpointRequest, "# designer asks for checkpoints here\nvariable checkpoint_request equal 0\n");
  w.file("checkpoint.in", dem::templates_folder() / "checkpoint.in");
  for (const char* mesh : {"barrel_bore", "hopper_walls", "screw", "outlet", "insertion"}) {
    w.file(std::string(mesh) + ".stl", geometry_dir / "meshes" / (std::string(mesh) + ".stl"));
  }
  return w;
}

Result analyse(const fs::path& folder, const Request& q) {
  Result r;
  r.folder = folder;
  const Series s = decided_series(folder);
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
  const auto& e = r.estimate;
  if (s.out.empty() || s.out.back() <= 0) {
    r.status = Status::jammed;
    r.reason = fmt::format("no mass left through the outlet in {} revolutions", format_number(r.revolutions));
    return r;
  }
  if (const std::string leak = runaway_leak(s, q); !leak.empty()) {
    r.status = Status::lost_atoms;
    r.reason = leak;
    return r;
  }
  if (!e.steady) {
    r.status = Status::not_steady;
    r.reason = e.reason;
    return r;
  }
  const double per_sample = 1.0 / q.settings.samples_per_revolution;
  r.status = Status::ok;
  r.m_rev = e.mean;
  r.m_rev_half_width = e.half_width;
  const auto outlet =
      metrics::batch_means(r.sample_outlet_rate, e.start, kMaxBatches, q.settings.samples_per_revolution);
  r.m_rev_outlet = outlet.mean;
  r.m_rev_outlet_half_width = outlet.half_width;
  r.mass_flow = r.m_rev / period;
  const auto spec = simulated_design(q.design, q.settings);
  r.eta = r.m_rev / (q.material.bulk_density_estimate * free_area(spec) * spec.screw.pitch);
  r.ci_target_met = metrics::precise_enough(e, q.settings.ci_target) && e.batches >= q.settings.min_batches;
  if (!r.ci_target_met) {
    r.reason =
        fmt::format("the 95 % interval (±{:.1f} % from {} batches) misses the target ±{:.1f} % from {}",
                    100 * e.relative_half_width(), e.batches, 100 * q.settings.ci_target, q.settings.min_batches);
  }
  r.window_start_rev = static_cast<double>(e.start) * per_sample;
  r.window_end_rev = static_cast<double>(r.sample_rate.size()) * per_sample;
  double sum = 0;
  size_t count = 0;
  for (size_t i = e.start; i < s.inside_n.size(); ++i) sum += s.inside_n[i], ++count;
  r.particles = count ? sum / static_cast<double>(count) : 0;
  // Over the window, per revolution: particles out through the outlet, pushed into the screw
  // and lost through the walls (sample i ends at time[i]; the window starts after sample
  // start-1). The balance may dip below zero while counted particles wait for removal.
  const double window_revs = r.window_end_rev - r.window_start_rev;
  if (window_revs > 0 && !s.out_n.empty()) {
    const size_t last = std::min(s.out_n.size(), r.sample_rate.size()) - 1;
    const auto before = [&](const std::vector<double>& v) { return e.start > 0 ? v[e.start - 1] : 0.0; };
    r.outflow_particles_per_rev = (s.out_n[last] - before(s.out_n)) / window_revs;
    r.screw_particles_per_rev = (s.screw_n[last] - before(s.screw_n)) / window_revs;
    r.lost_particles_per_rev = std::max(0.0, s.lost_n[last] - before(s.lost_n)) / window_revs;
  }
  if (r.leak_share() > q.settings.max_leak_share) {
    r.status = Status::lost_atoms;
    r.reason = fmt::format(
        "per revolution {:.1f} particles left through the walls and {:.1f} were pushed into the screw: {:.1f} % of "
        "the {:.0f} through the outlet (at most {:.0f} %)",
        r.lost_particles_per_rev, r.screw_particles_per_rev, 100 * r.leak_share(), r.outflow_particles_per_rev,
        100 * q.settings.max_leak_share);
  }
  return r;
}

Location locate(const Request& q, const Context& c) {
  Location where;
  where.geometry = meshes_for(simulated_design(q.design, q.settings), c);
  where.run_folder = c.out / "runs" / core::content_hash(conveying_case(q, where.geometry).fingerprint());
  return where;
}

// The donor's state after its spin-up, run first (a whole evaluation at its stiffness) when
// it is missing. Its folder is named in the continued case.
fs::path donor_state(const Request& q, const Context& c) {
  const Request donor = donor_request(q);
  const fs::path state = locate(donor, c).run_folder / kSpunUp;
  if (fs::exists(state)) return state;
  if (c.say) {
    c.say(fmt::format("continued from stiffness x{}: running that evaluation first",
                      format_number(donor.settings.stiffness_scale)));
  }
  const Result ran = simulate(donor, c);
  if (!fs::exists(state)) {
    throw core::DesignError(fmt::format("the donor run {} ({}) left no {}: {}", ran.folder.string(),
                                        status_name(ran.status), kSpunUp, ran.reason));
  }
  return state;
}

Result simulate(const Request& q, const Context& c) {
  if (const auto problem = settings_problem(q.settings); !problem.empty()) throw core::InputError("--setting", problem);
  const auto start = std::chrono::steady_clock::now();
  const auto spec = simulated_design(q.design, q.settings);
  const fs::path geometry_dir = meshes_for(spec, c);
  dem::CaseWriter writer = conveying_case(q, geometry_dir);
  const std::string hash = core::content_hash(writer.fingerprint());
  const fs::path folder = c.out / "runs" / hash;
  std::string donor_hash;
  if (continued(q.settings)) {
    donor_hash = locate(donor_request(q), c).run_folder.filename().string();
    // A finished continued run needs no donor any more.
    if (!fs::exists(folder / kMetrics)) writer.state(kDonorState, donor_state(q, c));
  }

  dem::RunOptions run = c.run;
  // The step the engine reached, from its newest thermo line (it starts with the step): the
  // only progress there is while the channel fills, before the first sample.
  long step_reached = 0;
  run.on_progress = [&step_reached, outer = c.run.on_progress](double elapsed, const std::string& line) {
    if (!line.empty()) step_reached = std::strtol(line.c_str(), nullptr, 10);
    if (outer) outer(elapsed, line);
  };
  const long fill_steps = time_axis_start(q);
  bool stop_requested = false;
  double last_report = -1e9;
  run.on_resume = rewind_to_checkpoint;
  run.say = c.say;
  // Simulated revolutions per wall second in this process, for the ETA.
  double first_revolutions = -1, first_elapsed = 0;
  run.watch = [&](const fs::path& work_dir) {
    std::string why;
    if (!stop_requested && should_stop(work_dir, q, why)) {
      request_stop(work_dir, why);
      stop_requested = true;
      if (c.say) {
        c.say(fmt::format("stopping: {}", why == "precise"   ? "the interval is tight enough"
                                          : why == "leaking" ? "particles leak through the walls far beyond the limit"
                                                             : why));
      }
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (c.say && elapsed - last_report >= 15) {
      last_report = elapsed;
      const Result now = analyse(work_dir, q);
      if (now.sample_time.empty()) {  // no samples before the time axis starts
        if (continued(q.settings)) {
          c.say(fmt::format("  {:5.0f} s: relaxing after the step up from stiffness x{}, step {} of {}", elapsed,
                            format_number(q.settings.continue_from), std::min(step_reached, fill_steps), fill_steps));
          return;
        }
        const std::string spinup = spinup_description(q.settings);
        c.say(fmt::format("  {:5.0f} s: filling the channel, step {} of {} (pre-fill{})", elapsed,
                          std::min(step_reached, fill_steps), fill_steps, spinup.empty() ? "" : ", then " + spinup));
        return;
      }
      std::string estimate = "not steady yet";
      if (now.status == Status::ok) {
        estimate = fmt::format("m_rev {:.3f} ± {:.3f} g/rev", now.m_rev * 1e3, now.m_rev_half_width * 1e3);
      }
      const double particles = now.sample_particles.empty() ? 0 : now.sample_particles.back();
      if (first_revolutions < 0) first_revolutions = now.revolutions, first_elapsed = elapsed;
      const double rate =
          elapsed > first_elapsed ? (now.revolutions - first_revolutions) / (elapsed - first_elapsed) : 0;
      c.say(fmt::format("  {:5.0f} s: {:.2f} of at most {} revolutions, {:.0f} particles, {:.1f} g out, {}{}{}",
                        elapsed, now.revolutions, format_number(q.settings.max_revolutions), particles,
                        now.sample_out.empty() ? 0.0 : now.sample_out.back() * 1e3, estimate, eta_text(now, q, rate),
                        checkpoint_text(work_dir)));
    }
  };
  if (c.say)
    c.say(fmt::format("run {} ({} {}, {} rpm, seed {}, {})", folder.string(), q.material.name,
                      materials::shape_name(q.shape), format_number(q.rpm), q.seed,
                      params::fidelity_name(q.settings.fidelity)));
  const dem::RunResult ran = dem::run_case(writer, folder, run);
  if (ran.status == dem::RunStatus::interrupted) throw core::Interrupted{};

  Result r = analyse(ran.folder, q);
  if (!ran.ok()) {
    r.status = from_run(ran.status);
    r.reason = ran.message;
  }
  r.folder = ran.folder;
  r.reused = ran.reused;
  r.segments = ran.segments;
  r.engine_wall_s = ran.wall_s;
  r.total_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A finished run analysed again (its metrics were removed): the engine's time still counts.
  if (ran.reused) r.total_wall_s += ran.wall_s;
  if (ran.reused && fs::exists(ran.folder / kMetrics)) {
    // Finished and recorded before: the record (with the walls of the run that made it) stands.
    const json old = json::parse(core::read_text_file(ran.folder / kMetrics, "metrics"));
    r.engine_wall_s = old.value("engine_wall_s", r.engine_wall_s);
    r.total_wall_s = old.value("total_wall_s", r.total_wall_s);
    return r;
  }

  const auto engine = dem::probe_engine(c.run.engine);
  json seeds = {{"insertion", insertion_seed(q.seed)}, {"distribution", dem::seed_prime(100 * q.seed + 50)}};
  for (int round = 1; round <= kPrefillRounds; ++round) seeds["prefill"].push_back(prefill_seed(q.seed, round));
  json provenance = {
      {"command", c.command_line},
      {"created", iso_time_now()},
      {"engine",
       {{"path", c.run.engine.string()}, {"version", engine.version}, {"sources", dem::engine_source_hash()}}},
      {"ranks", c.run.ranks},
      {"fidelity", settings_json(q.settings)},
      {"material",
       {{"name", q.material.name},
        {"file", q.material.file.string()},
        {"hash", core::content_hash(materials::dump_material(q.material))}}},
      {"shape", std::string(materials::shape_name(q.shape))},
      {"rpm", q.rpm},
      {"seed", q.seed},
      {"seeds", seeds},
      {"hashes",
       {{"case", hash},
        {"section", core::content_hash(spec_text(spec))},
        {"design", core::content_hash(spec_text(q.design))}}},
      {"geometry", geometry_dir.string()},
      {"simulated_section", spec_text(spec)}};
  // The path a continued run took: its donor and the step up.
  if (continued(q.settings)) {
    const Relaxation relax = relaxation(q);
    provenance["continued_from"] = {
        {"case", donor_hash},
        {"stiffness_scale", q.settings.continue_from},
        {"relax_steps", relax.steps},
        {"relax_revolutions", static_cast<double>(relax.steps) * stepping(q).fill_dt / revolution_period(q.rpm)}};
  }
  // The stretches of engine time the run took: more than one when it went on from checkpoints.
  for (const auto& segment : ran.segments) {
    provenance["segments"].push_back({{"from_checkpoint", segment.from_checkpoint},
                                      {"wall_s", segment.wall_s},
                                      {"lost_wall_s", segment.lost_wall_s},
                                      {"ended", segment.ended}});
  }
  core::write_file_atomic(r.folder / "throughput.csv", series_csv(r, q.rpm));
  core::write_file_atomic(r.folder / "throughput.svg", series_svg(r, q));
  core::write_file_atomic(r.folder / "provenance.json", provenance.dump(2) + "\n");
  // Last: metrics.json marks the evaluation complete.
  json metrics = metrics_json(r, q);
  if (const auto diagnostics = diagnose(r.folder, q)) metrics["diagnostics"] = diagnostics_json(*diagnostics);
  core::write_file_atomic(r.folder / kMetrics, metrics.dump(2) + "\n");
  // The donor's state is the donor's own; the finished run does not need its copy.
  std::error_code ignored;
  fs::remove(r.folder / kDonorState, ignored);
  return r;
}

}  // namespace designer::conveying
