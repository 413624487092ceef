// How well the kLST mapping holds in a full mesh: the CS184 pinned2 cloth (pinned at two
// corners) hangs for 3 s under mycloth and under each Bullet path; the static shapes are
// compared. mycloth runs without its 10 % deformation cap and self-collision, so both
// sides are the same springs and nothing else. The classic path's kLST is the fitted one
// (bullet_ref/klst_fit.h, made by clothcmp_calibrate_klst on this 20x20 cloth) unless a
// test asks for the single-link formula. docs/bullet-mapping.md quotes the full-size
// figures, printed by
//   bullet_sag_test --gtest_also_run_disabled_tests --gtest_filter='*FullSize*'
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "bullet_ref/bullet_ref.h"
#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using bullet_ref::Path;
using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::Vec3;

struct Sag {
  double sag = 0.0;      // m, pin height minus the lowest vertex
  double rms = 0.0;      // m, RMS vertex distance to mycloth's shape
  double max = 0.0;      // m, max vertex distance to mycloth's shape
  double elastic = 0.0;  // J, our elastic energy of the shape
};

struct Comparison {
  Sag mycloth, classic, deformable;
};

SceneDef pinned2(int grid, double ks,
                 clothcmp::KlstCalibration klst = clothcmp::KlstCalibration::fit) {
  SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/pinned2.json");
  scene.cloth.num_width_points = grid;
  scene.cloth.num_height_points = grid;
  scene.cloth.ks = ks;
  scene.cloth.pinned = {{0, 0}, {grid - 1, 0}};
  scene.mycloth.deformation_cap = false;
  scene.mycloth.self_collision = false;
  scene.bullet.klst_calibration = klst;
  return scene;
}

void settle(clothcmp::Solver& solver, double seconds) {
  const long steps = std::lround(seconds / solver.dt());
  for (long i = 0; i < steps; ++i) solver.step();
  ASSERT_FALSE(solver.failure().failed) << solver.name() << ": " << solver.failure().reason;
}

Sag measure(const Model& model, std::span<const Vec3> x, std::span<const Vec3> reference) {
  Sag s;
  double lowest = INFINITY, sum = 0.0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    lowest = std::min(lowest, x[i].y());
    const double d = (x[i] - reference[i]).norm();
    sum += d * d;
    s.max = std::max(s.max, d);
  }
  s.sag = model.initial_positions[model.pinned_indices[0]].y() - lowest;
  s.rms = std::sqrt(sum / model.vertex_count());
  s.elastic = clothcmp::elastic_energy(model, x);
  return s;
}

// mycloth against the classic path (and the deformable one unless `deformable` is false).
Comparison compare(int grid, double ks, bool deformable = true,
                   clothcmp::KlstCalibration klst = clothcmp::KlstCalibration::fit,
                   int piterations = 4) {
  SceneDef scene = pinned2(grid, ks, klst);
  scene.bullet.position_iterations = piterations;
  const Model model = clothcmp::build_model(scene);
  const double seconds = 3.0;
  auto mine = mycloth::make_solver(model, mycloth::options_from(scene));
  auto classic = bullet_ref::make_solver(Path::classic, model, scene);
  Comparison c;
  settle(*mine, seconds);
  settle(*classic, seconds);
  const auto reference = mine->positions();
  c.mycloth = measure(model, reference, reference);
  c.classic = measure(model, classic->positions(), reference);
  if (deformable) {
    auto solver = bullet_ref::make_solver(Path::deformable, model, scene);
    settle(*solver, seconds);
    c.deformable = measure(model, solver->positions(), reference);
  }
  return c;
}

double relative(const Sag& s, const Comparison& c) { return s.sag / c.mycloth.sag - 1.0; }

void print(const char* what, const Comparison& c) {
  const auto line = [&](const char* name, const Sag& s) {
    std::printf("%s %-18s sag %.4f m (%+.2f %%)  rms %.4f m  max %.4f m  elastic %.2f J\n", what,
                name, s.sag, 100.0 * (s.sag / c.mycloth.sag - 1.0), s.rms, s.max, s.elastic);
  };
  line("mycloth", c.mycloth);
  line("bullet-classic", c.classic);
  if (c.deformable.sag > 0.0) line("bullet-deformable", c.deformable);
}

