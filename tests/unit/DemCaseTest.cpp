// The case writer, material block, table reader and error extraction of the dem module
// (golden text of generated LIGGGHTS input; the runs themselves are tested with the engine).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "designer/dem/Case.hpp"
#include "designer/dem/MaterialBlock.hpp"
#include "designer/dem/Runner.hpp"
#include "designer/dem/Table.hpp"
#include "designer/materials/Material.hpp"

namespace designer::dem {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

materials::Material pe_virgin() {
  return materials::find_material(fs::path(DESIGNER_SOURCE_DIR) / "materials", "pe-hd-virgin");
}

TEST(DemCase, VarsAreExactAndCommented) {
  CaseWriter w("compression.in");
  w.number("dt", 1.7002848866922542e-05, "s, time step")
      .text("surface", "", "none")
      .text("integrator", "nve/superquadric integration_scheme 1", "x");
  const fs::path dir = fs::temp_directory_path() / ("designer-case-" + std::to_string(::getpid()));
  w.write(dir);
  const std::string vars = read(dir / "vars.in");
  EXPECT_NE(vars.find("variable dt               equal 1.7002848866922542e-05   # s, time step"), std::string::npos)
      << vars;
  EXPECT_NE(vars.find("variable surface          string \"\""), std::string::npos) << vars;
  EXPECT_NE(vars.find("string \"nve/superquadric integration_scheme 1\""), std::string::npos) << vars;
  EXPECT_EQ(read(dir / "compression.in"), read(templates_folder() / "compression.in"));
  fs::remove_all(dir);
}

TEST(DemCase, FingerprintChangesWithEveryInput) {
  CaseWriter a("compression.in"), b("compression.in"), c("compression.in");
  a.number("x", 1, "");
  b.number("x", 1, "");
  c.number("x", 1.0000001, "");
  EXPECT_EQ(a.fingerprint(), b.fingerprint());
  EXPECT_NE(a.fingerprint(), c.fingerprint());
  b.block("materials.in", "fix m1 ...\n");
  EXPECT_NE(a.fingerprint(), b.fingerprint());
}

TEST(DemCase, MaterialBlockGivesBothTypePairsAndTheSizeDistribution) {
  const auto m = pe_virgin();
  const std::string sphere = material_block(m, {materials::Shape::sphere, 100, 1});
  EXPECT_NE(sphere.find("coefficientRestitution peratomtypepair 2 0.87 0.83 0.83 0.83"), std::string::npos) << sphere;
  EXPECT_NE(sphere.find("coefficientFriction    peratomtypepair 2 0.498 0.303 0.303 0.303"), std::string::npos);
  EXPECT_NE(sphere.find("particletemplate/sphere"), std::string::npos);
  EXPECT_NE(sphere.find("density constant 94500"), std::string::npos);  // mass scaling x100
  EXPECT_NE(sphere.find("particledistribution/discrete/massbased"), std::string::npos);
  EXPECT_NE(sphere.find("pts1 0.25 pts2 0.5 pts3 0.25"), std::string::npos);
  const std::string sq = material_block(m, {materials::Shape::superquadric, 1, 1});
  EXPECT_NE(sq.find("shape constant 0.00215 0.00185 0.00115 blockiness constant 3 2"), std::string::npos) << sq;
  // Regrind: the spheres carry the bulk-density-matched density, the superquadrics the solid's.
  auto regrind = m;
  regrind.shape.sphere_density = 795;
  EXPECT_NE(material_block(regrind, {materials::Shape::sphere, 100, 1}).find("density constant 79500 "),
            std::string::npos);
  EXPECT_NE(material_block(regrind, {materials::Shape::superquadric, 1, 1}).find("density constant 945 "),
            std::string::npos);
  // Replicates get different seeds; all seeds are primes > 10000.
  EXPECT_NE(material_block(m, {materials::Shape::sphere, 1, 1}), material_block(m, {materials::Shape::sphere, 1, 2}));
  for (int k : {0, 1, 7, 170}) {
    const int p = seed_prime(k);
    EXPECT_GT(p, 10000);
    for (int d = 2; d * d <= p; ++d) ASSERT_NE(p % d, 0) << p;
  }
}

// The runner's progress reads the newest thermo row from the log while the engine runs; the
// log (like the screen output) is only written out when flushed, so every thermo_modify in a
// shipped template must say flush yes (a later thermo_style drops it, hence every one).
TEST(DemCase, EveryShippedTemplateFlushesTheLogAfterEachThermoLine) {
  size_t checked = 0;
  for (const auto& entry : fs::directory_iterator(templates_folder())) {
    if (entry.path().extension() != ".in") continue;
    std::ifstream in(entry.path());
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("thermo_modify", 0) != 0) continue;
      EXPECT_NE(line.find("flush yes"), std::string::npos) << entry.path().filename() << ": " << line;
      ++checked;
    }
  }
  EXPECT_GE(checked, 3u);  // common_setup.in once, conveying.in twice
}

TEST(DemCase, TableReaderTakesTitlesAndToleratesACutLastRow) {
  const fs::path file = fs::temp_directory_path() / ("designer-table-" + std::to_string(::getpid()) + ".txt");
  std::ofstream(file) << "z_die_m force_n ke_j\n0.05 1 0.1\n0.04 2 0.2\n0.03 3";
  const auto t = read_table(file);
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.column("force_n")[1], 2);
  EXPECT_THROW((void)t.column("torque"), std::runtime_error);
  fs::remove(file);
}

TEST(DemCase, EngineErrorLineIsExtracted) {
  EXPECT_EQ(engine_error("LIGGGHTS (Version ...)\nERROR: Lost atoms: original 300 current 299 (thermo.cpp:389)\n"),
            "Lost atoms: original 300 current 299 (thermo.cpp:389)");
  EXPECT_EQ(engine_error("ERROR on proc 0: Cannot open file die.stl (input_mesh_tri.cpp:83)\n"),
            "Cannot open file die.stl (input_mesh_tri.cpp:83)");
  EXPECT_EQ(engine_error("all good\n"), "");
}

}  // namespace
}  // namespace designer::dem
