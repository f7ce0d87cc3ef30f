#include "designer/contact/TwoStageHysteresis.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace designer::contact {

TwoStageHysteresis TwoStageHysteresis::from_restitution(double k11, double ratio_k12, double f12, double e) {
  const double k12 = ratio_k12 * k11;
  return {k11, k12, k12 / (e * e), k11 / (e * e), f12};
}

std::vector<core::Issue> TwoStageHysteresis::validate() const {
  std::vector<core::Issue> issues;
  const auto positive = [&](const char* name, double value, const char* unit) {
    if (!(value > 0)) {  // also NaN; +inf is allowed (F12 = inf: one-stage Walton–Braun)
      issues.push_back({name, fmt::format("= {} {}: must be > 0", value, unit)});
    }
  };
  positive("k11", k11, "N/m");
  positive("k12", k12, "N/m");
  positive("k21", k21, "N/m");
  positive("k22", k22, "N/m");
  positive("F12", f12, "N");
  if (issues.empty()) {
    if (k21 < k12) issues.push_back({"k21", fmt::format("= {} N/m: must be >= k12 ({} N/m)", k21, k12)});
    if (k22 < k11) issues.push_back({"k22", fmt::format("= {} N/m: must be >= k11 ({} N/m)", k22, k11)});
  }
  return issues;
}

double TwoStageHysteresis::envelope(double delta) const {
  if (delta <= 0) return 0;
  const double knee = knee_overlap();
  return delta <= knee ? k11 * delta : f12 + k12 * (delta - knee);
}

double TwoStageHysteresis::force(double delta, double delta_max) const {
  if (delta <= 0) return 0;
  if (delta >= delta_max) return envelope(delta);
  const double f_max = envelope(delta_max);
  if (f_max <= f12) return std::max(0.0, f_max - k22 * (delta_max - delta));
  const double upper = f_max - k21 * (delta_max - delta);
  if (upper >= f12) return upper;
  const double delta_a = delta_max - (f_max - f12) / k21;
  return std::max(0.0, f12 - k22 * (delta_a - delta));
}

double TwoStageHysteresis::residual_overlap(double delta_max) const {
  const double f_max = envelope(delta_max);
  if (f_max <= f12) return delta_max - f_max / k22;
  const double delta_a = delta_max - (f_max - f12) / k21;
  return delta_a - f12 / k22;
}

double TwoStageHysteresis::loading_work(double delta_max) const {
  const double f_max = envelope(delta_max);
  if (f_max <= f12) return 0.5 * f_max * f_max / k11;
  return 0.5 * f12 * f12 / k11 + (f_max * f_max - f12 * f12) / (2 * k12);
}

double TwoStageHysteresis::unloading_work(double delta_max) const {
  const double f_max = envelope(delta_max);
  if (f_max <= f12) return 0.5 * f_max * f_max / k22;
  return (f_max * f_max - f12 * f12) / (2 * k21) + 0.5 * f12 * f12 / k22;
}

double TwoStageContact::update(double delta) {
  if (delta <= 0) {
    delta_max_ = 0;  // separated: no plastic memory into the next contact
    return 0;
  }
  delta_max_ = std::max(delta_max_, delta);
  return law_.force(delta, delta_max_);
}

}  // namespace designer::contact
