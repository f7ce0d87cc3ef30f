#pragma once
// A 3D view of triangle surfaces as SVG, for reports that must open anywhere without a
// viewer: an axonometric projection, back-to-front painting, flat Lambert shading. Parts
// are cut open along a plane through the axis so that the screw shows inside the barrel.

#include <array>
#include <string>
#include <vector>

namespace designer::report {

using Vertex = std::array<double, 3>;
using Facet = std::array<Vertex, 3>;

struct ViewPart {
  std::string label;
  std::vector<Facet> facets;
  std::string color = "#888888";  ///< base colour, "#rrggbb"
  bool cut_open = false;          ///< drop the facets on the viewer's side of the axis plane
};

struct MeshViewSpec {
  std::string title;
  std::vector<ViewPart> parts;
  double width = 720, height = 360;
};

/// The view as a standalone SVG document. Coordinates as in the meshes (z along the axis,
/// y up); the view looks from the front-top-side.
[[nodiscard]] std::string mesh_view_svg(const MeshViewSpec& spec);

}  // namespace designer::report
