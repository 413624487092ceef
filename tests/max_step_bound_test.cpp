// What the explicit step bound covers (core/step_bound.h, docs/hardening.md): the linear spring
// system alone. The warning above it says so; a run that breaks a rule under it is not called
// stable but warned about in a comparison; and a max-step search names the rule that set its
// limit and, below the bound, what did (on a heavy cloth pinned at two corners, large strain).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "compare/comparison/warnings.h"
#include "compare/run/solvers.h"
#include "compare/stability/max_step.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "core/step_bound.h"

namespace clothcmp {
namespace {

// One free mass on one spring to a pin, no cap: 2 / omega = 6.325 ms (max_step_test.cpp).
SceneDef single_spring() {
  return parse_scene(
      R"({"cloth": {"num_width_points": 2, "num_height_points": 1, "density": 0.1,
          "enable_shearing": false, "enable_bending": false, "pinned": [[0, 0]]},
          "simulation": {"duration": 0.1, "gravity": [9.8, 0.0, 0.0]},
          "mycloth": {"deformation_cap": false, "self_collision": false}})",
      "single_spring");
}

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// Nothing said about the bound calls a step under it safe.
void expect_no_promise(const std::string& text) {
  EXPECT_EQ(lower(text).find("safe"), std::string::npos) << text;
  EXPECT_EQ(lower(text).find("should stay stable"), std::string::npos) << text;
}

// The warnings the solver of `spec` gives on `scene`.
std::vector<std::string> solver_warnings(const SceneDef& scene, const std::string& spec) {
  const PreparedRun run = prepare_run(parse_run_spec(spec, "test"), scene);
  return make_solver(run)->warnings();
}

TEST(StepBoundWording, TheWarningAboveTheBoundSaysWhatItCovers) {
  const SceneDef scene = single_spring();
  const double bound = explicit_step_bound(build_model(scene));
  ASSERT_GT(scene.frame_interval(), bound);  // one step per frame is above it, two are not
  ASSERT_LT(scene.frame_interval() / 2.0, bound);
  for (const char* integrator : {"verlet", "symplectic_euler"}) {
    const std::string spec = std::string("mycloth:integrator=") + integrator;
    const std::vector<std::string> above = solver_warnings(scene, spec + ":steps_per_frame=1");
    ASSERT_EQ(above.size(), 1u) << integrator;
    EXPECT_EQ(above[0].rfind(std::string(integrator) + ": the step ", 0), 0u) << above[0];
    EXPECT_NE(above[0].find("the explicit stability bound of the linear spring system"),
              std::string::npos)
        << above[0];
    EXPECT_NE(above[0].find("Under the bound contact, CS184's deformation cap and large strain "
                            "can still set a lower limit"),
              std::string::npos)
        << above[0];
    expect_no_promise(above[0]);
    EXPECT_TRUE(solver_warnings(scene, spec + ":steps_per_frame=2").empty()) << integrator;
  }
  EXPECT_NE(std::string(kStepBoundScope).find("linear spring system alone"), std::string::npos);
  EXPECT_NE(std::string(kStepBoundScope).find("not proven stable"), std::string::npos);
  expect_no_promise(kStepBoundScope);
}

// A failed run as a comparison sees it: its settings and its failure.
SampledRun failed_run(const std::string& integrator, double dt, const std::string& rule) {
  SampledRun run;
  run.record.label = integrator + "-run";
  run.record.solver = "mycloth";
  run.record.settings = {{"integrator", integrator}, {"dt", dt}};
  run.record.failure = Failure::at(0.05, 1, "a spring stretched", rule);
  return run;
}

// The same of Bullet's deformable path, as its settings name it (bullet_ref/mapping.cpp).
SampledRun failed_bullet_run(bool implicit, double dt) {
  SampledRun run = failed_run("", dt, "strain");
  run.record.label = implicit ? "implicit-deformable" : "explicit-deformable";
  run.record.solver = "bullet-deformable";
  run.record.settings = {{"path", "bullet-deformable"}, {"implicit", implicit}, {"dt", dt}};
  return run;
}

std::vector<std::string> warnings_mentioning(const std::vector<std::string>& warnings,
                                             const std::string& label) {
  std::vector<std::string> found;
  for (const std::string& w : warnings) {
    if (w.rfind(label + " broke the", 0) == 0) found.push_back(w);
  }
  return found;
}

