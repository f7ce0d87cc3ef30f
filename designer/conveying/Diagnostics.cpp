#include "designer/conveying/Diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "designer/conveying/Section.hpp"
#include "designer/params/FeedZoneSpec.hpp"

namespace designer::conveying {
namespace {

namespace fs = std::filesystem;

constexpr const char* kParticles = "particles_end.txt";
constexpr const char* kPairContacts = "pair_contacts_end.txt";
constexpr const char* kWallContacts = "wall_contacts_end.txt";

struct Particle {
  double x = 0, y = 0, z = 0, radius = 0, mass = 0;
};

// The rows of a LIGGGHTS text dump after its "ITEM: ATOMS" or "ITEM: ENTRIES" line.
std::vector<std::vector<double>> dump_rows(const fs::path& path) {
  std::vector<std::vector<double>> rows;
  std::ifstream in(path);
  std::string line;
  bool data = false;
  while (std::getline(in, line)) {
    if (line.starts_with("ITEM: ATOMS") || line.starts_with("ITEM: ENTRIES")) {
      data = true;
      continue;
    }
    if (!data || line.empty()) continue;
    std::istringstream words(line);
    std::vector<double> row;
    for (double v = 0; words >> v;) row.push_back(v);
    rows.push_back(std::move(row));
  }
  return rows;
}

// Which zone a point is in: above the filling zone's bore is the hopper and its throat.
Zone zone_of(double y, double z, const params::FeedZoneSpec& spec) {
  if (y > spec.barrel.d_z_max / 2) return Zone::hopper;
  if (z < spec.barrel.filling_length) return Zone::filling;
  if (z < params::cone_end(spec.barrel)) return Zone::cone;
  return Zone::bore;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  const double last = static_cast<double>(values.size() - 1);
  const auto k = static_cast<size_t>(std::min(last, std::floor(p * last + 0.5)));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(k), values.end());
  return values[k];
}

}  // namespace

std::string_view zone_name(Zone zone) {
  switch (zone) {
    case Zone::hopper:
      return "hopper";
    case Zone::filling:
      return "filling zone";
    case Zone::cone:
      return "cone";
    case Zone::bore:
      return "grooved bore";
  }
  return "?";
}

double Diagnostics::past_knee_share() const {
  long past = 0, all = 0;
  for (const auto& z : zones) past += z.past_knee, all += z.contacts + z.wall_contacts;
  return all > 0 ? static_cast<double>(past) / static_cast<double>(all) : 0.0;
}

std::optional<Diagnostics> diagnose(const fs::path& folder, const Request& q) {
  if (!fs::exists(folder / kParticles) || !fs::exists(folder / kPairContacts)) return std::nullopt;
  const auto spec = simulated_design(q.design, q.settings);
  // The knee's overlap F12/k11 does not depend on the stiffness scale (both scale with it).
  const double knee_pair = q.material.particle.f12 / q.material.particle.k11;
  const double knee_wall = q.material.wall.f12 / q.material.wall.k11;

  Diagnostics d;
  std::unordered_map<long, Particle> particles;
  for (const auto& row : dump_rows(folder / kParticles)) {  // id type x y z vx vy vz radius mass
    if (row.size() < 10) continue;
    const Particle p{row[2], row[3], row[4], row[8], row[9]};
    particles[static_cast<long>(row[0])] = p;
    ZoneState& zone = d.zones[static_cast<size_t>(zone_of(p.y, p.z, spec))];
    ++zone.particles;
    zone.mass_kg += p.mass;
    ++d.particles;
    d.mass_kg += p.mass;
  }

  std::array<std::vector<double>, 4> overlaps;
  // Pair contacts: x1 y1 z1 x2 y2 z2 id1 id2 0 overlap. A pair across two ranks is listed by
  // both (newton off): counted once.
  std::set<std::pair<long, long>> seen;
  for (const auto& row : dump_rows(folder / kPairContacts)) {
    if (row.size() < 10) continue;
    const long i = static_cast<long>(row[6]), j = static_cast<long>(row[7]);
    if (!seen.insert({std::min(i, j), std::max(i, j)}).second) continue;
    const auto a = particles.find(i), b = particles.find(j);
    if (a == particles.end() || b == particles.end()) continue;
    const Zone z = zone_of((row[1] + row[4]) / 2, (row[2] + row[5]) / 2, spec);
    ZoneState& zone = d.zones[static_cast<size_t>(z)];
    const double overlap = row[9];
    ++zone.contacts;
    overlaps[static_cast<size_t>(z)].push_back(overlap / (a->second.radius + b->second.radius));
    if (overlap > knee_pair) ++zone.past_knee;
    zone.largest_knee_ratio = std::max(zone.largest_knee_ratio, overlap / knee_pair);
  }
  // Wall contacts: contact point, particle position, mesh, triangle, particle id, overlap.
  for (const auto& row : dump_rows(folder / kWallContacts)) {
    if (row.size() < 10) continue;
    const Zone z = zone_of(row[4], row[5], spec);
    ZoneState& zone = d.zones[static_cast<size_t>(z)];
    const double overlap = row[9];
    ++zone.wall_contacts;
    if (overlap > knee_wall) ++zone.past_knee;
    zone.largest_knee_ratio = std::max(zone.largest_knee_ratio, overlap / knee_wall);
  }
  for (size_t i = 0; i < overlaps.size(); ++i) {
    const auto& v = overlaps[i];
    if (v.empty()) continue;
    double sum = 0;
    for (double x : v) sum += x;
    d.zones[i].mean_overlap = sum / static_cast<double>(v.size());
    d.zones[i].p99_overlap = percentile(v, 0.99);
  }

  // The filling zone's free volume: the annulus between its bore and the screw root, less
  // the flights' axial share.
  const double root = params::screw_root_diameter(spec);
  const double annulus = std::numbers::pi / 4 * (spec.barrel.d_z_max * spec.barrel.d_z_max - root * root);
  const double free_share = std::max(0.0, 1.0 - spec.screw.flights * spec.screw.flight_width / spec.screw.pitch);
  const double volume = annulus * free_share * spec.barrel.filling_length;
  if (volume > 0) d.filling_bulk_density = d.zone(Zone::filling).mass_kg / volume;
  return d;
}

nlohmann::json diagnostics_json(const Diagnostics& d) {
  nlohmann::json zones = nlohmann::json::object();
  for (const Zone z : kZones) {
    const ZoneState& s = d.zone(z);
    zones[std::string(zone_name(z))] = {{"particles", s.particles},
                                        {"mass_g", s.mass_kg * 1e3},
                                        {"contacts", s.contacts},
                                        {"wall_contacts", s.wall_contacts},
                                        {"mean_overlap_per_diameter", s.mean_overlap},
                                        {"p99_overlap_per_diameter", s.p99_overlap},
                                        {"past_knee", s.past_knee},
                                        {"largest_overlap_per_knee", s.largest_knee_ratio}};
  }
  return {{"particles", d.particles},
          {"mass_g", d.mass_kg * 1e3},
          {"filling_zone_bulk_density_kg_m3", d.filling_bulk_density},
          {"past_knee_share", d.past_knee_share()},
          {"zones", zones}};
}

}  // namespace designer::conveying