// 20x20 keeps the suite fast. ks 5000 is a point of the fit's table, which was made on
// the full-size cloth (to 5e-5 there); on this coarser grid the fit gives +0.08 % and
// 1.2 mm RMS (the formula alone -1.06 % and 12 mm), the test allows 0.3 % and 3 mm.
TEST(BulletSag, ClassicMappingHoldsInAMesh) {
  const Comparison c = compare(20, 5000.0);
  print("20x20 ks 5000", c);
  EXPECT_NEAR(c.classic.sag, c.mycloth.sag, 0.003 * c.mycloth.sag);
  EXPECT_LT(c.classic.rms, 0.003);
  // The N/m spring force is the same physics as mycloth's: only the integrators differ.
  EXPECT_LT(c.deformable.rms, 1e-3);
}

// Between table points the factor is interpolated (in log ks and piterations): ks 2500
// lies between 1500 and 5000, piterations 7 between 4 and 10. Here the formula alone
// sags 2.2 % short (27 mm RMS); the interpolated full-size fit gives -0.17 % (4.9 mm;
// this grid's own best factor, 0.886, would give 0); allowed 0.3 % and 8 mm.
TEST(BulletSag, FittedKlstHoldsBetweenTablePoints) {
  const Comparison c = compare(20, 2500.0, false, clothcmp::KlstCalibration::fit, 7);
  print("20x20 ks 2500 piterations 7", c);
  EXPECT_NEAR(relative(c.classic, c), 0.0, 0.003);
  EXPECT_LT(c.classic.rms, 0.008);
}

// klst_calibration "formula" is the single-link formula alone, as before the fit: the
// 20x20 cloth at ks 5000 sags 1.06 % short of mycloth's, 12 mm RMS.
TEST(BulletSag, FormulaModeKeepsTheSingleLinkFormula) {
  const Comparison c = compare(20, 5000.0, false, clothcmp::KlstCalibration::formula);
  print("20x20 ks 5000 formula", c);
  EXPECT_NEAR(relative(c.classic, c), -0.0106, 0.0005);
  EXPECT_NEAR(c.classic.rms, 0.0119, 0.001);
}

// The factor the mapping applies is the fit's, every material's kLST is the formula at
// factor * ks, and settings() (hence summary.json) says so and where it came from.
TEST(BulletSag, FittedFactorIsAppliedAndShown) {
  const SceneDef scene = pinned2(20, 5000.0);
  const Model model = clothcmp::build_model(scene);
  const bullet_ref::KlstFit fit = bullet_ref::klst_fit(5000.0, 4);
  EXPECT_FALSE(fit.clamped);
  EXPECT_LT(fit.factor, 0.97) << "the formula's mesh is stiffer than the springs";
  EXPECT_GT(fit.factor, 0.8);
  auto solver = bullet_ref::make_solver(Path::classic, model, scene);
  const nlohmann::json s = solver->settings();
  const nlohmann::json& k = s.at("klst_calibration");
  EXPECT_EQ(k.at("mode"), "fit");
  EXPECT_EQ(k.at("factor").get<double>(), fit.factor);
  EXPECT_EQ(k.at("clamped"), false);
  EXPECT_NE(k.at("source").get<std::string>().find("bullet_ref/klst_fit.h"), std::string::npos);
  for (const nlohmann::json& m : s.at("materials")) {
    const double ks = m.at("ks").get<double>();
    EXPECT_EQ(m.at("ks_effective").get<double>(), fit.factor * ks);
    EXPECT_DOUBLE_EQ(m.at("kLST").get<double>(),
                     bullet_ref::klst_formula(
                         fit.factor * ks, m.at("inverse_mass_sum").get<double>(), solver->dt(), 4));
  }
  // Outside the table: clamped to its edge, and settings say so.
  const bullet_ref::KlstFit low = bullet_ref::klst_fit(100.0, 4);
  EXPECT_TRUE(low.clamped);
  EXPECT_EQ(low.factor, bullet_ref::klst_fit(500.0, 4).factor);
  EXPECT_NE(low.note.find("clamped"), std::string::npos);
  const bullet_ref::KlstFit many = bullet_ref::klst_fit(5000.0, 40);
  EXPECT_TRUE(many.clamped);
  EXPECT_EQ(many.factor, bullet_ref::klst_fit(5000.0, 10).factor);
  const Model soft = clothcmp::build_model(pinned2(20, 100.0));
  const nlohmann::json clamped =
      bullet_ref::to_json(bullet_ref::map_parameters(Path::classic, soft, pinned2(20, 100.0)));
  EXPECT_EQ(clamped.at("klst_calibration").at("clamped"), true);
}

