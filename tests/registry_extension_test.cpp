// A solver added from outside the product: symplectic Euler on the model's springs and
// gravity in a few lines, registered in one place (kRegistered below), then taken by name
// through every library path that runs solvers: the description, option checks, a
// comparison, the stability suite, the sweep and the memory estimate. docs/extending.md
// walks through it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/run/resources.h"
#include "compare/run/solvers.h"
#include "compare/stability/stability_suite.h"
#include "compare/sweep/assemble.h"
#include "compare/sweep/execute.h"
#include "compare/sweep/grid.h"
#include "compare/sweep/outputs.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "core/solver.h"
#include "core/text.h"

namespace clothcmp {
namespace {

constexpr const char* kTiny = "tiny-euler";
constexpr std::uint64_t kTinyBytesPerVertex = 1234;

// v += dt (F / m + g), x += dt v, with Hooke springs and a drag v' = -drag v; pinned
// vertices (inverse mass 0) stay put. No colliders.
class TinyEuler final : public Solver {
 public:
  TinyEuler(const Model& model, double dt, double drag)
      : model_(model),
        dt_(dt),
        drag_(drag),
        x_(model.initial_positions),
        v_(model.initial_velocities),
        force_(x_.size()) {}

  std::string name() const override { return kTiny; }
  nlohmann::json settings() const override { return {{"dt", dt_}, {"drag", drag_}}; }
  double dt() const override { return dt_; }
  double time() const override { return time_; }
  std::span<const Vec3> positions() const override { return x_; }
  void velocities(std::span<Vec3> out) const override {
    std::copy(v_.begin(), v_.end(), out.begin());
  }
  const Failure& failure() const override { return failure_; }

  void step() override {
    std::fill(force_.begin(), force_.end(), Vec3::Zero());
    for (const Spring& s : model_.springs) {
      const Vec3 d = x_[s.b] - x_[s.a];
      const double length = d.norm();
      if (model_.stiffness(s) == 0.0 || length == 0.0) continue;
      const Vec3 f = model_.stiffness(s) * (length - s.rest_length) / length * d;
      force_[s.a] += f;
      force_[s.b] -= f;
    }
    const double keep = std::exp(-drag_ * dt_);
    for (std::size_t i = 0; i < x_.size(); ++i) {
      if (model_.inverse_mass[i] == 0.0) continue;
      v_[i] = keep * (v_[i] + dt_ * (force_[i] * model_.inverse_mass[i] + model_.gravity));
      x_[i] += dt_ * v_[i];
    }
    time_ += dt_;
  }

