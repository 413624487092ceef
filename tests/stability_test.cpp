// The stability rules of core/stability.h (docs/stability.md): each rule of StabilityMonitor on
// hand-made states of a 4x4 cloth, the tunnelling verdict against spheres and planes,
// StateRing; then the tests through `clothcmp run`: the ks 500 000 Bullet
// deformable case fails by the energy rule, the 1 cm sphere is flagged tunnelled exactly
// for the solvers that let the cloth through, the canonical scenes raise no false alarm,
// and a thrown cloth starts with its throw in every solver.
#include "core/stability.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cli_process.h"
#include "core/energy.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using clothcmp::Failure;
using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::StabilityMonitor;
using clothcmp::Vec3;
using nlohmann::json;

// ---------------------------------------------------------------------------------------
// StabilityMonitor on hand-made states

// A 4x4 cloth, 0.3 m square (grid spacing 0.1 m) at y = 1, vertex (x, y) = index 4 y + x
// at (0.1 x, 1, 0.1 y). Its springs are soft (ks 1 N/m), so a state with a stretched
// spring breaks the strain rule and not the energy rule first. No collider unless added.
json small_cloth() {
  return {{"cloth",
           {{"width", 0.3},
            {"height", 0.3},
            {"num_width_points", 4},
            {"num_height_points", 4},
            {"ks", 1.0}}},
          {"mycloth", {{"self_collision", false}}}};
}

// A sphere of radius 0.3 m under vertex 5, its top 0.2 m below the cloth.
json with_big_sphere(json scene) {
  scene["sphere"] = {{"origin", {0.1, 0.5, 0.1}}, {"radius", 0.3}, {"friction", 0.3}};
  return scene;
}

// A 1 cm sphere under the centroid of triangle 8 = (5, 9, 6), 0.5 m below the cloth.
constexpr double kCentroid = 0.4 / 3.0;
json with_small_sphere(json scene, double radius = 0.01) {
  scene["sphere"] = {
      {"origin", {kCentroid, 0.5, kCentroid}}, {"radius", radius}, {"friction", 0.3}};
  return scene;
}

// The plane y = 0.5, 0.5 m below the cloth.
json with_plane(json scene) {
  scene["plane"] = {{"point", {0.0, 0.5, 0.0}}, {"normal", {0.0, 1.0, 0.0}}, {"friction", 0.5}};
  return scene;
}

// A scene's model and a monitor started on its initial state, and a state to change.
class Monitored {
 public:
  explicit Monitored(const json& scene)
      : scene_(clothcmp::parse_scene(scene.dump(), "stability_test.json")),
        model_(clothcmp::build_model(scene_)),
        monitor_(model_, scene_.stability),
        x(model_.initial_positions),
        v(model_.initial_velocities) {
    monitor_.start(x, v);
  }
  Monitored(const Monitored&) = delete;
  Monitored& operator=(const Monitored&) = delete;

  Failure check(double time, std::int64_t step) { return monitor_.check(time, step, x, v); }
  void translate(const Vec3& d) {
    for (Vec3& p : x) p += d;
  }
  // Every vertex at height y.
  void lift_to(double y) {
    for (Vec3& p : x) p.y() = y;
  }
  const Model& model() const { return model_; }
  const StabilityMonitor& monitor() const { return monitor_; }
  double mass() const {
    double m = 0.0;
    for (double mi : model_.mass) m += mi;
    return m;
  }

 private:
  SceneDef scene_;
  Model model_;
  StabilityMonitor monitor_;

 public:
  std::vector<Vec3> x;  // m, the state checked next
  std::vector<Vec3> v;  // m/s
};

std::string describe(const Failure& f) {
  return f.failed ? "rule " + f.rule + ", vertex " + std::to_string(f.vertex) + ": " + f.reason
                  : "no failure";
}

