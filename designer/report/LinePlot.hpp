#pragma once
// XY line plots as SVG: axes with round-number ticks, labelled axes, a legend, series as
// lines or markers (with error bars); heat maps. Used for calibration curves and sweeps.

#include <string>
#include <vector>

namespace designer::report {

struct Series {
  std::string label;  ///< empty: no legend entry (e.g. the second line of a band)
  std::vector<double> x, y;
  std::string color = "#1f77b4";
  bool markers = false;  ///< points instead of a line
  bool dashed = false;
  std::vector<double> y_err{};  ///< half-widths: vertical error bars (empty: none)
};

struct PlotSpec {
  std::string title;
  std::string x_label, y_label;
  std::vector<Series> series;
  double width = 720, height = 440;
  bool legend_left = false;  ///< legend in the top-left corner (default top-right)
  bool zero_based = true;    ///< start the y axis at 0 when that costs little
};

/// The plot as a standalone SVG document.
[[nodiscard]] std::string line_plot(const PlotSpec& spec);

/// A map of values over a grid (x columns, y rows) as coloured cells with their numbers:
/// light = small, dark = large. NaN cells are drawn grey ("no value").
struct HeatMapSpec {
  std::string title, x_label, y_label, value_label;
  std::vector<double> x, y;                ///< cell centres
  std::vector<std::vector<double>> value;  ///< value[iy][ix]
  double width = 720, height = 440;
};
[[nodiscard]] std::string heat_map(const HeatMapSpec& spec);

/// Round tick positions covering [lo, hi] (about `count` of them).
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int count = 6);

}  // namespace designer::report
