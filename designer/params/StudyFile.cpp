#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <regex>

#include "designer/core/Text.hpp"
#include "designer/params/Parameters.hpp"
#include "designer/params/Range.hpp"
#include "designer/params/Study.hpp"
#include "designer/params/Validate.hpp"

namespace designer::params {
namespace {

using core::Issue;

class Loader {
 public:
  Loader(Study& study, std::string file) : study_(study), file_(std::move(file)) {}

  void load(const toml::table& root) {
    for (auto&& [key, node] : root) {
      const std::string name(key.str());
      if (name == "study") {
        load_study_table(node);
      } else if (name == "sweep") {
        if (expect_table(node, name)) load_sweep(*node.as_table(), "");
      } else if (name == "barrel" || name == "hopper" || name == "screw" || name == "mesh") {
        if (expect_table(node, name)) load_geometry(*node.as_table(), name);
      } else {
        issue(node, name, "unknown section (known: study, barrel, hopper, screw, mesh, sweep)");
      }
    }
  }

  std::vector<Issue> issues;

 private:
  std::string where(const toml::node& node, std::string_view key) const {
    return fmt::format("{}:{}: {}", file_, node.source().begin.line, key);
  }
  void issue(const toml::node& node, std::string_view key, std::string message) {
    issues.push_back({where(node, key), std::move(message)});
  }
  bool expect_table(const toml::node& node, std::string_view key) {
    if (node.is_table()) return true;
    issue(node, key, "wrong type: expected a table");
    return false;
  }

  void load_study_table(const toml::node& node) {
    if (!expect_table(node, "study")) return;
    for (auto&& [key, value] : *node.as_table()) {
      const std::string full = "study." + std::string(key.str());
      if (key.str() == "name") {
        if (!value.is_string()) {
          issue(value, full, "wrong type: expected a string");
          continue;
        }
        const std::string name = value.value_or(std::string());
        if (!std::regex_match(name, std::regex("[a-z0-9][a-z0-9_-]{0,63}"))) {
          issue(value, full,
                fmt::format("= \"{}\": must be 1-64 characters of a-z, 0-9, _ and -, starting "
                            "with a letter or digit (it names the results folder)",
                            name));
        }
        study_.name = name;
      } else if (key.str() == "description") {
        if (!value.is_string()) issue(value, full, "wrong type: expected a string");
        study_.description = value.value_or(std::string());
      } else if (key.str() == "materials") {
        const auto* array = value.as_array();
        if (array == nullptr || array->empty()) {
          issue(value, full,
                "wrong type: expected a list of material names, e.g. [\"pe-hd-virgin\", \"pe-hd-regrind\"]");
          continue;
        }
        study_.materials.clear();
        for (const auto& element : *array) {
          const auto material = element.value<std::string>();
          if (!material || !std::regex_match(*material, std::regex("[a-z0-9][a-z0-9_-]{0,63}"))) {
            issue(element, full, "each entry must be a material name of a-z, 0-9, _ and - (see designer materials)");
            continue;
          }
          if (std::find(study_.materials.begin(), study_.materials.end(), *material) != study_.materials.end()) {
            issue(element, full, fmt::format("= \"{}\": listed twice", *material));
            continue;
          }
          study_.materials.push_back(*material);
        }
      } else if (key.str() == "speeds_rpm") {
        const auto* array = value.as_array();
        if (array == nullptr || array->empty()) {
          issue(value, full, "wrong type: expected a list of screw speeds in 1/min, e.g. [50, 100, 150]");
          continue;
        }
        study_.speeds_rpm.clear();
        for (const auto& element : *array) {
          const auto speed = element.value<double>();
          if (!speed) {
            issue(element, full, "wrong type: each entry must be a screw speed in 1/min");
            continue;
          }
          if (!(*speed >= kRpmMin && *speed <= kRpmMax)) {
            issue(element, full,
                  fmt::format("= {}: must be in {}..{} 1/min", core::format_number(*speed),
                              core::format_number(kRpmMin), core::format_number(kRpmMax)));
            continue;
          }
          if (std::find(study_.speeds_rpm.begin(), study_.speeds_rpm.end(), *speed) != study_.speeds_rpm.end()) {
            issue(element, full, fmt::format("= {}: listed twice", core::format_number(*speed)));
            continue;
          }
          study_.speeds_rpm.push_back(*speed);
        }
        std::sort(study_.speeds_rpm.begin(), study_.speeds_rpm.end());
      } else {
        issue(value, full, "unknown key (known: name, description, materials, speeds_rpm)");
      }
    }
  }

