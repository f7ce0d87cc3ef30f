#include "designer/report/LinePlot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "designer/core/Text.hpp"
#include "designer/report/Svg.hpp"

namespace designer::report {

std::vector<double> nice_ticks(double lo, double hi, int count) {
  if (!(hi > lo)) hi = lo + 1;
  const double raw = (hi - lo) / std::max(count, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

std::string line_plot(const PlotSpec& spec) {
  const double left = 80, right = 24, top = 40, bottom = 56;
  const double w = spec.width - left - right, h = spec.height - top - bottom;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const auto& s : spec.series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
    }
  }
  if (!std::isfinite(x_lo)) x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  if (y_lo > 0 && y_lo < 0.5 * y_hi) y_lo = 0;  // start at zero when that costs little
  const auto xt = nice_ticks(x_lo, x_hi), yt = nice_ticks(y_lo, y_hi);
  x_lo = std::min(x_lo, xt.front()), x_hi = std::max(x_hi, xt.back());
  y_lo = std::min(y_lo, yt.front()), y_hi = std::max(y_hi, yt.back());
  const auto px = [&](double x) { return left + (x - x_lo) / (x_hi - x_lo) * w; };
  const auto py = [&](double y) { return top + h - (y - y_lo) / (y_hi - y_lo) * h; };

  Svg svg(spec.width, spec.height);
  svg.rect(0, 0, spec.width, spec.height, "fill:white");
  const std::string axis = "stroke:#333;stroke-width:1";
  const std::string grid = "stroke:#ddd;stroke-width:0.6";
  const std::string label = "font:12px sans-serif;fill:#333";
  for (double t : xt) {
    svg.line(px(t), top, px(t), top + h, grid);
    svg.text(px(t), top + h + 16, core::format_number(t), label, "middle");
  }
  for (double t : yt) {
    svg.line(left, py(t), left + w, py(t), grid);
    svg.text(left - 6, py(t) + 4, core::format_number(t), label, "end");
  }
  svg.rect(left, top, w, h, "fill:none;" + axis);
  svg.text(left + w / 2, spec.height - 14, spec.x_label, "font:13px sans-serif;fill:#111", "middle");
  svg.text(18, top + h / 2, spec.y_label, "font:13px sans-serif;fill:#111", "middle", -90);
  svg.text(left, 24, spec.title, "font:bold 14px sans-serif;fill:#111");

  double legend_y = top + 16;
  for (const auto& s : spec.series) {
    const std::string stroke =
        fmt::format("stroke:{};stroke-width:1.8;fill:none{}", s.color, s.dashed ? ";stroke-dasharray:6,4" : "");
    std::vector<std::pair<double, double>> points;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      points.emplace_back(px(s.x[i]), py(s.y[i]));
    }
    if (s.markers) {
      for (const auto& [x, y] : points) svg.rect(x - 3, y - 3, 6, 6, fmt::format("fill:{}", s.color));
    } else if (points.size() > 1) {
      svg.polyline(points, stroke, false);
    }
    if (s.label.empty()) continue;  // a second line of an entry already listed
    const double lx = spec.legend_left ? left + 12 : left + w - 170;
    if (s.markers) {
      svg.rect(lx + 9, legend_y - 7, 6, 6, fmt::format("fill:{}", s.color));
    } else {
      svg.line(lx, legend_y - 4, lx + 24, legend_y - 4, stroke);
    }
    svg.text(lx + 30, legend_y, s.label, label);
    legend_y += 18;
  }
  return svg.str();
}

}  // namespace designer::report
