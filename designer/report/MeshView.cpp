#include "designer/report/MeshView.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "designer/report/Svg.hpp"

namespace designer::report {
namespace {

// View directions: the axis (z) runs left to right, seen from 30° above and 25° in front.
constexpr double kElevation = 30 * 3.14159265358979 / 180, kAzimuth = 25 * 3.14159265358979 / 180;

struct Projected {
  std::array<std::array<double, 2>, 3> p;
  double depth = 0;
  std::string fill;
};

Vertex rotate(const Vertex& v) {
  // Screen x along z, screen y up; depth toward the viewer.
  const double ca = std::cos(kAzimuth), sa = std::sin(kAzimuth), ce = std::cos(kElevation), se = std::sin(kElevation);
  const double x1 = v[2] * ca - v[0] * sa, d1 = v[2] * sa + v[0] * ca;  // about y
  const double y2 = v[1] * ce - d1 * se, d2 = v[1] * se + d1 * ce;      // about screen x
  return {x1, y2, d2};
}

std::string shade(const std::string& hex, double light) {
  const long rgb = std::strtol(hex.c_str() + (hex.empty() || hex[0] != '#' ? 0 : 1), nullptr, 16);
  const auto channel = [&](int shift) {
    const double c = double((rgb >> shift) & 0xff);
    return static_cast<int>(std::clamp(c * (0.35 + 0.65 * light), 0.0, 255.0));
  };
  return fmt::format("#{:02x}{:02x}{:02x}", channel(16), channel(8), channel(0));
}

}  // namespace

std::string mesh_view_svg(const MeshViewSpec& spec) {
  std::vector<Projected> faces;
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto& part : spec.parts) {
    for (const auto& f : part.facets) {
      // Cut open: the half of the part nearer the viewer (x > 0 before rotation) goes.
      if (part.cut_open && (f[0][0] + f[1][0] + f[2][0]) / 3 > 0) continue;
      Projected q;
      Vertex r[3];
      for (int k = 0; k < 3; ++k) {
        r[k] = rotate(f[static_cast<size_t>(k)]);
        q.p[static_cast<size_t>(k)] = {r[k][0], r[k][1]};
        q.depth += r[k][2] / 3;
        for (int a = 0; a < 2; ++a) {
          lo[a] = std::min(lo[a], r[k][static_cast<size_t>(a)]);
          hi[a] = std::max(hi[a], r[k][static_cast<size_t>(a)]);
        }
      }
      const Vertex u{r[1][0] - r[0][0], r[1][1] - r[0][1], r[1][2] - r[0][2]};
      const Vertex w{r[2][0] - r[0][0], r[2][1] - r[0][1], r[2][2] - r[0][2]};
      Vertex n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      const double len = std::hypot(n[0], n[1], n[2]);
      if (len == 0) continue;
      // Two-sided: inner surfaces of the cut barrel are lit like outer ones.
      const Vertex light{-0.3, 0.6, 0.74};
      const double lambert = std::abs(n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / len;
      q.fill = shade(part.color, lambert);
      faces.push_back(std::move(q));
    }
  }
  std::sort(faces.begin(), faces.end(), [](const Projected& a, const Projected& b) { return a.depth < b.depth; });
  const double margin = 20, top = spec.title.empty() ? margin : 40;
  const double sx = (spec.width - 2 * margin) / std::max(1e-12, hi[0] - lo[0]);
  const double sy = (spec.height - top - margin - 20) / std::max(1e-12, hi[1] - lo[1]);
  const double s = std::min(sx, sy);
  std::string svg = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" "
      "height=\"{1}\" viewBox=\"0 0 {0} {1}\" font-family=\"DejaVu Sans, Arial, sans-serif\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      spec.width, spec.height);
  if (!spec.title.empty()) {
    svg += fmt::format("<text x=\"{}\" y=\"24\" font-size=\"15\" text-anchor=\"middle\">{}</text>\n", spec.width / 2,
                       xml_escape(spec.title));
  }
  svg += "<g stroke-width=\"0.2\" stroke-linejoin=\"round\">\n";
  for (const auto& f : faces) {
    svg += "<polygon points=\"";
    for (const auto& p : f.p) {
      svg += fmt::format("{:.1f},{:.1f} ", margin + (p[0] - lo[0]) * s, top + (hi[1] - p[1]) * s);
    }
    svg += fmt::format("\" fill=\"{0}\" stroke=\"{0}\"/>\n", f.fill);
  }
  svg += "</g>\n";
  double x = margin;
  for (const auto& part : spec.parts) {
    if (part.label.empty()) continue;
    svg += fmt::format(
        "<rect x=\"{:.0f}\" y=\"{:.0f}\" width=\"12\" height=\"12\" fill=\"{}\"/><text x=\"{:.0f}\" y=\"{:.0f}\" "
        "font-size=\"12\">{}</text>\n",
        x, spec.height - 18, part.color, x + 16, spec.height - 8, xml_escape(part.label));
    x += 30 + 7.0 * double(part.label.size());
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace designer::report
