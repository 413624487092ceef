// Scene loading: the CS184 starter scenes load with CS184's meaning, our sections
// default to CS184's constants, and every bad input is one SceneError line naming the
// file, the JSON path and what was expected (the same files through the clothcmp command:
// cli_scene_test.cpp).
#include "core/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/model.h"
#include "tests/bad_scenes.h"
#include "tests/test_files.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;

std::string scene_path(const std::string& name) {
  return std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + name;
}

using test_files::read_text;

// The message of the SceneError that parsing `text` throws ("" if it does not throw).
std::string parse_error(const std::string& text, const std::string& source = "test.json") {
  try {
    parse_scene(text, source);
  } catch (const SceneError& error) {
    return error.what();
  }
  return "";
}

void expect_cs184_cloth(const ClothDef& cloth, Orientation orientation) {
  EXPECT_EQ(cloth.width, 1.0);
  EXPECT_EQ(cloth.height, 1.0);
  EXPECT_EQ(cloth.num_width_points, 50);
  EXPECT_EQ(cloth.num_height_points, 50);
  EXPECT_EQ(cloth.thickness, 0.0095);
  EXPECT_EQ(cloth.orientation, orientation);
  EXPECT_EQ(cloth.density, 150.0);
  EXPECT_EQ(cloth.ks, 5000.0);
  EXPECT_EQ(cloth.damping, 0.2);
  EXPECT_TRUE(cloth.enable_structural);
  EXPECT_TRUE(cloth.enable_shearing);
  EXPECT_TRUE(cloth.enable_bending);
}

void expect_cs184_simulation(const SceneDef& scene) {
  EXPECT_EQ(scene.simulation.frames_per_second, 90.0);
  EXPECT_EQ(scene.steps_per_frame(), 30);
  EXPECT_DOUBLE_EQ(scene.step_dt(), 1.0 / 2700.0);
  EXPECT_EQ(scene.frame_count(), 270);
  EXPECT_EQ(scene.simulation.gravity, Vec3(0.0, -9.8, 0.0));
}

void expect_vec(const Vec3& actual, const Vec3& expected) {
  EXPECT_EQ(actual.x(), expected.x());
  EXPECT_EQ(actual.y(), expected.y());
  EXPECT_EQ(actual.z(), expected.z());
}

TEST(SceneCs184, SphereHasOneSphereAndNoPins) {
  const SceneDef scene = load_scene(scene_path("cs184/sphere.json"));
  expect_cs184_cloth(scene.cloth, Orientation::horizontal);
  EXPECT_TRUE(scene.cloth.pinned.empty());
  ASSERT_EQ(scene.spheres.size(), 1u);
  expect_vec(scene.spheres[0].origin, Vec3(0.5, 0.2, 0.5));
  EXPECT_EQ(scene.spheres[0].radius, 0.2);
  EXPECT_EQ(scene.spheres[0].friction, 0.3);
  EXPECT_TRUE(scene.planes.empty());
  expect_cs184_simulation(scene);
  EXPECT_TRUE(scene.mycloth.self_collision);  // CS184 runs it on every scene
  EXPECT_EQ(scene.source, scene_path("cs184/sphere.json"));
}

TEST(SceneCs184, PlaneHasOnePlane) {
  const SceneDef scene = load_scene(scene_path("cs184/plane.json"));
  expect_cs184_cloth(scene.cloth, Orientation::horizontal);
  EXPECT_TRUE(scene.spheres.empty());
  ASSERT_EQ(scene.planes.size(), 1u);
  expect_vec(scene.planes[0].point, Vec3::Zero());
  expect_vec(scene.planes[0].normal, Vec3::UnitY());
  EXPECT_EQ(scene.planes[0].friction, 0.5);
}

TEST(SceneCs184, PinnedScenesPinTheirCorners) {
  const SceneDef two = load_scene(scene_path("cs184/pinned2.json"));
  expect_cs184_cloth(two.cloth, Orientation::horizontal);
  const std::vector<std::array<int, 2>> two_pins{{0, 0}, {49, 0}};
  EXPECT_EQ(two.cloth.pinned, two_pins);
  EXPECT_TRUE(two.spheres.empty());
  EXPECT_TRUE(two.planes.empty());

  const SceneDef four = load_scene(scene_path("cs184/pinned4.json"));
  expect_cs184_cloth(four.cloth, Orientation::horizontal);
  const std::vector<std::array<int, 2>> four_pins{{0, 0}, {49, 0}, {0, 49}, {49, 49}};
  EXPECT_EQ(four.cloth.pinned, four_pins);
}

