#include "designer/study/SweepReport.hpp"

#include <fmt/format.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "designer/core/Error.hpp"
#include "designer/core/StagingDir.hpp"
#include "designer/core/Text.hpp"
#include "designer/geometry/FeedZoneExport.hpp"
#include "designer/params/Study.hpp"
#include "designer/report/HalfSectionDrawing.hpp"
#include "designer/report/LinePlot.hpp"
#include "designer/report/Svg.hpp"
#include "designer/study/JsonFile.hpp"
#include "designer/study/ReportPage.hpp"
#include "designer/study/Results.hpp"

namespace designer::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using page::inline_svg;
using page::number_cell;
using page::short_key;
using report::xml_escape;

const char* color_of(const std::string& form, size_t variant) {
  static const char* virgin[] = {"#1f77b4", "#17becf", "#393b79", "#6b6ecf"};
  static const char* regrind[] = {"#d62728", "#ff7f0e", "#8c564b", "#e377c2"};
  return form == "virgin" ? virgin[variant % 4] : regrind[variant % 4];
}

std::string other_label(const Plan& p, const std::vector<double>& others) {
  std::string label;
  for (size_t a = 0; a < others.size(); ++a) {
    label += fmt::format(", {} = {}", short_key(p.axes[a + 1].key), core::format_number(others[a]));
  }
  return label;
}

// Series along axis 0, one per material and combination of the other axes.
struct Line {
  std::string material, form;
  std::vector<double> others;
  std::vector<const Row*> rows;  // by axis-0 value
};

std::vector<Line> lines_of(const std::vector<Row>& rows) {
  std::map<std::pair<std::string, std::vector<double>>, Line> lines;
  for (const auto& row : rows) {
    const auto& e = row.evaluation;
    const std::vector<double> others(e.axis_values.begin() + (e.axis_values.empty() ? 0 : 1), e.axis_values.end());
    auto& line = lines[{e.material, others}];
    line.material = e.material;
    line.form = e.form;
    line.others = others;
    line.rows.push_back(&row);
  }
  std::vector<Line> out;
  for (auto& [key, line] : lines) {
    std::sort(line.rows.begin(), line.rows.end(), [](const Row* a, const Row* b) {
      return a->evaluation.axis_values.at(0) < b->evaluation.axis_values.at(0);
    });
    out.push_back(std::move(line));
  }
  return out;
}

// One series per material line of a quantity over axis 0; with error bars, a second
// unlabelled series of markers on the same points.
std::string material_plot(const Plan& p, const std::vector<Line>& lines, std::string title, std::string y_label,
                          double Outcome::*value, double Outcome::*error) {
  report::PlotSpec spec;
  spec.title = std::move(title);
  spec.x_label = p.axes[0].key;
  spec.y_label = std::move(y_label);
  std::map<std::string, size_t> variant;
  for (const auto& line : lines) {
    report::Series s;
    s.label = line.material + other_label(p, line.others);
    s.color = color_of(line.form, variant[line.form]++);
    for (const Row* row : line.rows) {
      s.x.push_back(row->evaluation.axis_values[0]);
      s.y.push_back(row->outcome.*value);
      if (error != nullptr) s.y_err.push_back(row->outcome.*error);
    }
    spec.series.push_back(s);
    if (error != nullptr) {
      s.label.clear();
      s.markers = true;
      s.y_err.clear();
      spec.series.push_back(s);
    }
  }
  return report::line_plot(spec);
}

