#include "designer/conveying/Request.hpp"

#include "designer/core/Text.hpp"

namespace designer::conveying {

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
    donor.settings.changed.push_back("stiffness_scale=" + core::format_number(donor.settings.stiffness_scale));
  }
  return donor;
}

}  // namespace designer::conveying
