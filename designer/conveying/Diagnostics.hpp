#pragma once
// What the bed looks like at the end of a conveying run's steady window, from the engine's
// dumps of every particle and every contact (templates/conveying.in, label done): per zone of
// the feed zone, the particles and their mass, how far the contacts overlap, and how many are
// past the contact law's knee; the filling zone's bulk density. These explain why m_rev and
// R move with the stiffness (docs/conveying.md, "Diagnostics").

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "designer/conveying/Request.hpp"

namespace designer::conveying {

/// The zones along the axis: the hopper and throat above the filling zone's bore, the filling
/// zone, the cone, and the grooved bore beyond it.
enum class Zone { hopper, filling, cone, bore };
inline constexpr std::array<Zone, 4> kZones = {Zone::hopper, Zone::filling, Zone::cone, Zone::bore};
[[nodiscard]] std::string_view zone_name(Zone zone);

struct ZoneState {
  long particles = 0;
  double mass_kg = 0;
  long contacts = 0;              ///< particle-particle contacts whose midpoint is in the zone
  double mean_overlap = 0;        ///< mean overlap / the pair's summed radii (its mean diameter)
  double p99_overlap = 0;         ///< 99th percentile of the same
  long past_knee = 0;             ///< contacts (pair and wall) whose overlap exceeds F12/k11
  long wall_contacts = 0;         ///< particle-wall contacts whose particle is in the zone
  double largest_knee_ratio = 0;  ///< largest overlap / (F12/k11), pair or wall
};

struct Diagnostics {
  std::array<ZoneState, 4> zones{};  ///< in kZones order
  long particles = 0;
  double mass_kg = 0;  ///< in the domain
  /// kg/m³: the filling zone's particle mass over its free volume (the bore's annulus less the
  /// flights' share): what the wider filling zone packs, against the loose bulk density.
  double filling_bulk_density = 0;
  [[nodiscard]] const ZoneState& zone(Zone z) const { return zones[static_cast<size_t>(z)]; }
  [[nodiscard]] double past_knee_share() const;  ///< of all contacts, pair and wall
};

/// The diagnostics of a run folder's end-of-run dumps, or nullopt when it has none (a run
/// recorded before the dumps existed, or one that ended without reaching them).
[[nodiscard]] std::optional<Diagnostics> diagnose(const std::filesystem::path& run_folder, const Request& request);

[[nodiscard]] nlohmann::json diagnostics_json(const Diagnostics& diagnostics);

}  // namespace designer::conveying
