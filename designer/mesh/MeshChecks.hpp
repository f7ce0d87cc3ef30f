#pragma once
// Checks that a mesh is fit for CAD export and for LIGGGHTS, with CGAL behind them.
// A failed check is reported with the mesh's name and what failed; callers turn a report
// with failures into an error, never a silent pass.

#include <optional>
#include <string>
#include <vector>

#include "designer/mesh/TriangleMesh.hpp"

namespace designer::mesh {

enum class MeshKind {
  solid,    ///< boundary of a CAD solid: closed, oriented outward, volume checked
  surface,  ///< a DEM surface: may have boundaries
};

/// Limits from docs/engine.md and docs/geometry.md: LIGGGHTS warns below 0.5° and aborts
/// below ~0.057°; we refuse anything under 1° so that no mesh comes near either.
inline constexpr double kMinAngleDeg = 1.0;
/// Relative volume tolerance against the CAD solid and the closed form.
inline constexpr double kVolumeTolerance = 0.005;

/// The volume tolerance for curved faces meshed with `points_per_circle` edges per full
/// circle: 0.5 %, or 1.25 x the chord deficit of an N-gon, (2 pi / N)^2 / 6, if larger
/// (coarse simulation meshes; at the default N = 40 it is 0.5 %).
[[nodiscard]] double volume_tolerance(int points_per_circle);

/// A line that a DEM surface's normals point towards (the bore's and the hopper's axes): the
/// engine's one-sided walls push a particle whose centre got behind a triangle back to the
/// side its normal points to (docs/engine.md, patch 0005), so a wall must face its particles.
struct FacingAxis {
  Point origin;     ///< m, a point of the line
  Point direction;  ///< the line's direction (any length)
};

/// Of a mesh's area, the shares whose normals point towards the axis and away from it (the
/// rest is parallel to it within 3°, such as the end walls of a bore).
struct FacingShares {
  double towards = 0, away = 0;
};

struct MeshRequirements {
  MeshKind kind = MeshKind::surface;
  double max_edge = 0;                         ///< m; 0 = no limit
  std::optional<double> cad_volume;            ///< m³, from OCC mass properties (solids)
  std::optional<double> closed_form_volume;    ///< m³, derived independently (solids)
  double volume_tolerance = kVolumeTolerance;  ///< relative, for both volume checks
  std::optional<FacingAxis> faces{};           ///< surfaces: normals point towards this axis
};

struct CheckResult {
  std::string name;  ///< "closed", "self_intersections", ...
  bool passed = false;
  std::string detail;  ///< what was measured
};

struct MeshReport {
  std::string name;
  MeshKind kind = MeshKind::surface;
  size_t triangles = 0;
  size_t vertices = 0;
  double min_edge = 0, max_edge = 0;  ///< m
  double min_angle_deg = 0;
  double area = 0;               ///< m²
  std::optional<double> volume;  ///< m³, solids
  Point bbox_min{}, bbox_max{};  ///< m
  std::vector<CheckResult> checks;

  [[nodiscard]] bool passed() const;
  /// "screw: closed failed (3 boundary edges); ..." for the failed checks.
  [[nodiscard]] std::string failures() const;
};

/// Makes the orientation consistent (gmsh's is not, on cut solids); solids are oriented
/// to bound their volume, normals outward. Returns false if the mesh cannot be oriented
/// (non-manifold), leaving it unchanged; check() then says why.
bool orient(TriangleMesh& mesh, MeshKind kind);

/// The area shares of `mesh` facing towards and away from `axis`.
[[nodiscard]] FacingShares facing_shares(const TriangleMesh& mesh, const FacingAxis& axis);

/// Flips every triangle of a consistently oriented mesh if more of its area faces away from
/// `axis` than towards it. Returns true if it flipped.
bool face_towards(TriangleMesh& mesh, const FacingAxis& axis);

/// Runs every check for the kind and measures the statistics.
[[nodiscard]] MeshReport check(const TriangleMesh& mesh, const std::string& name, const MeshRequirements& requirements);

}  // namespace designer::mesh