TEST(SceneCs184, SelfCollisionIsVerticalOnThePlane) {
  const SceneDef scene = load_scene(scene_path("cs184/selfCollision.json"));
  expect_cs184_cloth(scene.cloth, Orientation::vertical);
  ASSERT_EQ(scene.planes.size(), 1u);
  expect_vec(scene.planes[0].normal, Vec3::UnitY());
  EXPECT_EQ(scene.planes[0].friction, 0.5);
  EXPECT_TRUE(scene.mycloth.self_collision);
}

TEST(SceneDrape, SphereAndPlaneDrapesAreTheCs184ScenesWithoutSelfCollision) {
  for (const char* name : {"sphere", "plane"}) {
    SCOPED_TRACE(name);
    const SceneDef cs184 = load_scene(scene_path(std::string("cs184/") + name + ".json"));
    const SceneDef drape = load_scene(scene_path(std::string("drape_") + name + ".json"));
    expect_cs184_cloth(drape.cloth, Orientation::horizontal);
    expect_cs184_simulation(drape);
    EXPECT_EQ(drape.simulation.duration, 3.0);
    EXPECT_FALSE(drape.mycloth.self_collision);
    ASSERT_EQ(drape.spheres.size(), cs184.spheres.size());
    ASSERT_EQ(drape.planes.size(), cs184.planes.size());
    for (std::size_t i = 0; i < drape.spheres.size(); ++i) {
      expect_vec(drape.spheres[i].origin, cs184.spheres[i].origin);
      EXPECT_EQ(drape.spheres[i].radius, cs184.spheres[i].radius);
      EXPECT_EQ(drape.spheres[i].friction, cs184.spheres[i].friction);
    }
    for (std::size_t i = 0; i < drape.planes.size(); ++i) {
      expect_vec(drape.planes[i].point, cs184.planes[i].point);
      expect_vec(drape.planes[i].normal, cs184.planes[i].normal);
      EXPECT_EQ(drape.planes[i].friction, cs184.planes[i].friction);
    }
  }
}

TEST(SceneDefaults, EmptyClothGetsEveryCs184Default) {
  const SceneDef scene = parse_scene(R"({"cloth": {}})", "defaults.json");
  expect_cs184_cloth(scene.cloth, Orientation::horizontal);
  EXPECT_TRUE(scene.cloth.pinned.empty());
  EXPECT_TRUE(scene.spheres.empty());
  EXPECT_TRUE(scene.planes.empty());
  expect_cs184_simulation(scene);
  EXPECT_FALSE(scene.simulation.dt.has_value());
  EXPECT_EQ(scene.simulation.duration, 3.0);
  EXPECT_EQ(scene.mycloth.integrator, Integrator::verlet);
  EXPECT_EQ(scene.mycloth.damping_model, StepLaw::per_step);   // CS184's percent per step
  EXPECT_EQ(scene.mycloth.friction_model, StepLaw::per_step);  // CS184's (1 - f) per step
  EXPECT_TRUE(scene.mycloth.deformation_cap);
  EXPECT_EQ(scene.mycloth.deformation_cap_ratio, 1.1);
  EXPECT_EQ(scene.mycloth.bending_scale, 0.2);
  EXPECT_TRUE(scene.mycloth.self_collision);
  EXPECT_FALSE(scene.bullet.dt.has_value());
  EXPECT_FALSE(scene.bullet.substeps_per_frame.has_value());
  EXPECT_EQ(scene.bullet.deformable_mode, DeformableMode::explicit_);
  EXPECT_TRUE(scene.compare.runs.empty());
  EXPECT_EQ(scene.source, "defaults.json");
  EXPECT_EQ(scene.text, R"({"cloth": {}})");  // kept for scene overrides
}

