#pragma once
// Fidelity presets: how much physics a simulation buys with wall time. The names are the
// one place they are defined; what each means for a kind of simulation is set beside that
// simulation (calibration: designer/calibrate/Calibration.cpp; conveying:
// designer/conveying/Settings.cpp) and recorded with every result.

#include <optional>
#include <string_view>

namespace designer::params {

enum class Fidelity {
  smoke,  ///< seconds: tests and CI; checks mechanics, not physics
  fast,   ///< minutes: the default
  paper,  ///< the published set-up: cluster jobs
};

[[nodiscard]] std::optional<Fidelity> parse_fidelity(std::string_view name);
[[nodiscard]] std::string_view fidelity_name(Fidelity fidelity);

}  // namespace designer::params
