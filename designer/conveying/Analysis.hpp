#pragma once
// What a run's throughput series says: the steady window, m_rev with its 95 % interval, the
// particles lost on the way, or why there is no number (a jam, leaks, no steady state). The
// same analysis decides, while the engine runs, when the run may stop.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "designer/conveying/Request.hpp"
#include "designer/dem/Runner.hpp"
#include "designer/metrics/SteadyState.hpp"

namespace designer::conveying {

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

/// The analysis of a finished or running case folder's throughput.txt (no engine needed).
[[nodiscard]] Result analyse(const std::filesystem::path& run_folder, const Request& request);

// For the conveying module's own files, not for other modules.
namespace detail {

/// Whether a line of throughput.txt is a sample (it starts with a number), not a title.
[[nodiscard]] bool is_sample_line(const std::string& line);

/// The stop rule, checked while the engine runs: true, with `why` ("precise", "jammed" or
/// "leaking"), when the interval is tight, nothing came out long after it should have, or
/// the run leaks beyond rescue.
[[nodiscard]] bool should_stop(const std::filesystem::path& work_dir, const Request& request, std::string& why);

/// Asks the engine to stop at its next sample (control.in), and records the samples the
/// decision was made on (stop.txt), so that the reported interval is the one that met the
/// target.
void request_stop(const std::filesystem::path& work_dir, const std::string& why);

}  // namespace detail
}  // namespace designer::conveying