TEST(SceneExtensions, OurSectionsAreRead) {
  const SceneDef scene = parse_scene(R"({
    "cloth": {"num_width_points": 8, "num_height_points": 4, "orientation": 1,
              "enable_bending": false, "pinned": [[7, 3]]},
    "simulation": {"frames_per_second": 60, "steps_per_frame": 10, "duration": 0.5,
                   "gravity": [0, 0, -1]},
    "mycloth": {"integrator": "symplectic_euler", "damping_model": "per_second",
                "friction_model": "per_second", "deformation_cap": false,
                "deformation_cap_ratio": 1.5, "bending_scale": 0, "self_collision": false},
    "bullet": {"position_iterations": 10, "margin": 0, "sdf_voxel": 0.05,
               "contact_hardness": 0.5, "deformable_mode": "implicit"},
    "compare": {"frames": [0, 30]}
  })",
                                     "ext.json");
  EXPECT_EQ(scene.cloth.num_width_points, 8);
  EXPECT_EQ(scene.cloth.num_height_points, 4);
  EXPECT_EQ(scene.cloth.orientation, Orientation::vertical);
  EXPECT_FALSE(scene.cloth.enable_bending);
  EXPECT_EQ(scene.cloth.pinned, (std::vector<std::array<int, 2>>{{7, 3}}));
  EXPECT_EQ(scene.steps_per_frame(), 10);
  EXPECT_DOUBLE_EQ(scene.step_dt(), 1.0 / 600.0);
  EXPECT_EQ(scene.frame_count(), 30);
  EXPECT_EQ(scene.simulation.gravity, Vec3(0, 0, -1));
  EXPECT_EQ(scene.mycloth.integrator, Integrator::symplectic_euler);
  EXPECT_EQ(scene.mycloth.damping_model, StepLaw::per_second);
  EXPECT_EQ(scene.mycloth.friction_model, StepLaw::per_second);
  EXPECT_FALSE(scene.mycloth.deformation_cap);
  EXPECT_EQ(scene.mycloth.deformation_cap_ratio, 1.5);
  EXPECT_EQ(scene.mycloth.bending_scale, 0.0);
  EXPECT_FALSE(scene.mycloth.self_collision);
  EXPECT_EQ(scene.bullet.position_iterations, 10);
  EXPECT_EQ(scene.bullet.margin, 0.0);
  EXPECT_EQ(scene.bullet.sdf_voxel, 0.05);
  EXPECT_EQ(scene.bullet.contact_hardness, 0.5);
  EXPECT_EQ(scene.bullet.deformable_mode, DeformableMode::implicit);
}

TEST(SceneExtensions, ExplicitDtSetsTheStepsPerFrame) {
  const SceneDef scene =
      parse_scene(R"({"cloth": {}, "simulation": {"dt": 0.0005555555555555556}})", "dt.json");
  ASSERT_TRUE(scene.simulation.dt.has_value());
  EXPECT_EQ(scene.step_dt(), 0.0005555555555555556);
  EXPECT_EQ(scene.steps_per_frame(), 20);
  EXPECT_EQ(scene.simulation.steps_per_frame, 20);

  // Both given and consistent is fine.
  const SceneDef both = parse_scene(
      R"({"cloth": {}, "simulation": {"dt": 0.0005555555555555556, "steps_per_frame": 20}})",
      "both.json");
  EXPECT_EQ(both.steps_per_frame(), 20);

  // A given dt that divides the frame within the tolerance (here 1e-12 off) is converted:
  // the scene's step is exactly the frame interval over the steps, as with steps_per_frame.
  const SceneDef rounded =
      parse_scene(R"({"cloth": {}, "simulation": {"dt": 0.000555555555556}})", "dt.json");
  EXPECT_EQ(*rounded.simulation.dt, 0.000555555555556);
  EXPECT_EQ(rounded.steps_per_frame(), 20);
  EXPECT_EQ(rounded.step_dt(), rounded.frame_interval() / 20);
  EXPECT_NE(rounded.step_dt(), 0.000555555555556);
}

TEST(SceneExtensions, EveryIntegratorAndStepLawIsNamed) {
  const std::pair<const char*, Integrator> integrators[] = {
      {"verlet", Integrator::verlet},
      {"symplectic_euler", Integrator::symplectic_euler},
      {"implicit_euler", Integrator::implicit_euler},
      {"xpbd", Integrator::xpbd}};
  for (const auto& [name, integrator] : integrators) {
    const SceneDef scene = parse_scene(
        std::string(R"({"cloth": {}, "mycloth": {"integrator": ")") + name + "\"}}", "i.json");
    EXPECT_EQ(scene.mycloth.integrator, integrator) << name;
    EXPECT_STREQ(integrator_name(integrator), name);
  }
  EXPECT_STREQ(step_law_name(StepLaw::per_step), "per_step");
  EXPECT_STREQ(step_law_name(StepLaw::per_second), "per_second");
}