TEST(StabilityMonitor, TheInitialStateAndAStateAtRestPass) {
  Monitored m(with_big_sphere(small_cloth()));
  const Failure f = m.check(0.1, 30);
  EXPECT_FALSE(f.failed) << describe(f);
  EXPECT_EQ(m.monitor().tunnelling().events, 0);
  // The defaults of the scene's stability section, and what they mean on this scene.
  const clothcmp::StabilityBounds& b = m.monitor().bounds();
  EXPECT_EQ(b.max_strain, 1.0);
  EXPECT_NEAR(b.max_penetration, 0.1, 1e-12);  // one grid spacing
  // The box of the cloth and the sphere: [-0.2, 0.4] x [0.2, 1] x [-0.2, 0.4].
  EXPECT_NEAR(b.scene_size, std::sqrt(0.36 + 0.64 + 0.36), 1e-12);
  EXPECT_NEAR(b.energy_tolerance, 0.5 * m.mass() * 9.8 * b.scene_size, 1e-9);
}

TEST(StabilityMonitor, ANonFinitePositionNamesItsVertex) {
  Monitored m(small_cloth());
  m.x[7].y() = std::nan("");
  const Failure f = m.check(0.1, 30);
  ASSERT_TRUE(f.failed);
  EXPECT_EQ(f.rule, "non_finite");
  EXPECT_EQ(f.vertex, 7);
  EXPECT_EQ(f.step, 30);
  EXPECT_EQ(f.time, 0.1);
  EXPECT_NE(f.reason.find("position"), std::string::npos) << f.reason;
}

TEST(StabilityMonitor, ANonFiniteVelocityNamesItsVertex) {
  Monitored m(small_cloth());
  m.v[9].x() = INFINITY;
  const Failure f = m.check(0.1, 30);
  ASSERT_TRUE(f.failed);
  EXPECT_EQ(f.rule, "non_finite");
  EXPECT_EQ(f.vertex, 9);
  EXPECT_NE(f.reason.find("velocity"), std::string::npos) << f.reason;
}

// Every vertex moving at the speed that gives a kinetic energy of `fraction` times the
// energy rule's tolerance (the cloth starts at rest, unstretched).
void set_kinetic(Monitored& m, double fraction) {
  const double tolerance = m.monitor().bounds().energy_tolerance;
  const double speed = std::sqrt(2.0 * fraction * tolerance / m.mass());
  for (Vec3& vi : m.v) vi = Vec3(speed, 0.0, 0.0);
}

TEST(StabilityMonitor, EnergyGrowthAboveTheToleranceFailsAndBelowItPasses) {
  {
    Monitored m(small_cloth());
    set_kinetic(m, 1.5);
    const Failure f = m.check(0.1, 30);
    ASSERT_TRUE(f.failed);
    EXPECT_EQ(f.rule, "energy");
    EXPECT_EQ(f.vertex, 0);  // the fastest; all move alike, so the first
    EXPECT_NEAR(f.value, 1.5 * f.bound, 1e-9 * f.bound);
    EXPECT_EQ(f.bound, m.monitor().bounds().energy_tolerance);
  }
  {
    Monitored m(small_cloth());
    set_kinetic(m, 0.5);
    const Failure f = m.check(0.1, 30);
    EXPECT_FALSE(f.failed) << describe(f);
  }
  {
    Monitored m(small_cloth());
    for (Vec3& vi : m.v) vi = Vec3(0.0, 1e3, 0.0);  // huge
    EXPECT_EQ(m.check(0.1, 30).rule, "energy");
  }
}

TEST(StabilityMonitor, ALargerEnergyGrowthInTheSceneLetsTheStatePass) {
  json scene = small_cloth();
  scene["stability"] = {{"energy_growth", 1.0}};  // twice the default 0.5
  Monitored m(scene);
  set_kinetic(m, 0.75);  // 1.5 times the default tolerance
  const Failure f = m.check(0.1, 30);
  EXPECT_FALSE(f.failed) << describe(f);
}

TEST(StabilityMonitor, AStretchedSpringFailsWithItsVertex) {
  // Corner vertex 15 pulled 0.25 m along x: its structural spring to vertex 14 (rest 0.1 m)
  // is 0.35 m long, strain 2.5; every spring of vertex 15 has it as its first end.
  Monitored m(small_cloth());
  m.x[15].x() += 0.25;
  const Failure f = m.check(0.1, 30);
  ASSERT_TRUE(f.failed);
  EXPECT_EQ(f.rule, "strain") << describe(f);
  EXPECT_EQ(f.vertex, 15);
  EXPECT_NEAR(f.value, 2.5, 1e-9);
  EXPECT_EQ(f.bound, 1.0);
  EXPECT_NEAR(m.monitor().peak_strain(), 2.5, 1e-9);
}

