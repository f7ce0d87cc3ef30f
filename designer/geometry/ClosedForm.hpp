#pragma once
// Closed-form volumes of the feed zone, derived independently of the CAD kernel, so that
// the meshes and the OCC solids can be checked against something neither of them made.

#include "designer/params/FeedZoneSpec.hpp"

namespace designer::geometry {

/// m³: the particle space inside the barrel: filling cylinder + cone frustum + nominal
/// cylinder + grooves + the hopper throat through the barrel wall (up to the tube's top,
/// y = outer radius).
[[nodiscard]] double bore_volume(const params::FeedZoneSpec& spec);

/// m³: the barrel part, i.e. the tube minus the bore (the throat is cut only inside the tube).
[[nodiscard]] double barrel_part_volume(const params::FeedZoneSpec& spec);

/// m³: the screw: its root of revolution plus each flight above it.
/// - Swept (one flight, cylindrical root): the flight is the screw-motion sweep of its
///   rectangular profile (volume = sweep angle x first moment of the profile about the
///   axis): pi · turns · land width · (r_tip² − r_root²). It starts 1 mm after the screw's
///   start and ends 1 mm + one land width before its end, with radial end faces.
/// - Lofted: every transverse section holds n lands of angle 2 pi · land width / lead over
///   the whole length, so the flights fill n · land width / lead of the annulus between the
///   local root and the tip: volume n · (w / lead) · (pi r_tip² L − root volume).
[[nodiscard]] double screw_volume(const params::FeedZoneSpec& spec);

/// m²: area inside a circle of radius rho and a strip |y| < a (x > 0 side only): the
/// cross-section of one groove out to radius rho. S(rho) = a sqrt(rho² − a²) + rho² asin(a/rho).
[[nodiscard]] double strip_area(double rho, double a);

}  // namespace designer::geometry
