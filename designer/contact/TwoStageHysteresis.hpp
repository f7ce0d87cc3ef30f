#pragma once
// The two-stage elastic-plastic hysteresis law of Thieleke & Bonten 2021 (doi:10.3390/
// polym13101540, §4), as formalised in docs/physics.md §4: Walton–Braun with a knee.
//
//   loading envelope   F = k11 δ                   for δ <= δ12 = F12 / k11
//                      F = F12 + k12 (δ − δ12)     beyond
//   unloading from δmax (Fmax = envelope(δmax)):
//     while F >= F12   F = Fmax − k21 (δmax − δ)   (upper branch)
//     below F12        F = F12 − k22 (δa − δ)      (δa: where the upper branch reaches F12)
//     if Fmax <= F12   one branch with k22 from (δmax, Fmax)
//   F >= 0 always (no adhesion); reloading retraces the unloading line up to δmax and then
//   follows the envelope; separation resets δmax (no plastic memory between contacts).
//
// With k21 = k12 / e² and k22 = k11 / e² a load–unload cycle returns exactly e² of the work,
// i.e. restitution e for every δmax. This is the reference that the LIGGGHTS model, the
// calibration and the report plots are checked against.

#include <vector>

#include "designer/core/Error.hpp"

namespace designer::contact {

struct TwoStageHysteresis {
  double k11 = 0;  ///< N/m, first loading stiffness
  double k12 = 0;  ///< N/m, second loading stiffness (beyond the knee)
  double k21 = 0;  ///< N/m, unloading stiffness above the knee force
  double k22 = 0;  ///< N/m, unloading stiffness below the knee force
  double f12 = 0;  ///< N, knee force (F12 → ∞: one-stage Walton–Braun)

  /// The paper's parameterisation: k12 = r k11, k21 = k12 / e², k22 = k11 / e².
  [[nodiscard]] static TwoStageHysteresis from_restitution(double k11, double ratio_k12, double f12, double e);

  /// Every inconsistency, named: negative or zero stiffness or force, k21 < k12, k22 < k11
  /// (unloading softer than loading would create energy).
  [[nodiscard]] std::vector<core::Issue> validate() const;

  /// m, overlap at the knee.
  [[nodiscard]] double knee_overlap() const { return f12 / k11; }

  /// N, loading envelope at overlap δ (m).
  [[nodiscard]] double envelope(double delta) const;

  /// N, force at overlap δ after a largest overlap δmax >= δ in this contact.
  [[nodiscard]] double force(double delta, double delta_max) const;

  /// m, overlap at which the force reaches zero on unloading from δmax (plastic set).
  [[nodiscard]] double residual_overlap(double delta_max) const;

  /// J, work done on the contact loading from 0 to δmax (area under the envelope).
  [[nodiscard]] double loading_work(double delta_max) const;

  /// J, work given back unloading from δmax to separation.
  [[nodiscard]] double unloading_work(double delta_max) const;
};

/// One contact's history: δmax, reset on separation.
class TwoStageContact {
 public:
  explicit TwoStageContact(TwoStageHysteresis law) : law_(law) {}

  /// N, force for the new overlap δ (m); δ <= 0 means separated.
  double update(double delta);

  [[nodiscard]] double delta_max() const noexcept { return delta_max_; }

 private:
  TwoStageHysteresis law_;
  double delta_max_ = 0;
};

}  // namespace designer::contact