TEST(StabilityMonitor, AStretchedSpringAtItsSecondEndNamesAVertexOfThatSpring) {
  // Corner vertex 0 is the second end of all its springs; the most stretched one is the
  // structural spring to vertex 1 (0 pulled 0.25 m along -x).
  Monitored m(small_cloth());
  m.x[0].x() -= 0.25;
  const Failure f = m.check(0.1, 30);
  ASSERT_TRUE(f.failed);
  EXPECT_EQ(f.rule, "strain") << describe(f);
  EXPECT_TRUE(f.vertex == 0 || f.vertex == 1) << describe(f);
  EXPECT_NEAR(f.value, 2.5, 1e-9);
}

TEST(StabilityMonitor, StrainBelowTheBoundPassesAndTheSceneBoundChangesTheVerdict) {
  {
    Monitored m(small_cloth());
    m.x[15].x() += 0.05;  // strain 0.5
    const Failure f = m.check(0.1, 30);
    EXPECT_FALSE(f.failed) << describe(f);
    EXPECT_NEAR(m.monitor().peak_strain(), 0.5, 1e-9);
  }
  json scene = small_cloth();
  scene["stability"] = {{"max_strain", 3.0}};
  Monitored m(scene);
  m.x[15].x() += 0.25;  // strain 2.5, failed at the default bound above
  const Failure f = m.check(0.1, 30);
  EXPECT_FALSE(f.failed) << describe(f);
}

TEST(StabilityMonitor, AVertexBeyondTheBallisticReachEscapesButNotLaterWhenWithinIt) {
  // The cloth slid 1 m along x and z: corner vertex 15 is sqrt(2) m from the cloth's
  // box, the farthest. The reach is L + |g| t^2 / 2 with L = 0.424 m at rest.
  const Vec3 slide(1.0, 0.0, 1.0);
  {
    Monitored m(small_cloth());
    m.translate(slide);
    const Failure f = m.check(0.1, 30);
    ASSERT_TRUE(f.failed);
    EXPECT_EQ(f.rule, "escape") << describe(f);
    EXPECT_EQ(f.vertex, 15);
    EXPECT_NEAR(f.value, std::sqrt(2.0), 1e-9);
    EXPECT_NEAR(f.bound, std::sqrt(0.18) + 0.5 * 9.8 * 0.01, 1e-9);
  }
  {
    Monitored m(small_cloth());
    m.translate(slide);
    const Failure f = m.check(1.0, 300);  // reach 5.3 m
    EXPECT_FALSE(f.failed) << describe(f);
  }
}

TEST(StabilityMonitor, TheThrowWidensTheReach) {
  // 2 m below the cloth at t = 0.1 s: out of reach at rest, within it thrown at 20 m/s.
  {
    Monitored m(small_cloth());
    m.translate(Vec3(0.0, -2.0, 0.0));
    EXPECT_EQ(m.check(0.1, 30).rule, "escape");
  }
  json scene = small_cloth();
  scene["cloth"]["initial_velocity"] = {0.0, -20.0, 0.0};
  Monitored m(scene);
  EXPECT_EQ(m.monitor().bounds().initial_speed, 20.0);
  EXPECT_NEAR(clothcmp::escape_distance(m.monitor().bounds(), 0.1),
              std::sqrt(0.18) + 2.0 + 0.5 * 9.8 * 0.01, 1e-9);
  m.translate(Vec3(0.0, -2.0, 0.0));
  const Failure f = m.check(0.1, 30);
  EXPECT_FALSE(f.failed) << describe(f);
}

