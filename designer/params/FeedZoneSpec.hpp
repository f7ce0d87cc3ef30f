#pragma once
// Plain parameter structs of one feed-zone design. SI units inside (m, rad); the study file
// uses mm and degrees, converted in Parameters.cpp. Defaults are the documented choices of
// docs/physics.md §2 ([paper] = Thieleke & Bonten 2021, doi:10.3390/polym13101540).
//
// Coordinates used by every module: z is the screw axis, pointing downstream, z = 0 at the
// barrel's closed back wall; y points up (gravity is -y); the hopper sits on +y.

#include <numbers>
#include <vector>

namespace designer::params {

struct GrooveSpec {
  int count = 8;                       ///< axial grooves; 0 = smooth cone and bore [choice]
  double width = 4e-3;                 ///< m, chord width, parallel side walls [choice]
  double depth = 3e-3;                 ///< m, radial depth below the local bore [choice]
  double length_beyond_cone = 105e-3;  ///< m, how far they run into the nominal bore (3·D) [choice]
};

struct BarrelSpec {
  double d = 35e-3;        ///< m, nominal bore diameter D [paper]
  double d_z_max = 50e-3;  ///< m, filling-zone bore diameter D_Z,max [paper]
  double phi_z =
      10.0 * std::numbers::pi / 180.0;  ///< rad, cone half-angle phi_Z [paper value, half-angle is our choice]
  double filling_length = 80e-3;        ///< m, axial length of the filling zone [choice]
  double length = 360e-3;               ///< m, modelled barrel length from the back wall [choice]
  double wall_thickness = 15e-3;        ///< m, wall at the filling zone; outer diameter D_Z,max + 2·this [choice]
  GrooveSpec grooves;
};

struct HopperSpec {
  double opening_length = 60e-3;  ///< m, axial length of the opening in the barrel [choice]
  double opening_width = 30e-3;   ///< m, width across the axis [choice]
  double height = 100e-3;         ///< m, funnel height above the barrel [choice]
  double top_length = 120e-3;     ///< m, axial length of the funnel top [choice]
  double top_width = 100e-3;      ///< m, width of the funnel top [choice]
  double wall_thickness = 3e-3;   ///< m [choice]
};

struct ScrewSpec {
  int flights = 1;               ///< single-flighted [paper]
  double pitch = 35e-3;          ///< m, lead of one flight = D [choice]
  double flight_depth = 5e-3;    ///< m, channel depth: root diameter = D − 2·depth [choice]
  double flight_width = 3.5e-3;  ///< m, axial flight land width 0.1·D [choice]
  double clearance = 0.3e-3;     ///< m, radial gap between flight tip and nominal bore [choice]
  double length = 360e-3;        ///< m, from the back wall; ≤ barrel length [choice]
  /// m, extra channel depth under the filling zone: the root runs conically under the
  /// barrel's cone from there to the nominal root. 0: a cylindrical root [choice].
  double filling_extra_depth = 0;
};

struct MeshSpec {
  double max_size = 7e-3;      ///< m, largest triangle edge for DEM meshes [paper]
  int points_per_circle = 40;  ///< curvature refinement: edges per full circle [choice]
};

struct FeedZoneSpec {
  BarrelSpec barrel;
  HopperSpec hopper;
  ScrewSpec screw;
  MeshSpec mesh;
};

// Derived dimensions: the one place each is computed.
/// m, axial length of the compression cone, (D_Z,max − D) / (2 tan phi_Z).
[[nodiscard]] double cone_length(const BarrelSpec& barrel);
/// m, z where the cone ends and the nominal bore begins.
[[nodiscard]] double cone_end(const BarrelSpec& barrel);
/// m, z where the grooves end (= cone_end + length beyond the cone).
[[nodiscard]] double groove_end(const BarrelSpec& barrel);
/// m, outer diameter of the barrel tube.
[[nodiscard]] double barrel_outer_diameter(const BarrelSpec& barrel);
/// m, root diameter of the screw in the nominal bore.
[[nodiscard]] double screw_root_diameter(const FeedZoneSpec& spec);
/// m, root diameter of the screw under the filling zone (= the nominal root unless the root is
/// conical).
[[nodiscard]] double screw_filling_root_diameter(const FeedZoneSpec& spec);
/// m, root diameter at axial position z (m): the filling-zone root, then linear under the
/// barrel's cone, then the nominal root.
[[nodiscard]] double screw_root_diameter_at(const FeedZoneSpec& spec, double z);
/// true if the root is conical under the cone (screw.filling_extra_depth_mm > 0).
[[nodiscard]] bool screw_has_conical_root(const FeedZoneSpec& spec);
/// m, z of the conical root's kinks (end of the filling zone, end of the cone) that lie inside
/// the screw, ascending; none for a cylindrical root. Between them the root is linear in z.
[[nodiscard]] std::vector<double> screw_root_kinks(const FeedZoneSpec& spec);
/// true for one flight on a cylindrical root, which the CAD model sweeps along a helix and
/// fuses with the root; every other screw is lofted from transverse sections
/// (geometry/FeedZoneCad.cpp).
[[nodiscard]] bool screw_is_swept(const FeedZoneSpec& spec);
/// m, gap between each end of the screw and its flights: 1 mm on the swept screw (no faces
/// of the fuse coincide), 0 on a lofted one, whose flights run to both ends.
[[nodiscard]] double screw_flight_end_gap(const FeedZoneSpec& spec);
/// m, flight tip diameter, D − 2·clearance.
[[nodiscard]] double screw_tip_diameter(const FeedZoneSpec& spec);
/// m, z of the hopper opening's upstream edge (the opening is centred on the filling zone).
[[nodiscard]] double hopper_opening_start(const FeedZoneSpec& spec);
/// m², free cross-section of the nominal bore: the annulus between root and bore less the
/// flights' axial share, plus the grooves' cross-section when they reach the barrel's end (the
/// outlet). The conveying efficiency's denominator, with the loose bulk density and the lead.
[[nodiscard]] double free_area(const FeedZoneSpec& spec);

}  // namespace designer::params