// compare.runs: each entry a RunSpec in either form, its origin naming the file and the
// entry's JSON path (core_run_spec_test tests the parsing itself).
TEST(SceneExtensions, CompareRunsAreReadInOrder) {
  const SceneDef scene = parse_scene(R"({"cloth": {}, "compare": {"runs": [
    "mycloth:integrator=\"xpbd\":/cloth/ks=50000",
    {"solver": "bullet-classic", "label": "classic", "options": {"position_iterations": 8},
     "scene": {"cloth": {"damping": 0.5}}}
  ]}})",
                                     "runs.json");
  ASSERT_EQ(scene.compare.runs.size(), 2u);
  const RunSpec& first = scene.compare.runs[0];
  EXPECT_EQ(first.solver, "mycloth");
  EXPECT_EQ(first.label, "");
  ASSERT_EQ(first.options.size(), 1u);
  EXPECT_EQ(first.options[0].first, "integrator");
  EXPECT_EQ(first.options[0].second, "xpbd");
  EXPECT_EQ(first.scene_patch, nlohmann::json::parse(R"({"cloth": {"ks": 50000}})"));
  EXPECT_EQ(first.origin, "runs.json: /compare/runs/0");
  const RunSpec& second = scene.compare.runs[1];
  EXPECT_EQ(second.solver, "bullet-classic");
  EXPECT_EQ(second.label, "classic");
  ASSERT_EQ(second.options.size(), 1u);
  EXPECT_EQ(second.options[0].first, "position_iterations");
  EXPECT_EQ(second.options[0].second, 8);
  EXPECT_EQ(second.scene_patch, nlohmann::json::parse(R"({"cloth": {"damping": 0.5}})"));
  EXPECT_EQ(second.origin, "runs.json: /compare/runs/1");
}

// compare.regress.runs: the runs regress guards, read like compare.runs and named by their
// own path; absent, regress falls back to compare.runs (compare/regress/baseline.h).
TEST(SceneExtensions, RegressRunsAreReadBesideCompareRuns) {
  const SceneDef scene = parse_scene(R"({"cloth": {}, "compare": {"runs": ["mycloth"],
    "regress": {"runs": ["mycloth:integrator=xpbd:label=xpbd", "bullet-classic"]}}})",
                                     "regress_runs.json");
  ASSERT_EQ(scene.compare.runs.size(), 1u);
  ASSERT_EQ(scene.compare.regress.runs.size(), 2u);
  EXPECT_EQ(scene.compare.regress.runs[0].label, "xpbd");
  EXPECT_EQ(scene.compare.regress.runs[0].origin, "regress_runs.json: /compare/regress/runs/0");
  EXPECT_EQ(scene.compare.regress.runs[1].solver, "bullet-classic");
  EXPECT_TRUE(parse_scene(R"({"cloth": {}})", "none.json").compare.regress.runs.empty());

  EXPECT_EQ(parse_error(R"({"cloth": {}, "compare": {"regress": {"runs": []}}})", "r.json"),
            "r.json: /compare/regress/runs: expected a non-empty array of runs, got []");
  const std::string bad_entry =
      parse_error(R"({"cloth": {}, "compare": {"regress": {"runs": [3]}}})", "r.json");
  EXPECT_EQ(bad_entry.rfind("r.json: /compare/regress/runs/0: ", 0), 0u) << bad_entry;
  EXPECT_EQ(bad_entry.find('\n'), std::string::npos) << bad_entry;
}

