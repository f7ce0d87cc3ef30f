#pragma once
// The optimum-geometry report: results/<study>/report/optimum/index.html (self-contained,
// inline SVG) with figures/, the optimum's CAD, meshes and 3D views under cad/, and
// report.pdf where a headless Chromium can print it. The sweep report links to it and keeps
// it when it is rebuilt.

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
  /// The analytic estimate of R(x) (fitted factors), for the surface over the design space.
  std::function<double(const std::vector<double>&)> analytic_r;
  std::string analytic_note;  ///< how the estimate was fitted, and how well it predicts
  std::string command;
  /// R of a sweep in the same folder over the same single parameter: x, R, its 95 % half-width.
  std::vector<std::tuple<double, double, double>> sweep_points;
  /// Throughput over screw speed (the study's speeds_rpm or --speeds); empty: not evaluated.
  std::vector<WindowPoint> process_window;
};

ReportFiles write_optimum_report(const OptimumReportInput& input, const Say& say, bool want_pdf = true);

}  // namespace designer::study