  void load_geometry(const toml::table& table, const std::string& prefix) {
    for (auto&& [key, node] : table) {
      const std::string full = prefix + "." + std::string(key.str());
      if (node.is_table()) {
        load_geometry(*node.as_table(), full);
        continue;
      }
      const ParameterInfo* info = find_parameter(full);
      if (info == nullptr) {
        issue(node, full, unknown_key_message(full));
        continue;
      }
      if (auto value = number_of(node, *info, full)) {
        info->set(study_.geometry, *value);
        study_.origin[full] = fmt::format("{}:{}", file_, node.source().begin.line);
      }
    }
  }

  void load_sweep(const toml::table& table, const std::string& prefix) {
    for (auto&& [key, node] : table) {
      const std::string full = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
      if (node.is_table()) {
        load_sweep(*node.as_table(), full);
        continue;
      }
      const ParameterInfo* info = find_parameter(full);
      const std::string label = "sweep." + full;
      if (info == nullptr) {
        issue(node, label, unknown_key_message(full));
        continue;
      }
      SweepAxis axis{full, {}};
      if (node.is_string()) {
        try {
          axis.values = parse_range(node.value_or(std::string()), where(node, label));
        } catch (const core::InputError& error) {
          issues.insert(issues.end(), error.issues().begin(), error.issues().end());
          continue;
        }
      } else if (const auto* array = node.as_array()) {
        for (const auto& element : *array) {
          if (auto value = number_of(element, *info, label)) axis.values.push_back(*value);
        }
      } else {
        issue(node, label, "wrong type: expected an array of values or a range string like \"5:15:2.5\"");
        continue;
      }
      if (axis.values.empty()) {
        issue(node, label, "must list at least one value");
        continue;
      }
      study_.origin[label] = fmt::format("{}:{}", file_, node.source().begin.line);
      study_.sweep.push_back(std::move(axis));
    }
  }

  std::optional<double> number_of(const toml::node& node, const ParameterInfo& info, const std::string& key) {
    switch (info.type) {
      case ParameterType::flag:
        if (node.is_boolean()) return node.value_or(false) ? 1.0 : 0.0;
        issue(node, key, "wrong type: expected true or false");
        return std::nullopt;
      case ParameterType::count:
        if (node.is_integer()) return static_cast<double>(node.value_or<int64_t>(0));
        issue(node, key, "wrong type: expected an integer");
        return std::nullopt;
      default:
        if (node.is_integer() || node.is_floating_point()) return node.value_or(std::nan(""));
        issue(node, key, "wrong type: expected a number");
        return std::nullopt;
    }
  }

  static std::string unknown_key_message(const std::string& key) {
    // Name the keys of the same section, which is where a typo usually is.
    const auto dot = key.rfind('.');
    const std::string section = key.substr(0, dot + 1);
    std::string known;
    for (const auto& info : geometry_parameters()) {
      if (info.key.starts_with(section) && info.key.substr(section.size()).find('.') == std::string_view::npos) {
        if (!known.empty()) known += ", ";
        known += info.key.substr(section.size());
      }
    }
    if (known.empty()) return "unknown key";
    return fmt::format("unknown key (known in {}: {})", section.substr(0, section.size() - 1), known);
  }

  Study& study_;
  std::string file_;
};

std::string toml_quote(std::string_view text) {
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    if (c == '\n') {
      quoted += "\\n";
      continue;
    }
    quoted += c;
  }
  return quoted + "\"";
}

std::string point_label(const std::vector<SweepAxis>& axes, const std::vector<size_t>& index) {
  std::string label;
  for (size_t a = 0; a < axes.size(); ++a) {
    const auto* info = find_parameter(axes[a].key);
    const auto dot = axes[a].key.rfind('.');
    if (!label.empty()) label += ',';
    label += axes[a].key.substr(dot + 1) + "=" + format_value(*info, axes[a].values[index[a]]);
  }
  return label.empty() ? "base" : label;
}

}  // namespace

Study load_study(const std::filesystem::path& path) {
  const std::string text = core::read_text_file(path, "--study");
  Study study;
  toml::table root;
  try {
    root = toml::parse(text, path.string());
  } catch (const toml::parse_error& error) {
    throw core::InputError(fmt::format("{}:{}", path.string(), error.source().begin.line),
                           fmt::format("TOML syntax error: {}", error.description()));
  }
  Loader loader(study, path.string());
  loader.load(root);
  if (!loader.issues.empty()) throw core::InputError(std::move(loader.issues));
  return study;
}