std::string r_plot(const Plan& p, const std::vector<Line>& lines, const std::vector<Crossing>& crossings) {
  report::PlotSpec spec;
  spec.title = "R = m_rev(regrind) / m_rev(virgin), with R = 1";
  spec.x_label = p.axes[0].key;
  spec.y_label = "R";
  spec.zero_based = false;
  double x_lo = INFINITY, x_hi = -INFINITY;
  size_t variant = 0;
  for (const auto& line : lines) {
    if (line.form != "regrind") continue;
    report::Series s;
    s.label = fmt::format("R ({}{})", line.rows.front()->evaluation.polymer, other_label(p, line.others));
    s.color = color_of("regrind", variant++);
    for (const Row* row : line.rows) {
      s.x.push_back(row->evaluation.axis_values[0]);
      s.y.push_back(row->r);
      s.y_err.push_back(row->r_ci);
      x_lo = std::min(x_lo, s.x.back());
      x_hi = std::max(x_hi, s.x.back());
    }
    spec.series.push_back(s);
    s.label.clear();
    s.markers = true;
    s.y_err.clear();
    spec.series.push_back(s);
  }
  if (std::isfinite(x_lo)) {
    spec.series.push_back({"R = 1", {x_lo, x_hi}, {1, 1}, "#2ca02c", false, true, {}});
  }
  for (const auto& c : crossings) {
    spec.series.push_back(
        {fmt::format("R = 1 at {:.2f} ± {:.2f}", c.x, c.half_width), {c.x}, {1}, "#111111", true, false, {}});
  }
  return report::line_plot(spec);
}

std::string deviation_map(const Plan& p, const std::vector<Row>& rows, const std::string& polymer) {
  report::HeatMapSpec spec;
  spec.title = fmt::format("|R - 1| for {} (smaller is better)", polymer);
  spec.x_label = p.axes[0].key;
  spec.y_label = p.axes[1].key;
  spec.value_label = "cell: |R - 1|; grey: no value";
  std::set<double> xs(p.axes[0].values.begin(), p.axes[0].values.end()),
      ys(p.axes[1].values.begin(), p.axes[1].values.end());
  spec.x.assign(xs.begin(), xs.end());
  spec.y.assign(ys.begin(), ys.end());
  spec.value.assign(spec.y.size(), std::vector<double>(spec.x.size(), NAN));
  for (const auto& row : rows) {
    const auto& e = row.evaluation;
    if (e.form != "regrind" || e.polymer != polymer || !std::isfinite(row.r)) continue;
    const auto ix = std::find(spec.x.begin(), spec.x.end(), e.axis_values[0]);
    const auto iy = std::find(spec.y.begin(), spec.y.end(), e.axis_values[1]);
    if (ix == spec.x.end() || iy == spec.y.end()) continue;  // a plan from another grid
    spec.value[static_cast<size_t>(iy - spec.y.begin())][static_cast<size_t>(ix - spec.x.begin())] =
        std::abs(row.r - 1);
  }
  return report::heat_map(spec);
}

}  // namespace

