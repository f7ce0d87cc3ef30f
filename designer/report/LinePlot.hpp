#pragma once
// XY line plots as SVG: axes with round-number ticks, labelled axes, a legend, series as
// lines or markers. Used for the calibration curves.

#include <string>
#include <vector>

namespace designer::report {

struct Series {
  std::string label;  ///< empty: no legend entry (e.g. the second line of a band)
  std::vector<double> x, y;
  std::string color = "#1f77b4";
  bool markers = false;  ///< points instead of a line
  bool dashed = false;
};

struct PlotSpec {
  std::string title;
  std::string x_label, y_label;
  std::vector<Series> series;
  double width = 720, height = 440;
  bool legend_left = false;  ///< legend in the top-left corner (default top-right)
};

/// The plot as a standalone SVG document.
[[nodiscard]] std::string line_plot(const PlotSpec& spec);

/// Round tick positions covering [lo, hi] (about `count` of them).
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int count = 6);

}  // namespace designer::report
