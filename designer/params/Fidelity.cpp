#include "designer/params/Fidelity.hpp"

namespace designer::params {

std::optional<Fidelity> parse_fidelity(std::string_view name) {
  if (name == "smoke") return Fidelity::smoke;
  if (name == "fast") return Fidelity::fast;
  if (name == "paper") return Fidelity::paper;
  return std::nullopt;
}

std::string_view fidelity_name(Fidelity fidelity) {
  switch (fidelity) {
    case Fidelity::smoke:
      return "smoke";
    case Fidelity::fast:
      return "fast";
    case Fidelity::paper:
      return "paper";
  }
  return "fast";
}

}  // namespace designer::params