TEST(StabilityMonitor, PenetrationDeeperThanTheBoundFailsAndShallowerPasses) {
  // The sphere's top is at y = 0.8, under vertex 5; the bound is one grid spacing, 0.1 m.
  {
    Monitored m(with_big_sphere(small_cloth()));
    m.lift_to(0.65);  // vertex 5 0.15 m deep, its neighbours less
    const Failure f = m.check(0.5, 150);
    ASSERT_TRUE(f.failed);
    EXPECT_EQ(f.rule, "penetration") << describe(f);
    EXPECT_EQ(f.vertex, 5);
    EXPECT_NEAR(f.value, 0.15, 1e-9);
    EXPECT_NEAR(f.bound, 0.1, 1e-12);
    EXPECT_NE(f.reason.find("sphere 0"), std::string::npos) << f.reason;
  }
  {
    Monitored m(with_big_sphere(small_cloth()));
    m.lift_to(0.75);  // 0.05 m deep
    const Failure f = m.check(0.5, 150);
    EXPECT_FALSE(f.failed) << describe(f);
    EXPECT_NEAR(m.monitor().peak_penetration(), 0.05, 1e-9);
  }
  json scene = with_big_sphere(small_cloth());
  scene["stability"] = {{"max_penetration", 0.02}};
  Monitored m(scene);
  m.lift_to(0.75);
  const Failure f = m.check(0.5, 150);
  ASSERT_TRUE(f.failed);
  EXPECT_EQ(f.rule, "penetration") << describe(f);
  EXPECT_EQ(f.vertex, 5);
  EXPECT_EQ(f.bound, 0.02);
}

TEST(StabilityMonitor, AVertexSinkingSlowlyIntoAPlaneIsAPenetrationFailure) {
  json scene = with_plane(small_cloth());
  scene["stability"] = {{"max_strain", 20.0}};  // the sunk vertex stretches its springs
  Monitored m(scene);
  m.x[10].y() = 0.45;  // 5 cm behind the plane: within the bound
  const Failure within = m.check(0.4, 120);
  ASSERT_FALSE(within.failed) << describe(within);
  m.x[10].y() = 0.35;  // 15 cm, from behind it: not a crossing between checks
  const Failure f = m.check(0.5, 150);
  ASSERT_TRUE(f.failed);
  EXPECT_EQ(f.rule, "penetration") << describe(f);
  EXPECT_EQ(f.vertex, 10);
  EXPECT_NE(f.reason.find("plane 0"), std::string::npos) << f.reason;
  EXPECT_EQ(m.monitor().tunnelling().events, 0);
}

TEST(StabilityMonitor, AClothMovedFromAboveASmallSphereToBelowItTunnelled) {
  Monitored m(with_small_sphere(small_cloth()));
  m.lift_to(0.3);  // 0.2 m below the sphere's centre, nothing inside it
  const Failure f = m.check(0.5, 150);
  EXPECT_FALSE(f.failed) << describe(f);  // a verdict, not a failure
  const clothcmp::TunnellingSummary& t = m.monitor().tunnelling();
  EXPECT_EQ(t.events, 1);
  ASSERT_EQ(t.first.size(), 1u);
  EXPECT_EQ(t.first[0].collider, "sphere 0");
  EXPECT_EQ(t.first[0].triangle, 8);  // (5, 9, 6), the one over the centre
  EXPECT_EQ(t.first[0].vertex, 5);
  EXPECT_EQ(t.first[0].step, 150);
  EXPECT_EQ(t.first[0].time, 0.5);
  // Held there, it is not a new crossing.
  EXPECT_FALSE(m.check(0.6, 180).failed);
  EXPECT_EQ(m.monitor().tunnelling().events, 1);
}

TEST(StabilityMonitor, AClothMovedDownBesideTheSphereDidNotTunnel) {
  Monitored m(with_small_sphere(small_cloth()));
  m.translate(Vec3(0.6, -0.7, 0.0));  // to 0.2 m below the centre, 0.47 m beside it
  const Failure f = m.check(0.5, 150);
  EXPECT_FALSE(f.failed) << describe(f);
  EXPECT_EQ(m.monitor().tunnelling().events, 0);
  EXPECT_TRUE(m.monitor().tunnelling().first.empty());
}