 private:
  const Model& model_;
  double dt_, drag_, time_ = 0.0;
  std::vector<Vec3> x_, v_, force_;
  Failure failure_;
};

SolverEntry tiny_entry() {
  SolverEntry entry;
  entry.name = kTiny;
  entry.description = "a test's symplectic Euler: springs, gravity and a drag, no colliders";
  entry.role = SolverRole::ours;
  entry.options = step_options(&SceneDef::steps_per_frame);
  OptionSpec drag;
  drag.name = "drag";
  drag.type = OptionType::number;
  drag.unit = "1/s";
  drag.description = "v decays as exp(-drag t)";
  drag.max = 1e3;
  drag.default_of = [](const SceneDef&) { return 0.0; };
  entry.options.push_back(drag);
  entry.steps_option = "steps_per_frame";
  entry.make = [](const PreparedRun& run) -> std::unique_ptr<Solver> {
    return std::make_unique<TinyEuler>(*run.model, run.options.at("dt").get<double>(),
                                       run.options.at("drag").get<double>());
  };
  entry.expected_order = [](const OptionValues&) { return 1; };
  entry.cost_hint = [](const OptionValues&) { return 10.0; };
  entry.bytes_per_vertex = [](const OptionValues&) { return kTinyBytesPerVertex; };
  entry.sweep_families = {""};
  entry.sweep_ladder = {2, 4};
  entry.stability_runs = {"label=tiny-undamped"};
  return entry;
}

// The one place the test solver is registered, before any test runs.
const bool kRegistered = (register_solver(tiny_entry()), true);

// CS184's two pinned corners at 12x12 for 0.2 s: the cloth swings on its springs and
// meets no collider.
SceneDef swinging_scene() {
  std::ifstream file(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/pinned2.json");
  nlohmann::json scene = nlohmann::json::parse(file);
  scene["cloth"]["num_width_points"] = 12;
  scene["cloth"]["num_height_points"] = 12;
  scene["cloth"]["pinned"] = {{0, 0}, {11, 0}};
  scene["simulation"]["duration"] = 0.2;
  return parse_scene(scene.dump(), "swinging.json");
}

PreparedRun prepared(const std::string& text, const SceneDef& scene) {
  return prepare_run(parse_run_spec(text, "test"), scene);
}

std::string bad_input(const std::string& text, const SceneDef& scene) {
  try {
    prepared(text, scene);
  } catch (const BadInput& error) {
    return error.what();
  }
  ADD_FAILURE() << text << " was accepted";
  return "";
}

TEST(RegistryExtension, TheSolverIsRegisteredAfterTheBuiltInsAndDescribed) {
  ASSERT_TRUE(kRegistered);
  EXPECT_EQ(solver_names(), (std::vector<std::string_view>{"mycloth", "bullet-classic",
                                                           "bullet-deformable", kTiny}));
  const std::string text = describe_solvers(swinging_scene());
  EXPECT_NE(text.find("tiny-euler: a test's symplectic Euler"), std::string::npos) << text;
  EXPECT_NE(text.find("  drag "), std::string::npos) << text;
  const SolverEntry& entry = solver_entry(kTiny, "test");
  EXPECT_EQ(entry.role, SolverRole::ours);
  EXPECT_EQ(entry.sweep_ladder, (std::vector<int>{2, 4}));
  EXPECT_EQ(find_solver("no-such-solver"), nullptr);
  try {
    solver_entry("tiny-eulr", "test");
    ADD_FAILURE() << "an unknown name was found";
  } catch (const BadInput& error) {
    EXPECT_NE(std::string(error.what()).find("did you mean \"tiny-euler\"?"), std::string::npos)
        << error.what();
  }
  // A name taken, or an entry without its factory, is refused.
  EXPECT_THROW(register_solver(tiny_entry()), BadInput);
  SolverEntry nameless_factory = tiny_entry();
  nameless_factory.name = "tiny-euler-2";
  nameless_factory.make = nullptr;
  EXPECT_THROW(register_solver(nameless_factory), BadInput);
  EXPECT_EQ(solver_registry().size(), 4u);
}

// compare and regress run only the entries that say so: the defaults are still the
// three built-ins, in their order.
TEST(RegistryExtension, ItJoinsNoDefaultComparisonUnlessItsEntrySaysSo) {
  std::vector<std::string> solvers;
  for (const RunSpec& spec : default_runs("test")) solvers.push_back(spec.solver);
  EXPECT_EQ(solvers, (std::vector<std::string>{"mycloth", "bullet-classic", "bullet-deformable"}));
}

TEST(RegistryExtension, ItsOptionsAndSceneOverridesAreChecked) {
  const SceneDef scene = swinging_scene();
  const PreparedRun run = prepared("tiny-euler:drag=2:steps_per_frame=3", scene);
  EXPECT_EQ(run.options.at("drag"), 2.0);
  EXPECT_DOUBLE_EQ(run.options.at("dt").get<double>(), scene.frame_interval() / 3);
  EXPECT_DOUBLE_EQ(make_solver(run)->dt(), scene.frame_interval() / 3);
  EXPECT_NE(bad_input("tiny-euler:drag=-1", scene).find("option \"drag\": expected a number in"),
            std::string::npos);
  EXPECT_NE(bad_input("tiny-euler:drg=1", scene).find("did you mean \"drag\"?"), std::string::npos);
  // It reads no solver's own section of the scene, so overriding one is refused.
  EXPECT_NE(bad_input("tiny-euler:/bullet/margin=0.01", scene)
                .find("scene override /bullet has no effect on tiny-euler (only the Bullet paths "
                      "read it)"),
            std::string::npos);
  EXPECT_NE(
      bad_input("tiny-euler:/mycloth/self_collision=true", scene)
          .find("scene override /mycloth has no effect on tiny-euler (only mycloth reads it)"),
      std::string::npos);
}

TEST(RegistryExtension, ItsMemoryEstimateIsItsEntrys) {
  const SceneDef scene = swinging_scene();
  const RunFootprint tiny = footprints(scene, {parse_run_spec(kTiny, "test")}).front();
  const RunFootprint mycloth = footprints(scene, {parse_run_spec("mycloth", "test")}).front();
  const std::uint64_t ring = static_cast<std::uint64_t>(tiny.forensic_states + 2) * 48;
  EXPECT_EQ(run_memory(tiny), 144 * (kTinyBytesPerVertex + ring));
  EXPECT_EQ(run_memory(mycloth), 144 * (1000 + ring));
}

// Against mycloth's symplectic Euler with the same physics (no damping, no cap): the same
// arithmetic but for the order of the sums, so within a micrometre everywhere while the
// free edge swings 0.2 m (a spring force 5 % off puts them 2 mm apart).
TEST(RegistryExtension, ItIsComparedWithMycloth) {
  const SceneDef scene = swinging_scene();
  const std::vector<PreparedRun> prepared_runs = prepare_runs(
      {parse_run_spec("mycloth:integrator=symplectic_euler:damping=0:deformation_cap=false:"
                      "self_collision=false:label=mycloth-euler",
                      "test"),
       parse_run_spec(kTiny, "test")},
      scene);
  const Model& model = *prepared_runs.front().model;
  const std::vector<SampledRun> runs = run_solvers(prepared_runs, 2, false);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[1].record.solver, kTiny);
  EXPECT_FALSE(runs[1].record.failure.failed) << runs[1].record.failure.reason;
  const std::vector<PairSeries> pairs = compare_runs(model, runs, 2);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].b, kTiny);
  ASSERT_EQ(pairs[0].metrics.size(), static_cast<std::size_t>(model.frame_count + 1));
  const double moved =
      (runs[1].positions.back()[model.index(6, 11)] - runs[1].positions.front()[model.index(6, 11)])
          .norm();
  EXPECT_GT(moved, 0.1) << "m: the free edge barely moved";
  EXPECT_LT(pairs[0].metrics.back().vertex.max, 1e-6) << "m from mycloth's symplectic Euler";
  EXPECT_NE(summary_table(runs, pairs).find(kTiny), std::string::npos);
  const nlohmann::json summary = compare_summary(scene, model, runs, pairs);
  EXPECT_NE(summary.dump().find("\"tiny-euler\""), std::string::npos);
}