// structural_scale and shearing_scale scale their kind's stiffness as bending_scale does,
// in the model every solver builds from (Bullet's mapping reads the same kind_stiffness).
TEST(SceneExtensions, SpringScalesScaleTheirKindsStiffness) {
  const SceneDef plain = parse_scene(R"({"cloth": {"ks": 1000}})", "plain.json");
  EXPECT_EQ(plain.mycloth.structural_scale, 1.0);
  EXPECT_EQ(plain.mycloth.shearing_scale, 1.0);
  const SceneDef scaled = parse_scene(R"({"cloth": {"ks": 1000}, "mycloth":
    {"structural_scale": 1.5, "shearing_scale": 0.25, "bending_scale": 0.5}})",
                                      "scaled.json");
  const Model model = build_model(scaled);
  EXPECT_EQ(model.kind_stiffness[static_cast<int>(SpringKind::structural)], 1500.0);
  EXPECT_EQ(model.kind_stiffness[static_cast<int>(SpringKind::shearing)], 250.0);
  EXPECT_EQ(model.kind_stiffness[static_cast<int>(SpringKind::bending)], 500.0);
  EXPECT_EQ(build_model(plain).kind_stiffness[static_cast<int>(SpringKind::shearing)], 1000.0);
  EXPECT_EQ(parse_error(R"({"cloth": {}, "mycloth": {"shearing_scale": -1}})", "s.json"),
            "s.json: /mycloth/shearing_scale: expected a number >= 0, got -1");
}

// pin_offset: the pins hold their vertices off the grid, the springs keep the grid's rest
// lengths (so the cloth starts stretched between them).
TEST(SceneExtensions, PinOffsetMovesOnlyThePinnedVertices) {
  const std::string grid = R"("num_width_points": 3, "num_height_points": 3, "pinned": [[0, 0]])";
  const Model plain = build_model(parse_scene("{\"cloth\": {" + grid + "}}", "plain.json"));
  const Model moved = build_model(
      parse_scene("{\"cloth\": {" + grid + R"(, "pin_offset": [0.01, 0, -0.02]}})", "pin.json"));
  EXPECT_EQ(moved.initial_positions[0], plain.initial_positions[0] + Vec3(0.01, 0.0, -0.02));
  for (std::size_t i = 1; i < moved.initial_positions.size(); ++i) {
    EXPECT_EQ(moved.initial_positions[i], plain.initial_positions[i]) << i;
  }
  ASSERT_EQ(moved.springs.size(), plain.springs.size());
  for (std::size_t s = 0; s < moved.springs.size(); ++s) {
    EXPECT_EQ(moved.springs[s].rest_length, plain.springs[s].rest_length) << s;
  }
}

TEST(SceneExtensions, BulletDtAndSubstepsFillEachOther) {
  const SceneDef from_substeps =
      parse_scene(R"({"cloth": {}, "bullet": {"substeps_per_frame": 9}})", "b.json");
  ASSERT_TRUE(from_substeps.bullet.dt.has_value());
  EXPECT_DOUBLE_EQ(*from_substeps.bullet.dt, 1.0 / 810.0);
  EXPECT_EQ(from_substeps.bullet.substeps_per_frame, 9);

  const SceneDef from_dt =
      parse_scene(R"({"cloth": {}, "bullet": {"dt": 0.0012345679012345679}})", "b.json");
  EXPECT_EQ(from_dt.bullet.substeps_per_frame, 9);

  EXPECT_NE(parse_error(R"({"cloth": {}, "bullet": {"dt": 0.0012345679012345679,
                                                    "substeps_per_frame": 10}})")
                .find("test.json: /bullet/dt: expected"),
            std::string::npos);
}

TEST(SceneExtensions, CollidersListCs184sOneFirstAndNormalisePlanes) {
  const SceneDef scene = parse_scene(R"({
    "cloth": {},
    "spheres": [{"origin": [1, 2, 3], "radius": 0.5, "friction": 0},
                {"origin": [4, 5, 6], "radius": 0.25, "friction": 1}],
    "sphere": {"origin": [0.5, 0.2, 0.5], "radius": 0.2, "friction": 0.3},
    "planes": [{"point": [0, -1, 0], "normal": [0, 0, 1e-200], "friction": 0.1}],
    "plane": {"point": [0, 0, 0], "normal": [3, 4, 0], "friction": 0.5}
  })",
                                     "colliders.json");
  ASSERT_EQ(scene.spheres.size(), 3u);
  EXPECT_EQ(scene.spheres[0].radius, 0.2);
  EXPECT_EQ(scene.spheres[1].radius, 0.5);
  EXPECT_EQ(scene.spheres[2].radius, 0.25);
  ASSERT_EQ(scene.planes.size(), 2u);
  EXPECT_NEAR(scene.planes[0].normal.x(), 0.6, 1e-15);
  EXPECT_NEAR(scene.planes[0].normal.y(), 0.8, 1e-15);
  EXPECT_EQ(scene.planes[1].normal, Vec3::UnitZ());  // tiny but not zero
  for (const PlaneDef& plane : scene.planes) EXPECT_NEAR(plane.normal.norm(), 1.0, 1e-15);
}