TEST(StabilityMonitor, ASphereStickingThroughATriangleWithItsCornersOutsideTunnelled) {
  // A 3 cm sphere at the centroid of triangle 8, whose corners are 4.7 to 7.5 cm away.
  Monitored m(with_small_sphere(small_cloth(), 0.03));
  m.lift_to(0.505);  // the triangle 5 mm above the centre: no vertex inside
  EXPECT_FALSE(m.check(0.3, 90).failed);
  const clothcmp::TunnellingSummary& t = m.monitor().tunnelling();
  EXPECT_EQ(t.events, 1);
  ASSERT_EQ(t.first.size(), 1u);
  EXPECT_EQ(t.first[0].collider, "sphere 0");
  EXPECT_EQ(t.first[0].triangle, 8);
}

TEST(StabilityMonitor, AVertexJumpingThroughAPlaneTunnelledAndIsNoPenetrationFailure) {
  json scene = with_plane(small_cloth());
  scene["stability"] = {{"max_strain", 20.0}};  // the jump stretches vertex 10's springs
  Monitored m(scene);
  m.x[10].y() = 0.2;  // 0.3 m behind the plane, from 0.5 m in front, in one check
  const Failure f = m.check(0.5, 150);
  EXPECT_FALSE(f.failed) << describe(f);
  const clothcmp::TunnellingSummary& t = m.monitor().tunnelling();
  EXPECT_EQ(t.events, 1);
  ASSERT_EQ(t.first.size(), 1u);
  EXPECT_EQ(t.first[0].collider, "plane 0");
  EXPECT_EQ(t.first[0].vertex, 10);
  EXPECT_EQ(t.first[0].triangle, -1);
  EXPECT_EQ(m.monitor().peak_penetration(), 0.0);  // the vertex behind is not counted
}

TEST(StabilityMonitor, StopOnTunnellingMakesItAFailure) {
  {
    json scene = with_plane(small_cloth());
    scene["stability"] = {{"max_strain", 20.0}, {"stop_on_tunnelling", true}};
    Monitored m(scene);
    m.x[10].y() = 0.2;
    const Failure f = m.check(0.5, 150);
    ASSERT_TRUE(f.failed);
    EXPECT_EQ(f.rule, "tunnelling");
    EXPECT_EQ(f.vertex, 10);
    EXPECT_EQ(f.step, 150);
    EXPECT_NE(f.reason.find("plane 0"), std::string::npos) << f.reason;
  }
  json scene = with_small_sphere(small_cloth());
  scene["stability"] = {{"stop_on_tunnelling", true}};
  Monitored m(scene);
  EXPECT_FALSE(m.check(0.1, 30).failed);  // nothing happened yet
  m.lift_to(0.3);
  const Failure f = m.check(0.5, 150);
  ASSERT_TRUE(f.failed);
  EXPECT_EQ(f.rule, "tunnelling");
  EXPECT_EQ(f.vertex, 5);
  EXPECT_NE(f.reason.find("sphere 0"), std::string::npos) << f.reason;
}

TEST(StateRing, KeepsTheLastKStatesInOrder) {
  clothcmp::StateRing ring(3);
  for (int k = 0; k < 5; ++k) {
    const std::vector<Vec3> x(4, Vec3::Constant(k));
    const std::vector<Vec3> v(4, Vec3::Constant(-k));
    ring.push(10 * k, 0.5 * k, x, v);
  }
  const auto& states = ring.states();
  ASSERT_EQ(states.size(), 3u);
  for (int j = 0; j < 3; ++j) {
    const int k = j + 2;
    EXPECT_EQ(states[j].frame, 10 * k);
    EXPECT_EQ(states[j].time, 0.5 * k);
    ASSERT_EQ(states[j].positions.size(), 4u);
    EXPECT_EQ(states[j].positions[3], Vec3::Constant(k));
    EXPECT_EQ(states[j].velocities[3], Vec3::Constant(-k));
  }
  clothcmp::StateRing none(0);
  none.push(0, 0.0, std::vector<Vec3>(4), std::vector<Vec3>(4));
  EXPECT_TRUE(none.states().empty());
}

// ---------------------------------------------------------------------------------------
// The tests through `clothcmp run`

