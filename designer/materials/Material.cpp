#include "designer/materials/Material.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <optional>

#include "designer/core/Error.hpp"
#include "designer/core/Text.hpp"

#ifndef DESIGNER_SOURCE_DIR
#error "DESIGNER_SOURCE_DIR must name the repository (set by designer/materials/CMakeLists.txt)"
#endif

namespace designer::materials {
namespace {

namespace fs = std::filesystem;
using core::Issue;

constexpr double kMm = 1e-3;

// Reads values by dotted key and records every problem with the file's line numbers.
class Reader {
 public:
  Reader(const toml::table& root, std::string file) : root_(root), file_(std::move(file)) {}

  std::vector<Issue> issues;
  std::vector<std::string> keys_read;

  std::string text(std::string_view key) {
    const auto node = at(key);
    if (!node) return {};
    if (!node.is_string()) {
      issue(key, node, "wrong type: expected a string");
      return {};
    }
    return node.value_or(std::string());
  }

  /// A number in (lo, hi] or [lo, hi] depending on `lo_open`.
  double number(std::string_view key, double lo, double hi, bool lo_open = true) {
    const auto node = at(key);
    if (!node) return 0;
    const auto value = node.value<double>();
    if (!value || !(node.is_floating_point() || node.is_integer())) {
      issue(key, node, "wrong type: expected a number");
      return 0;
    }
    check_range(key, node, *value, lo, hi, lo_open);
    return *value;
  }

  std::vector<double> numbers(std::string_view key, size_t min_count, size_t max_count, double lo, double hi) {
    const auto node = at(key);
    if (!node) return {};
    const auto* array = node.as_array();
    if (array == nullptr || array->size() < min_count || array->size() > max_count) {
      issue(key, node,
            min_count == max_count
                ? fmt::format("wrong type: expected an array of {} numbers", min_count)
                : fmt::format("wrong type: expected an array of {} to {} numbers", min_count, max_count));
      return {};
    }
    std::vector<double> out;
    for (const auto& element : *array) {
      const auto value = element.value<double>();
      if (!value) {
        issue(key, node, "wrong type: expected numbers only");
        return {};
      }
      check_range(key, node, *value, lo, hi, true);
      out.push_back(*value);
    }
    return out;
  }

  void report(std::string_view key, std::string message) {
    const auto node = root_.at_path(key);
    issues.push_back({where(key, node ? node.node() : nullptr), std::move(message)});
  }

  const std::string& file() const { return file_; }

 private:
  toml::node_view<const toml::node> at(std::string_view key) {
    keys_read.emplace_back(key);
    auto node = root_.at_path(key);
    if (!node) issues.push_back({fmt::format("{}: {}", file_, key), "missing (every material file must give it)"});
    return node;
  }
  std::string where(std::string_view key, const toml::node* node) const {
    if (node == nullptr) return fmt::format("{}: {}", file_, key);
    return fmt::format("{}:{}: {}", file_, node->source().begin.line, key);
  }
  void issue(std::string_view key, toml::node_view<const toml::node> node, std::string message) {
    issues.push_back({where(key, node.node()), std::move(message)});
  }
  void check_range(std::string_view key, toml::node_view<const toml::node> node, double value, double lo, double hi,
                   bool lo_open) {
    const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) && value <= hi;
    if (!ok) {
      issue(key, node,
            fmt::format("= {}: must be in {}{}, {}]", core::format_number(value), lo_open ? "(" : "[",
                        core::format_number(lo), core::format_number(hi)));
    }
  }

  const toml::table& root_;
  std::string file_;
};

// Every key a file may contain; anything else is an unknown key (a typo must not be ignored).
bool is_known_section(std::string_view section) {
  static const std::vector<std::string_view> known{"solid", "shape", "contact", "target", "provenance"};
  return std::find(known.begin(), known.end(), section) != known.end();
}

void collect_keys(const toml::table& table, const std::string& prefix, std::vector<std::pair<std::string, int>>& out) {
  for (auto&& [key, node] : table) {
    const std::string full = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (full == "provenance") continue;
    if (const auto* sub = node.as_table()) {
      collect_keys(*sub, full, out);
    } else {
      out.emplace_back(full, static_cast<int>(node.source().begin.line));
    }
  }
}

CurvePoint curve_point(const std::vector<double>& xy) {
  if (xy.size() != 2) return {};
  return {xy[0] * kMm, xy[1]};
}

}  // namespace

std::string_view shape_name(Shape shape) {
  return shape == Shape::sphere ? "sphere" : "superquadric";
}

