#pragma once
// A material as LIGGGHTS input: the per-type-pair properties of our two-stage law and the
// particle templates of its size distribution. Atom type 1 is the material, type 2 every
// wall (cup, die, barrel, screw).

#include <string>

#include "designer/materials/Material.hpp"

namespace designer::dem {

struct MaterialBlockOptions {
  materials::Shape shape = materials::Shape::sphere;
  double mass_scale = 1.0;  ///< density factor (a fidelity choice): dt grows with its root
  int seed = 1;             ///< replicate number: every LIGGGHTS seed of the block is a prime derived from it
  /// Factor on every force of the law at a given overlap (k11 and F12 together, so the knee
  /// stays at the same overlap): dt grows with 1/sqrt of it. A fidelity choice of the
  /// conveying simulations (docs/conveying.md); calibration keeps 1.
  double stiffness_scale = 1.0;
};

/// materials.in: `fix property/global` lines for types 1 and 2, `particletemplate/*` fixes
/// pts1..ptsN and the distribution `pdd` (mass-based fractions).
[[nodiscard]] std::string material_block(const materials::Material& material, const MaterialBlockOptions& options);

/// The largest bounding radius of the distribution's particles, m (neighbour skin, gaps).
[[nodiscard]] double largest_radius(const materials::Material& material, materials::Shape shape);

/// The first prime at or above 10007 + 1000·k, for LIGGGHTS seeds (primes > 10000); k < 2e6.
[[nodiscard]] int seed_prime(int k);

}  // namespace designer::dem