fs::path source(const std::string& relative) { return fs::path(CLOTHCMP_SOURCE_DIR) / relative; }

// mycloth's four integrators and both Bullet paths.
const std::vector<std::string> kEverySolver = {"mycloth",
                                               "mycloth:integrator=symplectic_euler",
                                               "mycloth:integrator=implicit_euler",
                                               "mycloth:integrator=xpbd",
                                               "bullet-classic",
                                               "bullet-deformable"};

// What one `clothcmp run` left: its exit, its summary and where its files are.
struct RunResult {
  std::string spec;
  cli_process::Result process;
  fs::path out;
  json summary;
};

class StabilityCli : public ScratchDirTest {
 protected:
  // `scene` with `change` applied, written into the test's directory.
  fs::path changed_scene(const std::string& relative, const std::string& name,
                         const std::function<void(json&)>& change) const {
    json scene = json::parse(cli_process::read_text(source(relative)));
    change(scene);
    const fs::path path = dir_ / name;
    cli_process::write_text(path, scene.dump(2));
    return path;
  }

  // `clothcmp run SCENE --solver SPEC -o DIR -q EXTRA...` for each spec, two at a time
  // (each run is single-threaded).
  std::vector<RunResult> run_each(const fs::path& scene, const std::vector<std::string>& specs,
                                  const std::vector<std::string>& extra = {}) const {
    std::vector<RunResult> results(specs.size());
    std::atomic<std::size_t> next{0};
    const auto worker = [&] {
      for (std::size_t k = next++; k < specs.size(); k = next++) {
        RunResult& r = results[k];
        r.spec = specs[k];
        const fs::path scratch = dir_ / ("run" + std::to_string(k));
        fs::create_directories(scratch);
        r.out = scratch / "out";
        std::vector<std::string> arguments = {"run", scene.string(), "--solver", specs[k],
                                              "-o",  r.out.string(), "-q"};
        arguments.insert(arguments.end(), extra.begin(), extra.end());
        r.process = cli_process::run(CLOTHCMP_BINARY, arguments, scratch);
        if (fs::exists(r.out / "summary.json")) {
          r.summary = json::parse(cli_process::read_text(r.out / "summary.json"));
        }
      }
    };
    std::thread second(worker);
    worker();
    second.join();
    return results;
  }
};

// The values of one column of a run's frames.csv, frame 0 first.
std::vector<double> frames_column(const fs::path& run_dir, const std::string& name) {
  std::istringstream text(cli_process::read_text(run_dir / "frames.csv"));
  std::string line;
  std::getline(text, line);
  const auto split = [](const std::string& row) {
    std::vector<std::string> fields;
    std::stringstream in(row);
    for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
    return fields;
  };
  const std::vector<std::string> header = split(line);
  const auto at = std::find(header.begin(), header.end(), name);
  if (at == header.end()) throw std::runtime_error("frames.csv has no column " + name);
  const std::size_t column = static_cast<std::size_t>(at - header.begin());
  std::vector<double> values;
  while (std::getline(text, line)) values.push_back(std::stod(split(line).at(column)));
  return values;
}

std::string run_text(const RunResult& r) {
  return r.spec + ": exit " + std::to_string(r.process.exit_code) + ", stderr: " + r.process.err;
}

// A case once reported: "drape_sphere.json with ks 500 000, 1.5 s, bullet-deformable" said "ok"
// with an elastic energy of 4.7e15 J.
TEST_F(StabilityCli, TheKs500000BulletDeformableCaseFailsWithTheEnergyRuleNotOk) {
  const std::vector<RunResult> runs =
      run_each(source("scenes/hard/ks_500000.json"), {"bullet-deformable"});
  const RunResult& r = runs.front();
  ASSERT_EQ(r.process.exit_code, 3) << run_text(r);
  ASSERT_TRUE(r.summary.is_object()) << run_text(r);
  EXPECT_EQ(r.summary.at("status"), "failed");
  const json& failure = r.summary.at("failure");
  EXPECT_EQ(failure.at("rule"), "energy") << failure.dump();
  EXPECT_GT(failure.at("value").get<double>(), failure.at("bound").get<double>());
  EXPECT_NE(r.process.err.find("rule energy"), std::string::npos) << r.process.err;
  // The lead-up: readable, ending at the failing step.
  ASSERT_TRUE(fs::exists(r.out / "forensics.bin"));
  const std::vector<clothcmp::StoredFrame> lead_up = clothcmp::read_states(r.out / "forensics.bin");
  ASSERT_FALSE(lead_up.empty());
  EXPECT_EQ(r.summary.at("forensics").at("states").get<std::size_t>(), lead_up.size());
  EXPECT_EQ(lead_up.back().frame, failure.at("step").get<std::int64_t>());
  EXPECT_EQ(lead_up.back().positions.size(), 2500u);
  EXPECT_EQ(lead_up.back().velocities.size(), 2500u);
  for (std::size_t k = 1; k < lead_up.size(); ++k) {
    EXPECT_LT(lead_up[k - 1].frame, lead_up[k].frame);
  }
}