void set_parameter(Study& study, std::string_view key, std::string_view text, std::string_view where,
                   std::vector<Issue>& issues) {
  const ParameterInfo* info = resolve_parameter(key);
  if (info == nullptr) {
    issues.push_back({std::string(where), unresolved_message(key)});
    return;
  }
  key = info->key;  // the canonical name, for the record and the sweep axis it replaces
  if (auto value = parse_value(*info, text, where, issues)) {
    info->set(study.geometry, *value);
    study.origin[std::string(key)] = std::string(where);
    // A flag overrides the file, including a sweep over the same key.
    std::erase_if(study.sweep, [&](const SweepAxis& axis) { return axis.key == key; });
  }
}

std::vector<DesignPoint> design_points(const Study& study) {
  std::vector<DesignPoint> points;
  std::vector<size_t> index(study.sweep.size(), 0);
  for (;;) {
    DesignPoint point{point_label(study.sweep, index), study.geometry};
    for (size_t a = 0; a < study.sweep.size(); ++a) {
      find_parameter(study.sweep[a].key)->set(point.spec, study.sweep[a].values[index[a]]);
    }
    points.push_back(std::move(point));
    size_t a = study.sweep.size();
    while (a > 0) {
      --a;
      if (++index[a] < study.sweep[a].values.size()) break;
      index[a] = 0;
      if (a == 0) return points;
    }
    if (study.sweep.empty()) return points;
  }
}

std::vector<Issue> validate_study(const Study& study) {
  std::vector<Issue> issues;
  const auto points = design_points(study);
  for (const auto& point : points) {
    for (auto issue : validate(point.spec)) {
      const auto origin = study.origin.find(issue.where);
      const auto sweep_origin = study.origin.find("sweep." + issue.where);
      std::string prefix;
      if (points.size() > 1) prefix = fmt::format("[design point {}] ", point.label);
      if (sweep_origin != study.origin.end() && points.size() > 1) {
        issue.where = fmt::format("{}{}: {}", prefix, sweep_origin->second, issue.where);
      } else if (origin != study.origin.end()) {
        issue.where = fmt::format("{}{}: {}", prefix, origin->second, issue.where);
      } else {
        issue.where = prefix + issue.where + " (default)";
      }
      if (std::find_if(issues.begin(), issues.end(),
                       [&](const Issue& known) { return known.to_string() == issue.to_string(); }) == issues.end()) {
        issues.push_back(std::move(issue));
      }
    }
  }
  return issues;
}

std::string dump_study(const Study& study) {
  std::string out = "# designer study, canonical form: every parameter with its value.\n";
  out += fmt::format("\n[study]\nname = {}\n", toml_quote(study.name));
  if (!study.description.empty()) out += fmt::format("description = {}\n", toml_quote(study.description));
  std::string materials;
  for (const auto& material : study.materials) materials += (materials.empty() ? "" : ", ") + toml_quote(material);
  out += fmt::format("materials = [{}]\n", materials);
  // Only when set: the dump is part of evaluation and journal identities, which a study
  // without speeds keeps.
  if (!study.speeds_rpm.empty()) {
    std::string speeds;
    for (double v : study.speeds_rpm) speeds += (speeds.empty() ? "" : ", ") + core::format_number(v);
    out += fmt::format("speeds_rpm = [{}]\n", speeds);
  }
  std::string section;
  for (const auto& info : geometry_parameters()) {
    if (info.key == kFillingExtraDepthKey && info.get(study.geometry) == 0) continue;  // only when set
    const auto dot = info.key.rfind('.');
    const std::string this_section(info.key.substr(0, dot));
    if (this_section != section) {
      section = this_section;
      out += fmt::format("\n[{}]\n", section);
    }
    out += fmt::format("{} = {}\n", info.key.substr(dot + 1), format_value(info, info.get(study.geometry)));
  }
  if (!study.sweep.empty()) {
    out += "\n[sweep]\n";
    for (const auto& axis : study.sweep) {
      const auto* info = find_parameter(axis.key);
      std::string values;
      for (double value : axis.values) {
        if (!values.empty()) values += ", ";
        values += format_value(*info, value);
      }
      out += fmt::format("{} = [{}]\n", axis.key, values);
    }
  }
  return out;
}

}  // namespace designer::params
