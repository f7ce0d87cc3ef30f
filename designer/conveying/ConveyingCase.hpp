#pragma once
// The LIGGGHTS case of one evaluation: templates/conveying.in with the generated vars.in
// (every number with a comment), materials.in, control.in and the section's meshes. The
// case's text names its run folder (runs/<hash>), so a change to any number or comment here
// re-runs every cached evaluation: tests/golden/conveying/ holds the text.

#include <filesystem>

#include "designer/conveying/Request.hpp"
#include "designer/dem/Case.hpp"

namespace designer::conveying {

/// The LIGGGHTS case of a request with its meshes from `geometry_dir` (tested as golden text).
[[nodiscard]] dem::CaseWriter conveying_case(const Request& request, const std::filesystem::path& geometry_dir);

// For the conveying module's own files, not for other modules.
namespace detail {

// Files of a run folder that designer and the template share.
constexpr const char* kSeries = "throughput.txt";
constexpr const char* kControl = "control.in";
constexpr const char* kSpunUp = "spunup.restart";     ///< a fresh run's state after its spin-up
constexpr const char* kDonorState = "donor.restart";  ///< a continued run's copy of its donor's
constexpr const char* kStopRecord = "stop.txt";       ///< "<samples> <reason>": what the stop rule saw

/// Even: each round settles for half a sample, and the samples must start on a multiple of
/// the sample's steps (fix print writes on those).
constexpr int kPrefillRounds = 6;
static_assert(kPrefillRounds % 2 == 0);

[[nodiscard]] inline double revolution_period(double rpm) {
  return 60.0 / rpm;
}

// LIGGGHTS seeds of one replicate (primes > 10000, all derived from --seed; the material
// block derives its template and distribution seeds the same way).
[[nodiscard]] int insertion_seed(int seed);
[[nodiscard]] int prefill_seed(int seed, int round);

// Time step: the fraction of the contact time of the stiffest spring at the scaled
// stiffness, rounded down so that a whole number of steps makes one sample.
struct Stepping {
  double dt = 0;             ///< s, on the time axis
  int chunk_steps = 0;       ///< steps per sample on the time axis
  double fill_dt = 0;        ///< s, of the pre-fill and the spin-up
  int fill_chunk_steps = 0;  ///< steps of one sample's time at fill_dt (even: two settling rounds)
};
[[nodiscard]] Stepping stepping(const Request& request);

// A continued run goes on from its donor's step count after the donor's spin-up. It relaxes
// for its turns at the fill's step, padded so that its time axis starts on a multiple of its
// own sample (fix print writes on those).
struct Relaxation {
  long from_step = 0;  ///< the donor's step at its spin-up's end
  long steps = 0;
};
[[nodiscard]] Relaxation relaxation(const Request& request);

/// The step at which the time axis starts: after the pre-fill and spin-up, or after a
/// continued run's relaxation.
[[nodiscard]] long time_axis_start(const Request& request);

}  // namespace detail
}  // namespace designer::conveying