// Where a run's cloth is in a stored state: its centre of mass and its highest vertex.
struct Heights {
  double centre = 0.0;   // m, y of the centre of mass
  double highest = 0.0;  // m, y of the highest vertex
};
Heights heights(const Model& model, const clothcmp::StoredFrame& state) {
  Heights h{0.0, -INFINITY};
  double mass = 0.0;
  for (std::size_t i = 0; i < state.positions.size(); ++i) {
    h.centre += model.mass[i] * state.positions[i].y();
    mass += model.mass[i];
    h.highest = std::max(h.highest, state.positions[i].y());
  }
  h.centre /= mass;
  return h;
}

// Whether a sphere's contact missed the cloth, judged from the run's last state and not
// by the detector: a cloth the sphere holds has its highest point on the sphere's top; a
// cloth it missed has fallen on, all of it well below the sphere's bottom.
enum class Contact { held, missed, unclear };
Contact sphere_contact(const clothcmp::SphereDef& sphere, const Heights& end) {
  const double top = sphere.origin.y() + sphere.radius;
  const double bottom = sphere.origin.y() - sphere.radius;
  if (end.highest < bottom - 0.05) return Contact::missed;
  if (std::abs(end.highest - top) < 0.03) return Contact::held;
  return Contact::unclear;
}

TEST_F(StabilityCli, TheOneCentimetreSphereIsFlaggedTunnelledForEverySolverWhoseContactMissesIt) {
  const fs::path scene = source("scenes/hard/small_sphere.json");
  const Model model = clothcmp::build_model(clothcmp::load_scene(scene.string()));
  const std::vector<RunResult> runs = run_each(scene, kEverySolver, {"--frames", "last"});
  for (const RunResult& r : runs) {
    SCOPED_TRACE(r.spec);
    ASSERT_EQ(r.process.exit_code, 0) << run_text(r);
    const Heights end = heights(model, clothcmp::read_states(r.out / "states.bin").back());
    const Contact contact = sphere_contact(model.spheres.at(0), end);
    ASSERT_NE(contact, Contact::unclear) << "highest vertex at " << end.highest << " m";
    const json& tunnelling = r.summary.at("stability").at("tunnelling");
    std::printf("%s: centre of mass %.3f m, highest vertex %.3f m at the end; tunnelled %s\n",
                r.spec.c_str(), end.centre, end.highest, tunnelling.at("tunnelled").dump().c_str());
    EXPECT_EQ(tunnelling.at("tunnelled").get<bool>(), contact == Contact::missed)
        << "highest vertex at " << end.highest << " m; " << tunnelling.dump();
    if (contact == Contact::missed) {
      EXPECT_LT(end.centre, 0.49 - 0.1);  // and its centre of mass 10 cm below the sphere
      ASSERT_FALSE(tunnelling.at("first").empty());
      EXPECT_EQ(tunnelling.at("first")[0].at("collider"), "sphere 0");
      EXPECT_NE(r.process.err.find("tunnelled through sphere 0"), std::string::npos)
          << r.process.err;
    }
  }
}