std::optional<Shape> parse_shape(std::string_view name) {
  for (const Shape shape : {Shape::sphere, Shape::superquadric}) {
    if (name == shape_name(shape)) return shape;
  }
  return std::nullopt;
}

double ContactLaw::k_max() const {
  return std::max({k11, k12(), k21(), k22()});
}

double superquadric_volume(const ParticleShape& shape, double scale) {
  // Barr's superquadric volume 2abc·ε1·ε2·B(ε1/2 + 1, ε1)·B(ε2/2, ε2/2) with ε1 = 2/n1
  // (the z exponent) and ε2 = 2/n2 (the xy exponent); n1 = n2 = 2 gives 4/3·π·abc.
  const double e1 = 2.0 / shape.blockiness[0];
  const double e2 = 2.0 / shape.blockiness[1];
  const double abc = shape.semi_axes[0] * shape.semi_axes[1] * shape.semi_axes[2] * scale * scale * scale;
  return 2.0 * abc * e1 * e2 * std::beta(e1 / 2.0 + 1.0, e1) * std::beta(e2 / 2.0, e2 / 2.0);
}

double particle_density(const Material& m, Shape shape) {
  return shape == Shape::sphere ? m.shape.sphere_density : m.solid.density;
}

// The sphere has the superquadric's volume, so both shapes share the volumes below.
double smallest_particle_mass(const Material& m, Shape shape) {
  const double scale = *std::min_element(m.shape.size_scales.begin(), m.shape.size_scales.end());
  return particle_density(m, shape) * superquadric_volume(m.shape, scale);
}

double mean_particle_mass(const Material& m, Shape shape) {
  // Mass fraction w_i of classes with particle mass m_i: number fraction ∝ w_i / m_i.
  double count = 0;
  for (size_t i = 0; i < m.shape.size_scales.size(); ++i) {
    count +=
        m.shape.mass_fractions[i] / (particle_density(m, shape) * superquadric_volume(m.shape, m.shape.size_scales[i]));
  }
  return 1.0 / count;
}

double contact_time(const Material& m, Shape shape, double mass_scale, bool below_knee) {
  const double k = below_knee ? std::max(m.particle.k_below_knee(), m.wall.k_below_knee())
                              : std::max(m.particle.k_max(), m.wall.k_max());
  const double reduced_mass = 0.5 * smallest_particle_mass(m, shape) * mass_scale;
  return std::numbers::pi * std::sqrt(reduced_mass / k);
}

