// The material library: the shipped files load and carry provenance; bad files are refused
// with the key and line; derived values match hand-checked numbers.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "designer/core/Error.hpp"
#include "designer/materials/Material.hpp"

namespace designer::materials {
namespace {

namespace fs = std::filesystem;

fs::path library() {
  return fs::path(DESIGNER_SOURCE_DIR) / "materials";
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A copy of a shipped file with one line replaced, in a scratch folder.
fs::path edited(const std::string& name, const std::string& from, const std::string& to) {
  const fs::path dir = fs::temp_directory_path() / ("designer-materials-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string text = read(library() / (name + ".toml"));
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const fs::path file = dir / (name + ".toml");
  std::ofstream(file) << text;
  return file;
}

std::string problems(const fs::path& file) {
  try {
    (void)load_material(file);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Materials, ShippedLibraryHasThePapersFourMaterialsWithTable2Values) {
  const auto all = load_library(library());
  ASSERT_EQ(all.size(), 4u);
  const auto pe = find_material(library(), "pe-hd-virgin");
  EXPECT_DOUBLE_EQ(pe.solid.density, 945);
  EXPECT_DOUBLE_EQ(pe.solid.youngs_modulus, 850e6);
  EXPECT_DOUBLE_EQ(pe.particle.restitution, 0.87);
  EXPECT_DOUBLE_EQ(pe.wall.restitution, 0.83);
  EXPECT_DOUBLE_EQ(pe.wall.friction, 0.303);
  EXPECT_EQ(pe.wall.k11, pe.particle.k11);  // the wall law shares the particle law
  const auto pp = find_material(library(), "pp-regrind");
  EXPECT_DOUBLE_EQ(pp.particle.restitution, 0.81);
  EXPECT_DOUBLE_EQ(pp.p3.force, 47713);
  for (const auto& m : all) {
    EXPECT_EQ(m.provenance.count("contact.particle.k11_n_per_m"), 1u) << m.name;
    EXPECT_TRUE(m.provenance.at("solid.density_kg_m3").starts_with("published:")) << m.name;
  }
}

TEST(Materials, SuperquadricVolumeIsTheEllipsoidForBlockinessTwo) {
  ParticleShape s;
  s.semi_axes = {3e-3, 2e-3, 1e-3};
  s.blockiness = {2, 2};
  EXPECT_NEAR(superquadric_volume(s, 1.0), 4.0 / 3.0 * std::numbers::pi * 6e-9, 1e-15);
  EXPECT_NEAR(superquadric_volume(s, 2.0), 8 * superquadric_volume(s, 1.0), 1e-15);
  // Blockier shapes fill more of their box, never more than all of it.
  s.blockiness = {8, 8};
  EXPECT_GT(superquadric_volume(s, 1.0), 4.0 / 3.0 * std::numbers::pi * 6e-9);
  EXPECT_LT(superquadric_volume(s, 1.0), 8 * 6e-9);
}

TEST(Materials, ContactLawDerivesUnloadingStiffnessesAndContactTime) {
  auto m = find_material(library(), "pe-hd-virgin");
  const auto& law = m.particle;
  EXPECT_NEAR(law.k21(), law.ratio * law.k11 / (0.87 * 0.87), 1e-9 * law.k21());
  EXPECT_NEAR(law.k22(), law.k11 / (0.87 * 0.87), 1e-9 * law.k22());
  EXPECT_DOUBLE_EQ(law.k_max(), law.k21());  // the stiffest spring, for ratio > 1
  EXPECT_GT(m.wall.k21(), law.k21());        // walls: lower restitution, stiffer unloading
  // π·sqrt(m*/k): 100 times the mass gives 10 times the contact time.
  EXPECT_NEAR(contact_time(m, Shape::sphere, 100.0), 10 * contact_time(m, Shape::sphere, 1.0), 1e-12);
  const double m_small = smallest_particle_mass(m, Shape::sphere);
  EXPECT_NEAR(contact_time(m, Shape::sphere), std::numbers::pi * std::sqrt(0.5 * m_small / m.wall.k_max()), 1e-15);
  EXPECT_GT(mean_particle_mass(m, Shape::sphere), m_small);
}

TEST(Materials, RegrindSpheresAreLighterThanTheirSolidSoThatTheyPackToTheBulkDensity) {
  const auto virgin = find_material(library(), "pe-hd-virgin");
  const auto regrind = find_material(library(), "pe-hd-regrind");
  EXPECT_DOUBLE_EQ(particle_density(virgin, Shape::sphere), virgin.solid.density);
  EXPECT_DOUBLE_EQ(particle_density(regrind, Shape::superquadric), regrind.solid.density);
  EXPECT_LT(particle_density(regrind, Shape::sphere), regrind.solid.density);
  // Same volumes, so the masses (and the time step's reduced mass) follow the density.
  EXPECT_NEAR(mean_particle_mass(regrind, Shape::sphere) / mean_particle_mass(regrind, Shape::superquadric),
              regrind.shape.sphere_density / regrind.solid.density, 1e-12);
  EXPECT_LT(contact_time(regrind, Shape::sphere), contact_time(regrind, Shape::superquadric));
}

TEST(Materials, DumpedFileReadsBackToTheSameMaterial) {
  auto m = find_material(library(), "pp-virgin");
  m.particle.k11 = m.wall.k11 = 123456.5;
  m.provenance["contact.particle.k11_n_per_m"] = "calibrated: test on 2026-01-01";
  const fs::path dir = fs::temp_directory_path() / ("designer-dump-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "pp-virgin.toml") << dump_material(m);
  const auto back = load_material(dir / "pp-virgin.toml");
  EXPECT_DOUBLE_EQ(back.particle.k11, 123456.5);
  EXPECT_DOUBLE_EQ(back.shape.sphere_diameter, m.shape.sphere_diameter);
  EXPECT_EQ(back.provenance.at("contact.particle.k11_n_per_m"), "calibrated: test on 2026-01-01");
  fs::remove_all(dir);
}

TEST(Materials, BadValuesAreRefusedWithKeyLineAndRange) {
  EXPECT_NE(problems(edited("pe-hd-virgin", "restitution = 0.87", "restitution = 1.5"))
                .find("pe-hd-virgin.toml:41: contact.particle.restitution = 1.5: must be in (0, 1]"),
            std::string::npos)
      << problems(edited("pe-hd-virgin", "restitution = 0.87", "restitution = 1.5"));
  EXPECT_NE(problems(edited("pe-hd-virgin", "f12_n = ", "f12_n = -")).find("contact.particle.f12_n = -"),
            std::string::npos);
  EXPECT_NE(
      problems(edited("pe-hd-virgin", "blockiness = [3.0, 2.0]", "blockiness = [1.5, 2.0]")).find("must both be >= 2"),
      std::string::npos);
  EXPECT_NE(problems(edited("pe-hd-virgin", "sphere_diameter_mm = 3.5370", "sphere_diameter_mm = 3.0"))
                .find("volume-equivalent diameter"),
            std::string::npos);
  EXPECT_NE(problems(edited("pe-hd-regrind", "sphere_density_kg_m3 = 795.0", "sphere_density_kg_m3 = 1000"))
                .find("shape.sphere_density_kg_m3 = 1000: must be in (100, 945]"),
            std::string::npos);
  EXPECT_NE(problems(edited("pe-hd-virgin", "friction = 0.498", "friction = 0.498\nfriciton = 0.4"))
                .find("contact.particle.friciton: unknown key"),
            std::string::npos);
  EXPECT_NE(problems(edited("pe-hd-virgin", "\"solid.poissons_ratio\" = \"published: Table 2\"\n", ""))
                .find("solid.poissons_ratio: has no provenance"),
            std::string::npos);
  EXPECT_NE(problems(edited("pe-hd-virgin", "density_kg_m3 = 945.0", "density_kg_m3 = \"heavy\""))
                .find("solid.density_kg_m3: wrong type: expected a number"),
            std::string::npos);
}

TEST(Materials, UnknownMaterialNamesTheKnownOnes) {
  try {
    (void)find_material(library(), "pvc");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--material = pvc: unknown material"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("pe-hd-regrind"), std::string::npos);
  }
}

}  // namespace
}  // namespace designer::materials
