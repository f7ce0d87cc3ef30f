#include "designer/report/HalfSectionDrawing.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "designer/core/Text.hpp"
#include "designer/report/Svg.hpp"

namespace designer::report {
namespace {

using core::format_number;

std::string mm(double metres) {
  return format_number(std::round(metres * 1e4) / 10);
}

const std::string kWall = "fill:#c9d3de;stroke:#1f2d3d;stroke-width:1.2";
const std::string kScrew = "fill:#e9c46a;stroke:#6b4f0c;stroke-width:1";
const std::string kThin = "stroke:#1f2d3d;stroke-width:0.8;fill:none";
const std::string kAxis = "stroke:#555;stroke-width:0.8;stroke-dasharray:12,3,2,3";
const std::string kGroove = "stroke:#b5179e;stroke-width:1.2;stroke-dasharray:5,3;fill:none";
const std::string kText = "font-size:12px;fill:#1f2d3d";
const std::string kSmall = "font-size:10.5px;fill:#1f2d3d";

}  // namespace

std::string half_section_svg(const params::FeedZoneSpec& spec, const std::string& title) {
  const auto& b = spec.barrel;
  const auto& h = spec.hopper;
  const auto& s = spec.screw;
  const double r = b.d / 2, r_fill = b.d_z_max / 2, r_outer = params::barrel_outer_diameter(b) / 2;
  const double z_fill = b.filling_length, z_cone = params::cone_end(b), length = b.length;
  const double z_h0 = params::hopper_opening_start(spec), z_h1 = z_h0 + h.opening_length;
  const double zc = z_h0 + h.opening_length / 2;
  const double top = r_outer + h.height;
  const double z_min = std::min(0.0, zc - h.top_length / 2 - h.wall_thickness);
  const double z_max = std::max(length, zc + h.top_length / 2 + h.wall_thickness);

  // Layout: 1100 px of drawing width, margins for dimensions below and titles above.
  const double width_px = 1200, margin = 60;
  const double scale = (width_px - 2 * margin) / (z_max - z_min);  // px per m
  const double height_px = (top + 0.028) * scale + 190;
  const double axis_y = height_px - 110;
  const auto X = [&](double z) { return margin + (z - z_min) * scale; };
  const auto Y = [&](double radius) { return axis_y - radius * scale; };
  Svg svg(width_px, height_px);
  svg.text(margin, 26, title, "font-size:16px;font-weight:bold;fill:#1f2d3d");
  svg.text(margin, 44,
           fmt::format("axial half-section through the hopper; D = {} mm, D_Z,max = {} mm, phi_Z = {} deg "
                       "(half-angle), cone length {} mm",
                       mm(b.d), mm(b.d_z_max), format_number(std::round(b.phi_z * 180 / std::numbers::pi * 100) / 100),
                       mm(params::cone_length(b))),
           kSmall);

  // Screw first (the barrel wall is drawn over its ends).
  const double r_tip = params::screw_tip_diameter(spec) / 2;
  const auto root_at = [&](double z) { return params::screw_root_diameter_at(spec, z) / 2; };
  std::vector<std::pair<double, double>> root;
  root.push_back({X(0), Y(0)});
  root.push_back({X(0), Y(root_at(0))});
  for (double kink : params::screw_root_kinks(spec)) root.push_back({X(kink), Y(root_at(kink))});
  root.push_back({X(s.length), Y(root_at(s.length))});
  root.push_back({X(s.length), Y(0)});
  svg.polyline(root, kScrew, true);
  // Flights cut by this plane (angle 90 deg): z = z0 + pitch (1/4 + k + j/n). The swept
  // screw's flights stop 1 mm before its ends, a lofted screw's run to them (FeedZoneCad.cpp).
  const double end_gap = params::screw_flight_end_gap(spec);
  const double z0 = end_gap, z1 = s.length - end_gap - s.flight_width;
  for (int j = 0; j < s.flights; ++j) {
    for (int k = -1;; ++k) {
      const double z = z0 + s.pitch * (0.25 + k + double(j) / s.flights);
      if (z > z1) break;
      if (z < z0) continue;
      const double r_root = std::min(root_at(z), root_at(z + s.flight_width));
      svg.rect(X(z), Y(r_tip), s.flight_width * scale, (r_tip - r_root) * scale + 0.5, kScrew);
    }
  }

  // Barrel wall, split by the hopper opening.
  const auto bore_at = [&](double z) {
    return z <= z_fill ? r_fill : z >= z_cone ? r : r_fill + (r - r_fill) * (z - z_fill) / (z_cone - z_fill);
  };
  svg.polyline({{X(0), Y(r_outer)}, {X(z_h0), Y(r_outer)}, {X(z_h0), Y(r_fill)}, {X(0), Y(r_fill)}}, kWall, true);
  std::vector<std::pair<double, double>> wall{{X(z_h1), Y(r_outer)}, {X(length), Y(r_outer)}, {X(length), Y(r)}};
  if (z_cone > z_fill) wall.push_back({X(z_cone), Y(r)});
  wall.push_back({X(z_fill), Y(r_fill)});
  wall.push_back({X(z_h1), Y(bore_at(z_h1))});
  svg.polyline(wall, kWall, true);
  // Back wall of the feed zone (closed drive side).
  svg.rect(X(0) - 6, Y(r_outer), 6, r_outer * scale, kWall);

  // Grooves: their bottom as a dashed line.
  if (b.grooves.count > 0) {
    const double depth = b.grooves.depth, z_end = params::groove_end(b);
    svg.polyline({{X(z_fill), Y(r_fill)},
                  {X(z_fill), Y(r_fill + depth)},
                  {X(z_cone), Y(r + depth)},
                  {X(z_end), Y(r + depth)},
                  {X(z_end), Y(r)}},
                 kGroove, false);
    svg.text(X((z_cone + z_end) / 2), Y(r_outer) - 6,
             fmt::format("{} axial grooves {} x {} mm (w x depth), to {} mm beyond the cone", b.grooves.count,
                         mm(b.grooves.width), mm(depth), mm(b.grooves.length_beyond_cone)),
             "font-size:10.5px;fill:#b5179e", "middle");
  } else {
    svg.text(X((z_cone + length) / 2), Y(r_outer) - 6, "smooth bore (no grooves)", kSmall, "middle");
  }

  // Hopper funnel.
  const double t = h.wall_thickness;
  const double zt0 = zc - h.top_length / 2, zt1 = zc + h.top_length / 2;
  svg.polyline({{X(z_h0), Y(r_outer)}, {X(zt0), Y(top)}, {X(zt0 - t), Y(top)}, {X(z_h0 - t), Y(r_outer)}}, kWall, true);
  svg.polyline({{X(z_h1), Y(r_outer)}, {X(zt1), Y(top)}, {X(zt1 + t), Y(top)}, {X(z_h1 + t), Y(r_outer)}}, kWall, true);
  svg.text(X(zc), Y(top) - 8,
           fmt::format("hopper: opening {} x {} mm, top {} x {} mm, height {} mm", mm(h.opening_length),
                       mm(h.opening_width), mm(h.top_length), mm(h.top_width), mm(h.height)),
           kSmall, "middle");

  // Axis.
  svg.line(X(z_min) - 10, axis_y, X(z_max) + 10, axis_y, kAxis);

  // Dimensions: diameters as vertical arrows from the axis, lengths below the axis.
  const auto vertical = [&](double z, double radius, const std::string& label) {
    svg.line(X(z), axis_y, X(z), Y(radius), "stroke:#0b6e4f;stroke-width:1");
    svg.polyline({{X(z) - 3, Y(radius) + 7}, {X(z), Y(radius)}, {X(z) + 3, Y(radius) + 7}}, "fill:#0b6e4f", true);
    // Horizontal label on a white backing beside the arrow: the arrows are short.
    const double text_y = (axis_y + Y(radius)) / 2 + 4;
    svg.rect(X(z) + 3, text_y - 11, 7.0 * static_cast<double>(label.size()) + 4, 14,
             "fill:white;fill-opacity:0.85;stroke:none");
    svg.text(X(z) + 5, text_y, label, "font-size:11px;fill:#0b6e4f");
  };
  // Place the arrows between flights so that their labels stay readable.
  const auto between_flights = [&](double near) {
    const double k = std::round((near - z0) / s.pitch - 0.75);
    return z0 + s.pitch * (0.75 + k);
  };
  vertical(between_flights(std::max(z_h1, 0.5 * z_fill)), r_fill, fmt::format("Ø{} (D_Z,max)", mm(b.d_z_max)));
  vertical(between_flights(0.5 * (z_cone + length)), r, fmt::format("Ø{} (D)", mm(b.d)));
  const auto horizontal = [&](double za, double zb, int row, const std::string& label) {
    const double y = axis_y + 22 + 22 * row;
    svg.line(X(za), y, X(zb), y, kThin);
    svg.line(X(za), y - 5, X(za), y + 5, kThin);
    svg.line(X(zb), y - 5, X(zb), y + 5, kThin);
    svg.text((X(za) + X(zb)) / 2, y - 3, label, kSmall, "middle");
  };
  horizontal(0, z_fill, 0, fmt::format("filling zone {}", mm(b.filling_length)));
  if (z_cone > z_fill) horizontal(z_fill, z_cone, 0, fmt::format("cone {}", mm(params::cone_length(b))));
  horizontal(z_cone, length, 0, fmt::format("nominal bore {}", mm(length - z_cone)));
  horizontal(0, length, 1, fmt::format("barrel {} mm; screw {} mm", mm(length), mm(s.length)));
  const double z_pitch = z0 + s.pitch * 1.25;
  if (z_pitch + s.pitch < z1) horizontal(z_pitch, z_pitch + s.pitch, 2, fmt::format("pitch {}", mm(s.pitch)));
  const std::string root_text = params::screw_has_conical_root(spec)
                                    ? fmt::format("root {} mm under the filling zone, conical to {} mm",
                                                  mm(2 * root_at(0)), mm(params::screw_root_diameter(spec)))
                                    : fmt::format("root {} mm", mm(params::screw_root_diameter(spec)));
  svg.text(X(length) - 4, axis_y + 88,
           fmt::format("screw: {} flight(s), {}, tip {} mm (clearance {} mm), land {} mm", s.flights, root_text,
                       mm(2 * r_tip), mm(s.clearance), mm(s.flight_width)),
           kSmall, "end");
  if (z_cone > z_fill) {
    svg.text(X(z_fill) + 6, Y(r_fill) + 16,
             fmt::format("phi_Z {} deg", format_number(std::round(b.phi_z * 180 / std::numbers::pi * 100) / 100)),
             "font-size:11px;fill:#0b6e4f");
  }
  return svg.str();
}

}  // namespace designer::report