ReportFiles write_sweep_report(const Plan& p, const Say& say, bool want_pdf) {
  const auto rows = table(p);
  const auto crossings = r_crossings(p, rows);
  const auto best = best_point(rows);
  const fs::path destination = p.out / "report";
  core::StagingDir staging(destination);
  const fs::path dir = staging.path();
  fs::create_directories(dir / "figures");

  std::map<std::string, std::string> figures;  // file name -> svg
  const auto lines = p.axes.empty() ? std::vector<Line>{} : lines_of(rows);
  if (!p.axes.empty()) {
    figures["m_rev.svg"] = material_plot(p, lines, "Specific throughput m_rev (95 % interval)", "m_rev, g/rev",
                                         &Outcome::m_rev_g, &Outcome::m_rev_ci_g);
    figures["R.svg"] = r_plot(p, lines, crossings);
    figures["eta.svg"] = material_plot(p, lines, "Conveying efficiency eta", "eta", &Outcome::eta, nullptr);
  }
  std::set<std::string> polymers;
  for (const auto& row : rows) polymers.insert(row.evaluation.polymer);
  if (p.axes.size() == 2) {
    for (const auto& polymer : polymers) figures["deviation_" + polymer + ".svg"] = deviation_map(p, rows, polymer);
  }

  // The engine version and run times, from the runs' own records.
  std::string engine_version = "unknown";
  double engine_s = 0, wall_s = 0;
  size_t ok = 0, failed = 0, pending = 0;
  for (const auto& row : rows) {
    const auto& o = row.outcome;
    if (o.has_value()) ++ok;
    if (o.status == "pending") ++pending;
    if (!o.has_value() && o.status != "pending") ++failed;
    if (std::isfinite(o.engine_wall_s)) engine_s += o.engine_wall_s;
    if (std::isfinite(o.total_wall_s)) wall_s += o.total_wall_s;
    if (engine_version == "unknown" && !row.evaluation.run_folder.empty()) {
      const json j = read_json(p.out / row.evaluation.run_folder / "provenance.json");
      if (!j.is_null() && j.contains("engine")) engine_version = j.at("engine").value("version", "unknown");
    }
  }

  std::string html = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>designer sweep: {0}</title>"
      "<style>{1}</style></head><body>\n<h1>Sweep report: {0}</h1>\n<p>{2}</p>\n",
      xml_escape(p.study_name), page::style(), xml_escape(p.description));
  html += fmt::format(
      "<p class=\"note\">{} evaluations: {} with a value, {} without (failed, jammed or not steady), {} not run yet. "
      "Fidelity <b>{}</b>, {} particles, {} rpm, seed {}, engine {}. Built {}.</p>\n",
      rows.size(), ok, failed, pending, xml_escape(fidelity_label(p)), xml_escape(p.shape), core::format_number(p.rpm),
      p.seed, xml_escape(engine_version), page::now_text());

  if (fs::exists(destination / "optimum" / "index.html")) {
    html += "<p>The optimiser's report on this study: <a href=\"optimum/index.html\">optimum/index.html</a>.</p>\n";
  }
  // The answer first: where R crosses 1, and the best evaluated design.
  html += "<div class=\"key\">";
  if (!crossings.empty()) {
    for (const auto& c : crossings) {
      html += fmt::format(
          "R = 1 (regrind conveys as much as virgin, {}) at <b>{} = {:.2f} ± {:.2f}</b> "
          "(95 %, linear interpolation between neighbouring points){}.<br>",
          xml_escape(c.polymer), xml_escape(p.axes[0].key), c.x, c.half_width,
          xml_escape(other_label(p, c.other_axes)));
    }
  } else if (!p.axes.empty()) {
    html += "R does not cross 1 within the swept range. ";
  }
  if (const auto within = one_within_intervals(rows); within.everywhere()) {
    html += fmt::format(
        "<b>Not resolved:</b> R's 95 % interval contains 1 at every evaluated design point ({} of {}), so this "
        "sweep cannot say where, or whether, R crosses 1; replicates (more seeds) narrow the intervals.<br>",
        within.containing_one, within.with_r);
  }
  if (best) {
    const Row* regrind = nullptr;
    for (const auto& row : rows) {
      if (row.evaluation.point == *best && std::isfinite(row.r)) regrind = &row;
    }
    html += fmt::format("Best evaluated design: <b>{}</b>, R = {:.3f} ± {:.3f}.",
                        xml_escape(regrind->evaluation.point_label), regrind->r, regrind->r_ci);
  } else {
    html += "No design point has R yet (virgin and regrind both need a value).";
  }
  html += page::caveat_line(r_caveat(p));
  html += "</div>\n";

  const auto figure = [&](const std::string& name, const std::string& caption) {
    if (!figures.count(name)) return;
    html +=
        fmt::format("<div class=\"fig\">{}<br><span class=\"note\">{} (<a href=\"figures/{}\">{}</a>)</span></div>\n",
                    inline_svg(figures[name]), caption, name, name);
  };
  if (!p.axes.empty()) {
    html += "<h2>Throughput</h2>\n";
    figure("m_rev.svg", "m_rev per material with its 95 % confidence interval");
    figure("R.svg", "R with its 95 % interval; the design goal is R = 1");
    figure("eta.svg", "eta = m_rev / (loose bulk density x free channel area x lead)");
    for (const auto& polymer : polymers) figure("deviation_" + polymer + ".svg", "|R - 1| over both swept parameters");
  }

  if (best) {
    html += "<h2>Best evaluated design</h2>\n";
    const Evaluation* e = nullptr;
    for (const auto& row : rows) {
      if (row.evaluation.point == *best) e = &row.evaluation;
    }
    const auto spec = params::load_study(p.out / e->point_file).geometry;
    const std::string drawing = report::half_section_svg(spec, "Half-section: " + e->point_label);
    figures["best_half_section.svg"] = drawing;
    html += fmt::format("<div class=\"fig\">{}</div>\n", inline_svg(drawing));
    html += page::design_files(spec, p.out / e->point_file, dir, "best", destination);
  }

  html +=
      "<h2>Evaluations</h2>\n<table><tr><th class=\"l\">design point</th><th class=\"l\">material</th>"
      "<th class=\"l\">status</th><th>m_rev g/rev</th><th>± 95 %</th><th>kg/h</th><th>eta</th><th>R</th>"
      "<th>± 95 %</th><th>revs</th><th>wall s</th><th class=\"l\">run</th></tr>\n";
  for (const auto& row : rows) {
    const auto& e = row.evaluation;
    const auto& o = row.outcome;
    html += fmt::format(
        "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l{}\">{}</td><td>{}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>\n",
        xml_escape(e.point_label), xml_escape(e.material), o.has_value() ? "" : " fail", xml_escape(o.status),
        number_cell(o.m_rev_g), number_cell(o.m_rev_ci_g), number_cell(o.mass_flow_kg_h, "{:.2f}"), number_cell(o.eta),
        number_cell(row.r), number_cell(row.r_ci), number_cell(o.revolutions, "{:.1f}"),
        number_cell(o.total_wall_s, "{:.0f}"), xml_escape(e.run_folder.string()));
  }
  html += "</table>\n<p class=\"note\">Also as <a href=\"../evaluations.csv\">evaluations.csv</a>.</p>\n";

  std::string failures;
  for (const auto& row : rows) {
    if (row.outcome.has_value() || row.outcome.status == "pending") continue;
    failures += fmt::format("<li>{} {}: <b>{}</b> {}</li>\n", xml_escape(row.evaluation.point_label),
                            xml_escape(row.evaluation.material), xml_escape(row.outcome.status),
                            xml_escape(row.outcome.reason));
  }
  if (!failures.empty()) html += "<h2>Evaluations without a value</h2>\n<ul class=\"fail\">\n" + failures + "</ul>\n";

  html += fmt::format(
      "<h2>How this was run</h2>\n<p class=\"note\">Command: <code>{}</code><br>Fidelity {} (docs/conveying.md), "
      "{} rank{} per evaluation, {} at once, backend {}. LIGGGHTS time {:.0f} s, evaluation time {:.0f} s in total "
      "(summed over evaluations, re-used ones with the time of the run that made them).</p>\n</body></html>\n",
      xml_escape(p.command), xml_escape(fidelity_label(p)), p.ranks, p.ranks == 1 ? "" : "s", p.jobs,
      xml_escape(p.backend), engine_s, wall_s);

  for (const auto& [name, svg] : figures) core::write_file_atomic(dir / "figures" / name, svg);
  core::write_file_atomic(dir / "index.html", html);
  ReportFiles files;
  if (want_pdf && page::print_pdf(dir / "index.html", dir / "report.pdf")) files.pdf = destination / "report.pdf";
  // The optimum's report (designer optimize) lives in report/optimum/ and outlives this one.
  std::error_code ec;
  // Copied, not moved: a kill before the commit leaves the old report, optimum included.
  if (fs::is_directory(destination / "optimum")) {
    fs::copy(destination / "optimum", dir / "optimum", fs::copy_options::recursive, ec);
  }
  staging.commit();
  files.index = destination / "index.html";
  if (say)
    say(fmt::format("report: {}{}", files.index.string(), files.pdf.empty() ? "" : " and " + files.pdf.string()));
  return files;
}

}  // namespace designer::study