Material load_material(const fs::path& path) {
  const std::string text = core::read_text_file(path, "material file");
  toml::table root;
  try {
    root = toml::parse(text, path.string());
  } catch (const toml::parse_error& e) {
    throw core::InputError(fmt::format("{}:{}", path.string(), e.source().begin.line),
                           fmt::format("not a valid TOML file: {}", e.description()));
  }
  Reader r(root, path.string());
  Material m;
  m.file = path;
  m.name = r.text("name");
  m.polymer = r.text("polymer");
  m.form = r.text("form");
  m.description = r.text("description");
  if (!m.name.empty() && m.name != path.stem().string()) {
    r.report("name", fmt::format("= \"{}\": must equal the file name \"{}\"", m.name, path.stem().string()));
  }
  if (!m.form.empty() && m.form != "virgin" && m.form != "regrind") {
    r.report("form", fmt::format("= \"{}\": must be \"virgin\" or \"regrind\"", m.form));
  }

  m.solid.density = r.number("solid.density_kg_m3", 100, 20000);
  m.solid.youngs_modulus = r.number("solid.youngs_modulus_mpa", 0, 1e6) * 1e6;
  m.solid.poissons_ratio = r.number("solid.poissons_ratio", 0, 0.5);

  const auto axes = r.numbers("shape.semi_axes_mm", 3, 3, 0, 100);
  if (axes.size() == 3) m.shape.semi_axes = {axes[0] * kMm, axes[1] * kMm, axes[2] * kMm};
  const auto blockiness = r.numbers("shape.blockiness", 2, 2, 0, 100);
  if (blockiness.size() == 2) {
    m.shape.blockiness = {blockiness[0], blockiness[1]};
    if (blockiness[0] < 2 || blockiness[1] < 2) r.report("shape.blockiness", "must both be >= 2 (LIGGGHTS' limit)");
  }
  m.shape.size_scales = r.numbers("shape.size_scales", 1, 10, 0, 10);
  m.shape.mass_fractions = r.numbers("shape.size_mass_fractions", 1, 10, 0, 1);
  if (!m.shape.size_scales.empty() && m.shape.size_scales.size() != m.shape.mass_fractions.size()) {
    r.report("shape.size_mass_fractions",
             fmt::format("must have one fraction per size scale ({})", m.shape.size_scales.size()));
  }
  double sum = 0;
  for (double w : m.shape.mass_fractions) sum += w;
  if (!m.shape.mass_fractions.empty() && std::abs(sum - 1.0) > 1e-6) {
    r.report("shape.size_mass_fractions", fmt::format("sum to {}: must sum to 1", core::format_number(sum)));
  }
  m.shape.sphere_diameter = r.number("shape.sphere_diameter_mm", 0, 100) * kMm;
  if (axes.size() == 3 && blockiness.size() == 2 && m.shape.sphere_diameter > 0) {
    const double d = std::cbrt(6.0 * superquadric_volume(m.shape, 1.0) / std::numbers::pi);
    if (std::abs(m.shape.sphere_diameter - d) > 0.005 * d) {
      r.report("shape.sphere_diameter_mm",
               fmt::format("= {}: must be the superquadric's volume-equivalent diameter {} mm (within 0.5 %)",
                           core::format_number(m.shape.sphere_diameter / kMm), core::format_number(d / kMm)));
    }
  }
  // At most the solid's: a lighter sphere stands for looser packing, a heavier one for nothing.
  m.shape.sphere_density = r.number("shape.sphere_density_kg_m3", 100, m.solid.density > 100 ? m.solid.density : 20000);

  m.particle.restitution = r.number("contact.particle.restitution", 0, 1);
  m.particle.friction = r.number("contact.particle.friction", 0, 10, false);
  m.particle.k11 = r.number("contact.particle.k11_n_per_m", 0, 1e12);
  m.particle.ratio = r.number("contact.particle.ratio", 0, 1e3);
  m.particle.f12 = r.number("contact.particle.f12_n", 0, 1e9);
  m.wall = m.particle;
  m.wall.restitution = r.number("contact.wall.restitution", 0, 1);
  m.wall.friction = r.number("contact.wall.friction", 0, 10, false);

  m.p12 = curve_point(r.numbers("target.p12_mm_n", 2, 2, 0, 1e9));
  m.p3 = curve_point(r.numbers("target.p3_mm_n", 2, 2, 0, 1e9));
  m.p12_new = curve_point(r.numbers("target.p12_new_mm_n", 2, 2, 0, 1e9));
  if (m.p3.travel > 0 && m.p12.travel >= m.p3.travel) {
    r.report("target.p3_mm_n", "must lie at a larger travel than target.p12_mm_n");
  }
  m.bulk_density_estimate = r.number("target.bulk_density_g_cm3", 0, 20) * 1e3;

  // Unknown keys and sections, and a provenance for every value.
  for (auto&& [key, node] : root) {
    if (node.is_table() && !is_known_section(key.str())) {
      r.report(key.str(), "unknown section (known: solid, shape, contact, target, provenance)");
    }
  }
  std::vector<std::pair<std::string, int>> present;
  collect_keys(root, "", present);
  const toml::table* provenance = root["provenance"].as_table();
  for (const auto& [key, line] : present) {
    if (key == "name" || key == "polymer" || key == "form" || key == "description") continue;
    if (std::find(r.keys_read.begin(), r.keys_read.end(), key) == r.keys_read.end()) {
      r.issues.push_back({fmt::format("{}:{}: {}", path.string(), line, key), "unknown key"});
      continue;
    }
    const auto* source = provenance ? provenance->get(key) : nullptr;
    const std::string said = source && source->is_string() ? source->value_or(std::string()) : std::string();
    static const std::vector<std::string_view> kinds{"published:", "derived:", "choice:", "calibrated:"};
    const bool tagged = std::any_of(kinds.begin(), kinds.end(), [&](auto kind) { return said.starts_with(kind); });
    if (!tagged) {
      r.issues.push_back({fmt::format("{}:{}: {}", path.string(), line, key),
                          "has no provenance: add [provenance] \"" + key +
                              "\" = \"published: ...\" (or derived:, choice:, calibrated:)"});
    } else {
      m.provenance[key] = said;
    }
  }
  if (!r.issues.empty()) throw core::InputError(std::move(r.issues));
  return m;
}

fs::path default_library() {
  if (const char* env = std::getenv("DESIGNER_MATERIALS"); env != nullptr && *env != '\0') return env;
  return fs::path(DESIGNER_SOURCE_DIR) / "materials";
}