// Formula mode gives today's kLST on the CS184 cloth (docs/bullet-mapping.md): 0.005635
// structural and shearing, 0.001140 bending, 0.002838 and 0.000571 on links to a pin.
TEST(BulletSag, FormulaModeGivesTheSingleLinkKlst) {
  SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/pinned2.json");
  scene.bullet.klst_calibration = clothcmp::KlstCalibration::formula;
  const Model model = clothcmp::build_model(scene);
  const bullet_ref::BulletParameters p = bullet_ref::map_parameters(Path::classic, model, scene);
  EXPECT_EQ(p.klst_factor, 1.0);
  const nlohmann::json j = bullet_ref::to_json(p);
  EXPECT_EQ(j.at("klst_calibration").at("mode"), "formula");
  double free_structural = 0, free_bending = 0, pin_structural = 0, pin_bending = 0;
  const double w_free = 2.0 * model.inverse_mass[model.index(1, 1)];
  for (const bullet_ref::LinkMaterial& m : p.materials) {
    const bool bending = m.kind == clothcmp::SpringKind::bending;
    const bool free = m.inverse_mass_sum == w_free;
    EXPECT_EQ(m.ks_effective, m.ks);
    (free ? (bending ? free_bending : free_structural) : (bending ? pin_bending : pin_structural)) =
        m.klst;
  }
  EXPECT_NEAR(free_structural, 0.005635, 5e-7);
  EXPECT_NEAR(free_bending, 0.001140, 5e-7);
  EXPECT_NEAR(pin_structural, 0.002838, 5e-7);
  EXPECT_NEAR(pin_bending, 0.000571, 5e-7);
}

// The scene key: "fit" by default, "formula" on request, anything else refused.
TEST(BulletSag, SceneKeyChoosesTheCalibration) {
  EXPECT_EQ(clothcmp::parse_scene(R"({"cloth": {}})", "t").bullet.klst_calibration,
            clothcmp::KlstCalibration::fit);
  EXPECT_EQ(
      clothcmp::parse_scene(R"({"cloth": {}, "bullet": {"klst_calibration": "formula"}})", "t")
          .bullet.klst_calibration,
      clothcmp::KlstCalibration::formula);
  EXPECT_THROW(
      clothcmp::parse_scene(R"({"cloth": {}, "bullet": {"klst_calibration": "guess"}})", "t"),
      clothcmp::SceneError);
}

// The full-size cloth with the fit (made on it) and with the formula alone.
// Full size between table points (ks 2500, piterations 7), classic only (about 40 s).
TEST(BulletSag, DISABLED_FullSizeBetweenTablePoints) {
  const Comparison fit = compare(50, 2500.0, false, clothcmp::KlstCalibration::fit, 7);
  print("50x50 ks 2500 piterations 7", fit);
  EXPECT_NEAR(relative(fit.classic, fit), 0.0, 0.003);
  print("50x50 ks 2500 piterations 7 formula",
        compare(50, 2500.0, false, clothcmp::KlstCalibration::formula, 7));
}

TEST(BulletSag, DISABLED_FullSize) {
  for (double ks : {500.0, 5000.0, 50000.0}) {
    const std::string name = "50x50 ks " + std::to_string(static_cast<int>(ks));
    print(name.c_str(), compare(50, ks));
    print((name + " formula").c_str(), compare(50, ks, false, clothcmp::KlstCalibration::formula));
  }
}

}  // namespace