TEST(StepBoundWording, AComparisonWarnsOfAnExplicitRunThatFailedUnderTheBound) {
  const SceneDef scene = single_spring();
  const double bound = explicit_step_bound(build_model(scene));
  const std::vector<std::string> under = warnings_mentioning(
      comparison_warnings(scene, {failed_run("verlet", 0.5 * bound, "strain")}), "verlet-run");
  ASSERT_EQ(under.size(), 1u);
  EXPECT_NE(under[0].find("verlet-run broke the strain rule at a step of"), std::string::npos)
      << under[0];
  EXPECT_NE(under[0].find("the explicit bound of the linear spring system"), std::string::npos)
      << under[0];
  EXPECT_NE(under[0].find("not proven stable"), std::string::npos) << under[0];
  expect_no_promise(under[0]);
  // Bullet's explicit deformable path too; above the bound the solver has said so itself, and
  // the implicit integrators have no such bound.
  EXPECT_EQ(warnings_mentioning(comparison_warnings(scene, {failed_bullet_run(false, 0.5 * bound)}),
                                "explicit-deformable")
                .size(),
            1u);
  EXPECT_TRUE(
      warnings_mentioning(comparison_warnings(scene, {failed_bullet_run(true, 0.5 * bound)}),
                          "implicit-deformable")
          .empty());
  EXPECT_TRUE(
      warnings_mentioning(comparison_warnings(scene, {failed_run("verlet", 2.0 * bound, "energy")}),
                          "verlet-run")
          .empty());
  EXPECT_TRUE(warnings_mentioning(
                  comparison_warnings(scene, {failed_run("implicit_euler", 0.5 * bound, "strain")}),
                  "implicit_euler-run")
                  .empty());
}

MaxStepPoint point_failing_at(double unstable, double bound, const std::string& rule) {
  MaxStepPoint p;
  p.bound = bound;
  p.search.stable_dt = 0.99 * unstable;
  p.search.unstable_dt = unstable;
  p.search.bracketed = true;
  p.failure = Failure::at(0.1, 0, "why", rule);
  return p;
}

TEST(StepLimit, NamesTheRuleAndWhatSetsTheLimitBelowTheBound) {
  EXPECT_EQ(step_limit(point_failing_at(1.54e-3, 5.2e-3, "strain")),
            "strain rule below the linear spring bound (0.296 x): large strain sets the limit, "
            "not the springs' linear stability");
  EXPECT_EQ(step_limit(point_failing_at(1e-3, 2e-3, "penetration")),
            "penetration rule below the linear spring bound (0.5 x): contact sets the limit, not "
            "the springs' linear stability");
  EXPECT_EQ(step_limit(point_failing_at(3e-3, 2e-3, "energy")),
            "energy rule above the linear spring bound (1.5 x)");
  MaxStepPoint stable_everywhere = point_failing_at(1e-3, 2e-3, "energy");
  stable_everywhere.failure = {};
  stable_everywhere.search.unstable_dt = INFINITY;
  EXPECT_EQ(step_limit(stable_everywhere), "");
  MaxKsPoint ks;
  ks.bound_ks = 1e5;
  ks.unstable_ks = 2.5e4;
  ks.failure = Failure::at(0.1, 0, "why", "strain");
  EXPECT_NE(ks_limit(ks).find("strain rule below the linear spring bound (0.25 x)"),
            std::string::npos);
}

// The issue's case, reduced: a heavy 10x10 cloth pinned at two corners. Its springs' bound is
// far above the step where the strain rule stops it, and the study says so in every output.
TEST(StepLimit, AHeavyClothPinnedAtTwoCornersIsLimitedByStrainBelowTheBound) {
  const SceneDef scene = parse_scene(
      R"({"cloth": {"num_width_points": 10, "num_height_points": 10, "density": 1500.0,
          "pinned": [[0, 0], [9, 0]]}, "simulation": {"duration": 0.5}})",
      "heavy_pinned");
  MaxStepSettings settings;
  settings.runs = parse_run_specs({"mycloth:label=verlet"}, "test");
  settings.ks_search = false;
  settings.search.relative_tolerance = 0.05;
  const MaxStepStudy study = max_step_study(scene, "heavy_pinned", settings);
  ASSERT_EQ(study.steps.size(), 1u);
  const MaxStepPoint& p = study.steps[0];
  ASSERT_TRUE(p.search.bracketed);
  EXPECT_LT(p.search.unstable_dt, p.bound);
  EXPECT_EQ(p.failure.rule, "strain");
  const std::string limit = step_limit(p);
  EXPECT_EQ(limit.rfind("strain rule below the linear spring bound (", 0), 0u) << limit;
  const std::string csv = max_step_csv(study);
  EXPECT_NE(csv.find(limit), std::string::npos) << csv;
  const nlohmann::json json = max_step_json(study);
  EXPECT_EQ(json.at("steps").at(0).at("limit"), limit);
  EXPECT_EQ(json.at("bound"), kStepBoundScope);
  expect_no_promise(csv);
  expect_no_promise(json.dump());
}

}  // namespace
}  // namespace clothcmp
