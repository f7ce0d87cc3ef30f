#pragma once
// The sweep report, built from the results tree only: results/<study>/report/index.html
// (self-contained: the figures are inline SVG) with figures/*.svg beside it, the best
// design's CAD and mesh files under best/, and report.pdf where a headless Chromium is
// installed to print it.

#include <filesystem>

#include "designer/study/Sweep.hpp"

namespace designer::study {

struct ReportFiles {
  std::filesystem::path index;  ///< report/index.html
  std::filesystem::path pdf;    ///< report/report.pdf, empty if no converter was found
};

/// Writes <out>/report/ (staged and renamed into place, so a reader never sees half a report).
ReportFiles write_sweep_report(const Plan& plan, const Say& say, bool want_pdf = true);

}  // namespace designer::study