std::vector<Material> load_library(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw core::InputError("materials", fmt::format("= {}: no such folder (set DESIGNER_MATERIALS)", folder.string()));
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<Material> out;
  std::vector<Issue> issues;
  for (const auto& file : files) {
    try {
      out.push_back(load_material(file));
    } catch (const core::InputError& e) {
      issues.insert(issues.end(), e.issues().begin(), e.issues().end());
    }
  }
  if (!issues.empty()) throw core::InputError(std::move(issues));
  return out;
}

Material find_material(const fs::path& folder, const std::string& name) {
  const fs::path file = folder / (name + ".toml");
  std::error_code ec;
  if (fs::exists(file, ec)) return load_material(file);
  std::string known;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.path().extension() == ".toml") known += (known.empty() ? "" : ", ") + entry.path().stem().string();
  }
  throw core::InputError("--material", fmt::format("= {}: unknown material (known in {}: {})", name, folder.string(),
                                                   known.empty() ? "none" : known));
}

std::string dump_material(const Material& m) {
  const auto n = [](double v) { return core::format_number(v); };
  const auto prov = [&](const std::string& key) {
    const auto it = m.provenance.find(key);
    return it == m.provenance.end() ? std::string("choice: (not given)") : it->second;
  };
  const auto list = [&](const std::vector<double>& values, double unit) {
    std::string out;
    for (double v : values) out += (out.empty() ? "" : ", ") + n(v / unit);
    return "[" + out + "]";
  };
  std::string out = fmt::format(
      "# {} {}: a designer material file (written by designer; layout as in materials/*.toml).\n"
      "# Units are in the key names; every value has its source in [provenance].\n\n",
      m.polymer, m.form);
  out += fmt::format("name = \"{}\"\npolymer = \"{}\"\nform = \"{}\"\ndescription = \"{}\"\n\n", m.name, m.polymer,
                     m.form, m.description);
  out += fmt::format("[solid]\ndensity_kg_m3 = {}\nyoungs_modulus_mpa = {}\npoissons_ratio = {}\n\n",
                     n(m.solid.density), n(m.solid.youngs_modulus / 1e6), n(m.solid.poissons_ratio));
  out += fmt::format(
      "[shape]\nsemi_axes_mm = [{}, {}, {}]\nblockiness = [{}, {}]\nsize_scales = {}\nsize_mass_fractions = {}\n"
      "sphere_diameter_mm = {}\nsphere_density_kg_m3 = {}\n\n",
      n(m.shape.semi_axes[0] / kMm), n(m.shape.semi_axes[1] / kMm), n(m.shape.semi_axes[2] / kMm),
      n(m.shape.blockiness[0]), n(m.shape.blockiness[1]), list(m.shape.size_scales, 1.0),
      list(m.shape.mass_fractions, 1.0), n(m.shape.sphere_diameter / kMm), n(m.shape.sphere_density));
  out += fmt::format(
      "[contact.particle]\nrestitution = {}\nfriction = {}\nk11_n_per_m = {}\nratio = {}\nf12_n = {}\n\n",
      n(m.particle.restitution), n(m.particle.friction), n(m.particle.k11), n(m.particle.ratio), n(m.particle.f12));
  out += fmt::format("[contact.wall]\nrestitution = {}\nfriction = {}\n\n", n(m.wall.restitution), n(m.wall.friction));
  out += fmt::format(
      "[target]\np12_mm_n = [{}, {}]\np3_mm_n = [{}, {}]\np12_new_mm_n = [{}, {}]\nbulk_density_g_cm3 = {}\n\n",
      n(m.p12.travel / kMm), n(m.p12.force), n(m.p3.travel / kMm), n(m.p3.force), n(m.p12_new.travel / kMm),
      n(m.p12_new.force), n(m.bulk_density_estimate / 1e3));
  out += "[provenance]\n";
  for (const char* key : {"solid.density_kg_m3",          "solid.youngs_modulus_mpa",  "solid.poissons_ratio",
                          "shape.semi_axes_mm",           "shape.blockiness",          "shape.size_scales",
                          "shape.size_mass_fractions",    "shape.sphere_diameter_mm",  "shape.sphere_density_kg_m3",
                          "contact.particle.restitution", "contact.particle.friction", "contact.particle.k11_n_per_m",
                          "contact.particle.ratio",       "contact.particle.f12_n",    "contact.wall.restitution",
                          "contact.wall.friction",        "target.p12_mm_n",           "target.p3_mm_n",
                          "target.p12_new_mm_n",          "target.bulk_density_g_cm3"}) {
    std::string value = prov(key);
    std::string escaped;
    for (char c : value) escaped += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
    out += fmt::format("\"{}\" = \"{}\"\n", key, escaped);
  }
  return out;
}

}  // namespace designer::materials
