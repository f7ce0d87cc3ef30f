#include "designer/report/Svg.hpp"

#include <fmt/format.h>

namespace designer::report {

Svg::Svg(double width_px, double height_px) : width_(width_px), height_(height_px) {}

void Svg::line(double x1, double y1, double x2, double y2, const std::string& style) {
  body_ += fmt::format("<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" style=\"{}\"/>\n", x1, y1, x2, y2,
                       style);
}

void Svg::polyline(const std::vector<std::pair<double, double>>& points, const std::string& style, bool closed) {
  std::string coordinates;
  for (const auto& [x, y] : points) coordinates += fmt::format("{:.2f},{:.2f} ", x, y);
  body_ += fmt::format("<{} points=\"{}\" style=\"{}\"/>\n", closed ? "polygon" : "polyline", coordinates, style);
}

void Svg::rect(double x, double y, double w, double h, const std::string& style) {
  body_ += fmt::format("<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" style=\"{}\"/>\n", x, y, w,
                       h, style);
}

void Svg::text(double x, double y, const std::string& content, const std::string& style, const std::string& anchor,
               double rotate_deg) {
  const std::string transform =
      rotate_deg == 0 ? "" : fmt::format(" transform=\"rotate({:.1f} {:.2f} {:.2f})\"", rotate_deg, x, y);
  body_ += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" text-anchor=\"{}\" style=\"{}\"{}>{}</text>\n", x, y, anchor,
                       style, transform, xml_escape(content));
}

std::string Svg::str() const {
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" viewBox=\"0 0 {:.0f} {:.0f}\" "
      "font-family=\"DejaVu Sans, Arial, sans-serif\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n{}</svg>\n",
      width_, height_, width_, height_, body_);
}

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace designer::report
