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

namespace {

// A tick's text with the decimals its spacing needs: 1.4, not 1.4000000000000004.
std::string tick_label(double value, const std::vector<double>& ticks) {
  const double step = ticks.size() > 1 ? std::abs(ticks[1] - ticks[0]) : 1;
  int decimals = 0;
  while (decimals < 9 && std::abs(step * std::pow(10.0, decimals) - std::round(step * std::pow(10.0, decimals))) >
                             1e-6 * step * std::pow(10.0, decimals)) {
    ++decimals;
  }
  // No "-0.0" for a tick at zero reached by accumulated steps.
  if (std::abs(value) < 1e-9 * step) value = 0;
  return fmt::format("{:.{}f}", value, decimals);
}

// The title's lines: broken at spaces where it would run past `width_px` at about 8 px per
// character (bold 14 px sans-serif), so that a long run description, such as a changed
// preset's settings, wraps instead of being cut off at the image's edge.
std::vector<std::string> title_lines(const std::string& title, double width_px) {
  const auto characters = [](const std::string& text) {  // UTF-8 code points: "±" is one
    return static_cast<double>(std::count_if(text.begin(), text.end(), [](char c) { return (c & 0xC0) != 0x80; }));
  };
  const double per_line = std::max(10.0, std::floor(width_px / 8.0));
  std::vector<std::string> lines;
  std::string line;
  size_t at = 0;
  while (at < title.size()) {
    const size_t end = std::min(title.find(' ', at), title.size());
    const std::string word = title.substr(at, end - at);
    if (!line.empty() && characters(line) + 1 + characters(word) > per_line) {
      lines.push_back(line);
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
    at = end + 1;
  }
  if (!line.empty() || lines.empty()) lines.push_back(line);
  return lines;
}

constexpr double kTitleLineHeight = 18;

// Where the frame starts: below the title's last line.
double frame_top(const std::vector<std::string>& title) {
  return 40 + kTitleLineHeight * static_cast<double>(title.size() - 1);
}

// Draws the title's lines from y = 24 down.
void draw_title(Svg& svg, const std::vector<std::string>& lines, double left) {
  for (size_t i = 0; i < lines.size(); ++i) {
    svg.text(left, 24 + kTitleLineHeight * static_cast<double>(i), lines[i], "font:bold 14px sans-serif;fill:#111");
  }
}

}  // namespace

std::string line_plot(const PlotSpec& spec) {
  const double left = 80, right = 24, bottom = 56;
  const auto title = title_lines(spec.title, spec.width - left - 8);
  const double top = frame_top(title);
  const double w = spec.width - left - right, h = spec.height - top - bottom;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const auto& s : spec.series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      const double e = i < s.y_err.size() && std::isfinite(s.y_err[i]) ? std::abs(s.y_err[i]) : 0;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i] - e);
      y_hi = std::max(y_hi, s.y[i] + e);
    }
  }
  if (!std::isfinite(x_lo)) x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  // Room above and below the data, so that no point or error bar sits on the frame (an axis
  // that starts at zero keeps its zero).
  const double y_pad = 0.05 * (y_hi - y_lo);
  y_hi += y_pad;
  if (spec.zero_based && y_lo > 0 && y_lo < 0.5 * y_hi) {
    y_lo = 0;  // start at zero when that costs little
  } else if (!(spec.zero_based && y_lo == 0)) {
    y_lo -= y_pad;
  }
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
    svg.text(px(t), top + h + 16, tick_label(t, xt), label, "middle");
  }
  for (double t : yt) {
    svg.line(left, py(t), left + w, py(t), grid);
    svg.text(left - 6, py(t) + 4, tick_label(t, yt), label, "end");
  }
  svg.rect(left, top, w, h, "fill:none;" + axis);
  svg.text(left + w / 2, spec.height - 14, spec.x_label, "font:13px sans-serif;fill:#111", "middle");
  svg.text(18, top + h / 2, spec.y_label, "font:13px sans-serif;fill:#111", "middle", -90);
  draw_title(svg, title, left);

  double legend_y = top + 16;
  for (const auto& s : spec.series) {
    const std::string stroke =
        fmt::format("stroke:{};stroke-width:1.8;fill:none{}", s.color, s.dashed ? ";stroke-dasharray:6,4" : "");
    std::vector<std::pair<double, double>> points;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      points.emplace_back(px(s.x[i]), py(s.y[i]));
    }
    for (size_t i = 0; i < s.x.size() && i < s.y.size() && i < s.y_err.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !std::isfinite(s.y_err[i])) continue;
      const double x = px(s.x[i]), y1 = py(s.y[i] - s.y_err[i]), y2 = py(s.y[i] + s.y_err[i]);
      const std::string bar = fmt::format("stroke:{};stroke-width:1.2", s.color);
      svg.line(x, y1, x, y2, bar);
      svg.line(x - 4, y1, x + 4, y1, bar);
      svg.line(x - 4, y2, x + 4, y2, bar);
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

