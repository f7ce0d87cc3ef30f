#pragma once
// The optimum-geometry report: results/<study>/report/optimum/index.html (self-contained,
// inline SVG) with figures/, the optimum's CAD, meshes and 3D views under cad/, and
// report.pdf where a headless Chromium can print it. The sweep report links to it and keeps
// it when it is rebuilt.

#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "designer/params/Study.hpp"
#include "designer/study/Optimize.hpp"
#include "designer/study/SweepReport.hpp"

namespace designer::study {

/// The analytic estimate as the report shows it, sampled once, so that the report is data
/// (designer report rebuilds it from the results tree): R over a grid of the design space and
/// at each evaluated design.
struct AnalyticSamples {
  std::vector<double> x, y;            ///< grid of the first and (two parameters) the second parameter
  std::vector<std::vector<double>> r;  ///< r[iy][ix]; one parameter: one row
  std::vector<double> at_trace;        ///< at each design of the trace, in order
  double at_best = NAN;                ///< at the optimum
  [[nodiscard]] bool empty() const { return x.empty(); }
};

/// Samples `estimate` (may be empty: no samples) for the report of `result`.
[[nodiscard]] AnalyticSamples sample_analytic(const OptimizeResult& result,
                                              const std::function<double(const std::vector<double>&)>& estimate);

/// One screw speed of the process window: the optimum and the standard feed zone there.
struct WindowPoint {
  double rpm = 0;
  std::optional<DesignResult> optimum, standard;
};

struct OptimumReportInput {
  std::filesystem::path out;  ///< the results folder
  OptimizeResult result;
  params::Study study;                   ///< the base study: the optimum is it with x_best applied
  std::optional<DesignResult> standard;  ///< the standard feed zone (D_Z,max = 38 mm) at the same settings
  std::string standard_label;
  AnalyticSamples analytic;   ///< the analytic estimate of R(x) (fitted factors)
  std::string analytic_note;  ///< how the estimate was fitted, and how well it predicts
  std::string r_caveat;       ///< what R at this fidelity must be read with (r_caveat); may be empty
  std::string command;
  /// R of a sweep in the same folder over the same single parameter: x, R, its 95 % half-width.
  std::vector<std::tuple<double, double, double>> sweep_points;
  /// Throughput over screw speed (the study's speeds_rpm or --speeds); empty: not evaluated.
  std::vector<WindowPoint> process_window;
};

ReportFiles write_optimum_report(const OptimumReportInput& input, const Say& say, bool want_pdf = true);

/// Keeps the report's inputs beside the optimize result (optimize/<hash>/report.json and the
/// base study as study.toml), so that designer report can rebuild the report.
void save_report_input(const OptimumReportInput& input);

/// The report inputs of the last optimize run in `out`; InputError when there are none.
[[nodiscard]] OptimumReportInput load_report_input(const std::filesystem::path& out);

}  // namespace designer::study