TEST(RegistryExtension, ItJoinsTheStabilitySuiteByItsEntry) {
  std::vector<RunSpec> tiny_runs;
  const std::vector<RunSpec> defaults = default_suite_runs();
  for (const RunSpec& spec : defaults) {
    if (spec.solver == kTiny) tiny_runs.push_back(spec);
  }
  ASSERT_EQ(tiny_runs.size(), 1u);
  EXPECT_EQ(defaults.back().solver, kTiny);  // after the built-ins
  EXPECT_EQ(tiny_runs[0].label, "tiny-undamped");
  const SuiteCase swinging{"swinging", "swinging.json", swinging_scene()};
  const SuiteResult result = run_suite({swinging}, tiny_runs, SuiteOptions{});
  ASSERT_EQ(result.rows.size(), 1u);
  EXPECT_EQ(result.rows[0].solver, kTiny);
  EXPECT_EQ(result.rows[0].verdict, "not at rest") << result.rows[0].detail;  // still swinging
  EXPECT_NE(suite_table(result).find("tiny-undamped"), std::string::npos);
}

TEST(RegistryExtension, ItRunsThroughTheSweep) {
  SweepScene scene;
  scene.scene = swinging_scene();
  scene.name = "swinging";
  scene.text = scene.scene.text;
  SweepSettings settings;
  settings.families = {parse_run_spec("tiny-euler:steps_per_frame=[2,4]", "test")};
  settings.reference_factor = 2;
  settings.repeats = 1;
  const SweepGrid grid = make_grid(scene.scene, settings);
  ASSERT_EQ(grid.families.size(), 1u);
  EXPECT_EQ(grid.families[0].name, kTiny);
  EXPECT_EQ(grid.families[0].ladder, (std::vector<int>{2, 4}));
  EXPECT_EQ(grid.families[0].reference_steps, 8);
  std::vector<RunOutcome> outcomes = run_sweep(scene.scene, grid, 1, 2, false);
  const SweepResult result =
      assemble_sweep(scene, grid, settings, outcomes, *grid.prepared.front().model, false);
  ASSERT_EQ(result.points.size(), 2u);
  for (const SweepPoint& point : result.points) {
    EXPECT_FALSE(point.failed) << point.failure;
    EXPECT_GT(point.errors.rms_mean, 0.0) << point.label;
  }
  // A first-order ladder: halving the step about halves the error.
  EXPECT_LT(result.points[1].errors.rms_mean, 0.75 * result.points[0].errors.rms_mean);
  EXPECT_NE(sweep_table(result).find("tiny-euler-s2"), std::string::npos);

  // The sweep takes its facts from the entry: the role (ours, not a reference), the
  // default ladder (its sweep_ladder) and the default families (it joins them).
  EXPECT_FALSE(grid.families[0].bullet);
  EXPECT_EQ(default_ladder(kTiny), (std::vector<int>{2, 4}));
  const std::vector<std::string> families = default_sweep_families();
  EXPECT_EQ(std::count(families.begin(), families.end(), kTiny), 1);
  EXPECT_EQ(families, registry_sweep_families());
}

}  // namespace
}  // namespace clothcmp
