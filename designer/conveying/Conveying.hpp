#pragma once
// One conveying evaluation: a design, a material, a shape, a screw speed and a seed in, the
// specific throughput m_rev with its 95 % confidence interval (or the reason there is none)
// out. The stages run one way and each is cached by the hash of its inputs:
//   design -> simulated section (fidelity cuts) -> meshes (geometry/<hash>/)
//          -> LIGGGHTS case (templates/conveying.in) -> run (runs/<hash>/, stopped early
//             once the interval is tight) -> throughput series -> steady state -> metrics.
// docs/conveying.md describes the set-up and every fidelity choice.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "designer/dem/Runner.hpp"
#include "designer/materials/Material.hpp"
#include "designer/metrics/SteadyState.hpp"
#include "designer/params/FeedZoneSpec.hpp"
#include "designer/params/Fidelity.hpp"

namespace designer::conveying {

/// What a fidelity means for a conveying simulation (the one place; recorded with results).
struct Settings {
  params::Fidelity fidelity = params::Fidelity::fast;
  /// m, the section ends this far downstream of the cone (grooves then run to the outlet);
  /// negative: the design's own barrel and screw length.
  double section_beyond_cone = -1;
  double hopper_height = -1;   ///< m, funnel height (the stream keeps it full); negative: the design's
  double filling_length = -1;  ///< m, filling-zone length; negative: the design's
  int points_per_circle = 0;   ///< mesh refinement on curved faces; 0: the design's
  double stiffness_scale = 1;  ///< factor on k11 and F12 (dt grows with 1/sqrt of it)
  double dt_fraction = 0.05;   ///< time step as a fraction of the contact time
  /// 1: the contact time is that of the stiffest spring below the knee (k11, k22), and a
  /// contact that passes the knee stops the run (the engine's kneeGuard); 0: the law's
  /// stiffest spring (k21). At stiff rungs the knee force is far above the feed zone's forces.
  int below_knee_step = 0;
  /// Continuation in stiffness (docs/conveying.md): > 0 starts the run from the state after
  /// the spin-up of the same run at this softer stiffness_scale (its donor), instead of
  /// filling and spinning up at this one; 0 runs from scratch.
  double continue_from = 0;
  /// A continued run's turns at its own stiffness before its time axis starts.
  double relax_revolutions = 1;
  int samples_per_revolution = 4;
  double min_revolutions = 4;   ///< never stop before
  double max_revolutions = 32;  ///< stop here at the latest (the paper: 32 = 19.2 s at 100 rpm)
  double ci_target = 0.03;      ///< stop once the 95 % half-width is below this fraction of m_rev
  int min_batches = 5;          ///< ... from at least this many one-revolution batches
  double jam_revolutions = 10;  ///< nothing out after this many revolutions: jammed
  /// Turns of the screw at spinup_speed_factor x the speed after the pre-fill, before the
  /// time axis starts: they fill and compact the channel and the cone in fewer steps than
  /// the same turns at the real speed (m_rev does not depend on the speed; docs/conveying.md).
  double spinup_revolutions = 0;
  double spinup_speed_factor = 2;
  /// Particles leaving other than through the outlet (pressed through a wall, or through a
  /// flight into the screw), as a share of those through it, above which the evaluation
  /// is "lost atoms", not a number: softened contacts let the odd particle through.
  double max_leak_share = 0.02;
  /// Settings changed from the preset by name (apply_setting), as given: recorded with the
  /// result, so that a run with one simplification undone says so.
  std::vector<std::string> changed;
};

[[nodiscard]] Settings settings_for(params::Fidelity fidelity);

/// Changes one setting of a preset: "name=value", or "name=paper" for the paper preset's
/// value. It is how one simplification of `fast` is measured against `paper` on the same
/// design (docs/conveying.md). Only settings that change the LIGGGHTS case can be changed,
/// so a changed run never re-uses a run folder of the preset. Returns what is wrong (the
/// names or the range allowed), or an empty string.
[[nodiscard]] std::string apply_setting(Settings& settings, const std::string& assignment);

/// What is wrong with a combination of settings (each one in its range), or an empty string:
/// a continuation must start from a softer stiffness than the run's own.
[[nodiscard]] std::string settings_problem(const Settings& settings);

/// Whether a run at these settings goes on from a donor's state.
[[nodiscard]] bool continued(const Settings& settings);

/// The settings changed from the preset, "a=1, b=paper"; empty when none were.
[[nodiscard]] std::string changed_description(const Settings& settings);

/// Why R from runs at these settings reads too close to 1, or an empty string. With contacts
/// much softer than the calibrated ones, both materials are squeezed to a similar packing in
/// the cone and the grooves, so the regrind's deficit shrinks: in the standard 38 mm feed zone
/// R was 0.96 at `fast`'s stiffness and 0.74 / 0.71 at 8 / 16 x it (docs/conveying.md). m_rev
/// of each material is biased too, but R is what a design is chosen by.
[[nodiscard]] std::string r_bias_caveat(const Settings& settings);

/// "name=value" for each setting apply_setting knows, with its allowed range and meaning.
[[nodiscard]] std::vector<std::string> setting_help();

/// The default limit of one run's engine time (over all its resumed segments): far beyond a
/// normal run at these settings (its revolution limit ends it), so that only a hung engine
/// meets it. It grows with the steps per revolution that the stiffness and the step need.
[[nodiscard]] double default_timeout_s(const Settings& settings);

/// The spin-up in words, "3 turns at 2 x the speed"; empty when the settings have none.
[[nodiscard]] std::string spinup_description(const Settings& settings);

/// The design as simulated at these settings (a shorter section, a lower hopper).
[[nodiscard]] params::FeedZoneSpec simulated_design(const params::FeedZoneSpec& design, const Settings& settings);

struct Request {
  params::FeedZoneSpec design;
  materials::Material material;
  materials::Shape shape = materials::Shape::sphere;
  Settings settings;
  double rpm = 100;
  int seed = 1;
};

/// The run a continued request starts from: the same request at the donor's stiffness, from
/// scratch.
[[nodiscard]] Request donor_request(const Request& request);

/// Where and how evaluations run.
struct Context {
  std::filesystem::path out;                    ///< results/<study>: geometry/ and runs/ live here
  dem::RunOptions run;                          ///< engine, ranks, timeout
  std::string command_line;                     ///< for provenance.json
  std::function<void(const std::string&)> say;  ///< progress lines for the user
};

/// How an evaluation ended. Only `ok` carries a number.
enum class Status { ok, not_steady, jammed, lost_atoms, failed, interrupted };
[[nodiscard]] std::string_view status_name(Status status);

struct Result {
  Status status = Status::failed;
  std::string reason;           ///< why not ok (or a note, e.g. the interval target was not reached)
  double m_rev = 0;             ///< kg per revolution (mean over the steady window)
  double m_rev_half_width = 0;  ///< kg, 95 % confidence half-width
  double mass_flow = 0;         ///< kg/s
  double eta = 0;               ///< conveying efficiency m_rev / (rho_bulk A_free lead)
  bool ci_target_met = false;
  double simulated_time = 0;  ///< s
  double revolutions = 0;
  double window_start_rev = 0, window_end_rev = 0;
  double particles = 0;                  ///< mean number in the domain over the window
  double outflow_particles_per_rev = 0;  ///< over the window
  /// Over the window: particles pushed through a flight into the screw and removed there
  /// (softened contacts let a flight pass over a particle wedged in a groove).
  double screw_particles_per_rev = 0;
  double lost_particles_per_rev = 0;  ///< over the window: particles pressed out through a wall
  /// Particles lost through walls or into the screw per particle through the outlet.
  [[nodiscard]] double leak_share() const {
    return outflow_particles_per_rev > 0
               ? (lost_particles_per_rev + screw_particles_per_rev) / outflow_particles_per_rev
               : 0.0;
  }
  double spinup_revolutions = 0;       ///< turns of the spin-up before the time axis (at its speed)
  double particle_steps = 0;           ///< sum over the run (spin-up included) of particles x steps
  double engine_wall_s = 0;            ///< the LIGGGHTS run
  double total_wall_s = 0;             ///< this evaluation, geometry and analysis included
  bool reused = false;                 ///< the run had finished before
  std::vector<dem::Segment> segments;  ///< the stretches of engine time (several when resumed)
  /// What m_rev is the mean of: "section flux" (the channel's mean axial mass flux) or
  /// "outlet" (the mass counted through the outlet; runs recorded before 2026-12-21).
  std::string rate_source;
  [[nodiscard]] bool from_section_flux() const { return rate_source == kSectionFlux; }
  static constexpr const char* kSectionFlux = "section flux";
  /// The outlet's count over the same window (batch means), the check beside the section
  /// flux: in steady state both measure the same flow.
  double m_rev_outlet = 0, m_rev_outlet_half_width = 0;
  metrics::SteadyEstimate estimate;
  std::vector<double> sample_time, sample_out, sample_rate;  ///< series (s, kg, kg/rev per sample)
  std::vector<double> sample_outlet_rate;                    ///< kg/rev through the outlet per sample
  std::vector<double> sample_particles;                      ///< particles in the domain per sample
  std::filesystem::path folder;                              ///< the run folder
};

/// Where an evaluation's results live: its section's meshes (built here if missing) and its
/// run folder, named by the hash of the case. A sweep plans with this and later finds the
/// result that `designer simulate` (local or on a cluster node) wrote there.
struct Location {
  std::filesystem::path geometry;    ///< <out>/geometry/<section hash>/
  std::filesystem::path run_folder;  ///< <out>/runs/<case hash>/
};
[[nodiscard]] Location locate(const Request& request, const Context& context);

/// Runs (or re-uses) one evaluation and writes into its run folder: throughput.csv,
/// throughput.svg, metrics.json, provenance.json (each written atomically). Throws
/// core::Interrupted on Ctrl-C and core::DesignError when the geometry cannot be built.
[[nodiscard]] Result simulate(const Request& request, const Context& context);

/// The LIGGGHTS case of a request with its meshes from `geometry_dir` (tested as golden text).
[[nodiscard]] dem::CaseWriter conveying_case(const Request& request, const std::filesystem::path& geometry_dir);

/// Free cross-section of the nominal bore, m²: the annulus between root and bore less the
/// flights' axial share, plus the grooves' cross-section when they reach the section's end
/// (the outlet). eta's denominator, with the loose bulk density and the lead.
[[nodiscard]] double free_area(const params::FeedZoneSpec& design);

/// The analysis of a finished or running case folder's throughput.txt (no engine needed).
[[nodiscard]] Result analyse(const std::filesystem::path& run_folder, const Request& request);

}  // namespace designer::conveying