TEST(SceneExtensions, IntegralFloatsCountAsIntegers) {
  const SceneDef scene =
      parse_scene(R"({"cloth": {"num_width_points": 50.0, "pinned": [[1e1, 0]]}})", "i.json");
  EXPECT_EQ(scene.cloth.num_width_points, 50);
  EXPECT_EQ(scene.cloth.pinned[0][0], 10);
}

using testing_data::bad_scene_dir;
using testing_data::bad_scene_name;
using testing_data::BadScene;
using testing_data::kBadScenes;

class SceneBadFile : public testing::TestWithParam<BadScene> {};

TEST_P(SceneBadFile, IsRejectedWithItsPathAndExpectation) {
  const BadScene& bad = GetParam();
  const std::string file = (bad_scene_dir() / bad.file).string();
  try {
    load_scene(file);
    FAIL() << file << " loaded";
  } catch (const SceneError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind(file + ": " + bad.path + ": ", 0), 0u) << message;
    EXPECT_NE(message.find(bad.expectation), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

INSTANTIATE_TEST_SUITE_P(Files, SceneBadFile, testing::ValuesIn(kBadScenes), bad_scene_name);

TEST(SceneBadFiles, EveryFileIsInTheTable) {
  std::set<std::string> listed;
  for (const BadScene& bad : kBadScenes) listed.insert(bad.file);
  std::set<std::string> present;
  for (const auto& entry : fs::directory_iterator(bad_scene_dir())) {
    present.insert(entry.path().filename().string());
  }
  EXPECT_EQ(listed, present);
  EXPECT_GE(present.size(), 14u);
}

TEST(SceneBadFiles, MissingFileAndDirectoryAreOneLine) {
  const std::string missing = (bad_scene_dir() / "no_such_scene.json").string();
  try {
    load_scene(missing);
    FAIL();
  } catch (const SceneError& error) {
    EXPECT_EQ(std::string(error.what()), missing + ": cannot open: No such file or directory");
  }
  try {
    load_scene(bad_scene_dir().string());
    FAIL();
  } catch (const SceneError& error) {
    EXPECT_EQ(std::string(error.what()),
              bad_scene_dir().string() + ": expected a regular file, got a directory");
  }
}

TEST(SceneMessages, FarOffKeyListsTheKnownOnes) {
  const std::string message = parse_error(R"({"cloth": {}, "wind": [1, 0, 0]})");
  EXPECT_NE(message.find("test.json: /wind: unknown key; expected one of \"cloth\", \"sphere\""),
            std::string::npos)
      << message;
  EXPECT_NE(parse_error(R"({"cloth": {"KS": 1}})").find("did you mean \"ks\"?"), std::string::npos);
}

TEST(SceneMessages, KeysNeedingEscapesStayOnOneLineAsPointers) {
  const std::string message = parse_error("{\"cloth\": {\"a/b~c\\nd\": 1}}");
  EXPECT_NE(message.find("/cloth/a~1b~0c\\nd: unknown key"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

TEST(SceneMessages, LongStringsAreShortened) {
  const std::string message =
      parse_error(R"({"cloth": {"ks": ")" + std::string(10000, 'x') + "\"}}");
  EXPECT_LT(message.size(), 200u) << message;
  EXPECT_NE(message.find("/cloth/ks: expected a number > 0, got \"xxx"), std::string::npos);
}

TEST(SceneMessages, DerivedPointMassMustBeFinite) {
  const std::string message =
      parse_error(R"({"cloth": {"width": 1e200, "height": 1e200, "density": 1e200}})");
  EXPECT_NE(message.find("/cloth/density: expected width*height*density/points"), std::string::npos)
      << message;
}

TEST(SceneMessages, HugeIntegersAreOutOfRangeNotWrapped) {
  for (const char* value : {"4294967346", "18446744073709551615", "1e20", "-9223372036854775808"}) {
    const std::string message =
        parse_error(std::string(R"({"cloth": {"num_width_points": )") + value + "}}");
    EXPECT_NE(message.find("/cloth/num_width_points: expected an integer in [1, 16777216]"),
              std::string::npos)
        << value << ": " << message;
  }
}

// Invariants every scene that loads must satisfy, whatever the text was.
void expect_valid(const SceneDef& scene) {
  const long long points =
      static_cast<long long>(scene.cloth.num_width_points) * scene.cloth.num_height_points;
  EXPECT_GE(points, 2);
  EXPECT_LE(points, 1LL << 24);
  EXPECT_GT(scene.cloth.ks, 0.0);
  EXPECT_GE(scene.steps_per_frame(), 1);
  EXPECT_GE(scene.frame_count(), 1);
  EXPECT_TRUE(std::isfinite(scene.step_dt()) && scene.step_dt() > 0.0);
  for (const PlaneDef& plane : scene.planes) EXPECT_NEAR(plane.normal.norm(), 1.0, 1e-12);
  for (const SphereDef& sphere : scene.spheres) EXPECT_GT(sphere.radius, 0.0);
  for (const auto& pin : scene.cloth.pinned) {
    EXPECT_TRUE(pin[0] >= 0 && pin[0] < scene.cloth.num_width_points);
    EXPECT_TRUE(pin[1] >= 0 && pin[1] < scene.cloth.num_height_points);
  }
}

// Parses `text` and requires either a valid scene or a one-line SceneError.
void expect_clean(const std::string& text) {
  try {
    expect_valid(parse_scene(text, "fuzz.json"));
  } catch (const SceneError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind("fuzz.json: ", 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  } catch (...) {
    ADD_FAILURE() << "not a SceneError for: " << text;
  }
}

TEST(SceneRobustness, EveryPrefixIsRejectedCleanly) {
  const std::string text = read_text(scene_path("drape_sphere.json"));
  for (std::size_t n = 0; n < text.size(); ++n) {
    const std::string message = parse_error(text.substr(0, n), "fuzz.json");
    // Cut anywhere before the last closing brace, the document is incomplete.
    if (n <= text.rfind('}')) {
      EXPECT_FALSE(message.empty()) << n;
    }
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST(SceneRobustness, MutatedScenesLoadOrFailCleanly) {
  const std::string base = read_text(scene_path("drape_sphere.json"));
  const std::string alphabet = "{}[],:\"0123456789.-+eE \\/~tfnul\x01\xff\xc3";
  std::mt19937 random(12345);
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text = base;
    const int edits = 1 + static_cast<int>(random() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = random() % text.size();
      const char c = alphabet[random() % alphabet.size()];
      switch (random() % 3) {
        case 0:
          text[at] = c;
          break;
        case 1:
          text.insert(text.begin() + static_cast<std::ptrdiff_t>(at), c);
          break;
        default:
          text.erase(at, 1 + random() % 8);
          break;
      }
      if (text.empty()) text = "{";
    }
    expect_clean(text);
  }
}

TEST(SceneRobustness, WeirdDocumentsFailCleanly) {
  expect_clean(std::string(100000, '['));
  expect_clean("{\"compare\": {\"frames\": " + std::string(100000, '[') + "}}");
  expect_clean(R"({"cloth": {}, "sphere": null, "plane": []})");
  expect_clean(R"({"cloth": {"pinned": [[0, 0], [1e308, 1e308], [-0.0, 0]]}})");
  expect_clean(R"({"cloth": {}, "simulation": {"frames_per_second": 1e-310, "duration": 1e308}})");
  expect_clean(R"({"cloth": {}, "simulation": {"frames_per_second": 1e308, "dt": 1e-308}})");
  expect_clean(R"({"cloth": {}, "simulation": {"dt": 5e-324}})");
  expect_clean(R"({"cloth": {}, "simulation": {"steps_per_frame": 2147483647}})");
  expect_clean(R"({"cloth": {"num_width_points": 16777216, "num_height_points": 1}})");
  expect_clean(R"({"cloth": {"num_width_points": 4096, "num_height_points": 4097}})");
  EXPECT_NE(parse_error(std::string("{\"cloth\": {}}\0garbage", 22))
                .find("test.json: /: expected valid JSON, got a NUL byte at line 1, column 14"),
            std::string::npos);
  expect_clean("\xef\xbb\xbf{\"cloth\": {}}");
  expect_clean(R"({"cloth": {"ks": "\ud800"}})");
}

}  // namespace
}  // namespace clothcmp