TEST_F(StabilityCli, ASphereOfRadius20CmIsNotFlaggedTunnelled) {
  const fs::path scene =
      changed_scene("scenes/hard/small_sphere.json", "sphere_20cm.json", [](json& s) {
        s["sphere"]["radius"] = 0.2;
        s["simulation"]["duration"] = 0.5;  // the cloth meets the sphere at 0.3 s
      });
  const Model model = clothcmp::build_model(clothcmp::load_scene(scene.string()));
  const std::vector<RunResult> runs = run_each(scene, {"mycloth"}, {"--frames", "last"});
  const RunResult& r = runs.front();
  ASSERT_EQ(r.process.exit_code, 0) << run_text(r);
  EXPECT_EQ(r.summary.at("status"), "ok");
  // The oracle above says the sphere holds it, and the detector agrees.
  const Heights end = heights(model, clothcmp::read_states(r.out / "states.bin").back());
  EXPECT_EQ(sphere_contact(model.spheres.at(0), end), Contact::held)
      << "highest vertex at " << end.highest << " m";
  EXPECT_FALSE(r.summary.at("stability").at("tunnelling").at("tunnelled").get<bool>())
      << r.summary.at("stability").dump();
}

// The canonical scenes at their full 3 s: no rule fires and nothing tunnels.
void expect_stable(const std::vector<RunResult>& runs) {
  for (const RunResult& r : runs) {
    SCOPED_TRACE(r.spec);
    EXPECT_EQ(r.process.exit_code, 0) << run_text(r);
    ASSERT_TRUE(r.summary.is_object()) << run_text(r);
    EXPECT_EQ(r.summary.at("status"), "ok") << r.summary.at("failure").dump();
    EXPECT_TRUE(r.summary.at("failure").is_null());
    EXPECT_FALSE(r.summary.at("stability").at("tunnelling").at("tunnelled").get<bool>())
        << r.summary.at("stability").dump();
    EXPECT_FALSE(fs::exists(r.out / "forensics.bin"));
  }
}

TEST_F(StabilityCli, TheSphereDrapeStaysStableForEverySolver) {
  expect_stable(run_each(source("scenes/drape_sphere.json"), kEverySolver, {"--frames", "last"}));
}

TEST_F(StabilityCli, ThePlaneDrapeStaysStableForEverySolver) {
  expect_stable(run_each(source("scenes/drape_plane.json"), kEverySolver, {"--frames", "last"}));
}

// The cloth thrown at 20 m/s, for one frame: at frame 0 each solver's kinetic energy is
// 1/2 M |v0|^2 (cloth.initial_velocity reached it), and one frame later its centre of
// mass is about |v0| / 90 s lower (less a little damping, plus g t^2 / 2 = 0.6 mm).
TEST_F(StabilityCli, AThrownClothStartsWithTheThrowInEverySolver) {
  const fs::path scene = changed_scene("scenes/hard/thrown_20ms.json", "thrown_one_frame.json",
                                       [](json& s) { s["simulation"]["duration"] = 1.0 / 90.0; });
  const SceneDef def = clothcmp::load_scene(scene.string());
  const Model model = clothcmp::build_model(def);
  double mass = 0.0;
  for (double m : model.mass) mass += m;
  const Vec3 v0 = def.cloth.initial_velocity;
  ASSERT_EQ(v0.norm(), 20.0);
  const double expected = 0.5 * mass * v0.squaredNorm();
  const std::vector<RunResult> runs = run_each(scene, kEverySolver);
  for (const RunResult& r : runs) {
    SCOPED_TRACE(r.spec);
    ASSERT_EQ(r.process.exit_code, 0) << run_text(r);
    const std::vector<double> kinetic = frames_column(r.out, "kinetic");
    ASSERT_EQ(kinetic.size(), 2u);
    EXPECT_NEAR(kinetic[0], expected, 1e-9 * expected);
    const std::vector<clothcmp::StoredFrame> states = clothcmp::read_states(r.out / "states.bin");
    ASSERT_EQ(states.size(), 2u);
    const double drop = heights(model, states[0]).centre - heights(model, states[1]).centre;
    const double throw_drop = v0.norm() * model.frame_interval;
    EXPECT_NEAR(drop, throw_drop, 0.2 * throw_drop);
  }
}

}  // namespace
