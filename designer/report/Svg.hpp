#pragma once
// A minimal SVG writer: enough for engineering drawings and plots, deterministic output
// (fixed number formatting), no dependencies.

#include <string>
#include <utility>
#include <vector>

namespace designer::report {

class Svg {
 public:
  Svg(double width_px, double height_px);

  void line(double x1, double y1, double x2, double y2, const std::string& style);
  void polyline(const std::vector<std::pair<double, double>>& points, const std::string& style, bool closed);
  void rect(double x, double y, double w, double h, const std::string& style);
  /// anchor: "start", "middle" or "end"
  void text(double x, double y, const std::string& content, const std::string& style,
            const std::string& anchor = "start", double rotate_deg = 0);

  [[nodiscard]] std::string str() const;

 private:
  double width_, height_;
  std::string body_;
};

/// Escapes &, <, > and quotes for SVG text and attributes.
[[nodiscard]] std::string xml_escape(const std::string& text);

}  // namespace designer::report