std::string heat_map(const HeatMapSpec& spec) {
  const double left = 80, right = 24, bottom = 56;
  const auto title = title_lines(spec.title, spec.width - left - 8);
  const double top = frame_top(title);
  const double w = spec.width - left - right, h = spec.height - top - bottom;
  const size_t nx = spec.x.size(), ny = spec.y.size();
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& row : spec.value) {
    for (double v : row) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  if (!(hi > lo)) hi = lo + 1;
  Svg svg(spec.width, spec.height);
  svg.rect(0, 0, spec.width, spec.height, "fill:white");
  draw_title(svg, title, left);
  const double cw = nx ? w / double(nx) : w, ch = ny ? h / double(ny) : h;
  for (size_t iy = 0; iy < ny; ++iy) {
    for (size_t ix = 0; ix < nx; ++ix) {
      const double v = iy < spec.value.size() && ix < spec.value[iy].size() ? spec.value[iy][ix] : NAN;
      const double x = left + double(ix) * cw, y = top + h - double(iy + 1) * ch;
      std::string fill = "#cccccc", ink = "#333";
      if (std::isfinite(v)) {
        // White (small) to dark blue (large): |R - 1| near 0 is where a design is good.
        const double t = (v - lo) / (hi - lo);
        const int r = static_cast<int>(255 - t * (255 - 8)), g = static_cast<int>(255 - t * (255 - 48)),
                  b = static_cast<int>(255 - t * (255 - 107));
        fill = fmt::format("#{:02x}{:02x}{:02x}", r, g, b);
        ink = t > 0.55 ? "#fff" : "#111";
      }
      svg.rect(x, y, cw, ch, fmt::format("fill:{};stroke:#fff;stroke-width:1", fill));
      svg.text(x + cw / 2, y + ch / 2 + 4, std::isfinite(v) ? fmt::format("{:.3f}", v) : "no value",
               fmt::format("font:12px sans-serif;fill:{}", ink), "middle");
    }
  }
  for (size_t ix = 0; ix < nx; ++ix) {
    svg.text(left + (double(ix) + 0.5) * cw, top + h + 16, core::format_number(spec.x[ix]),
             "font:12px sans-serif;fill:#333", "middle");
  }
  for (size_t iy = 0; iy < ny; ++iy) {
    svg.text(left - 6, top + h - (double(iy) + 0.5) * ch + 4, core::format_number(spec.y[iy]),
             "font:12px sans-serif;fill:#333", "end");
  }
  svg.text(left + w / 2, spec.height - 14, spec.x_label, "font:13px sans-serif;fill:#111", "middle");
  svg.text(18, top + h / 2, spec.y_label, "font:13px sans-serif;fill:#111", "middle", -90);
  svg.text(left + w, 24, spec.value_label, "font:12px sans-serif;fill:#333", "end");
  return svg.str();
}

}  // namespace designer::report
