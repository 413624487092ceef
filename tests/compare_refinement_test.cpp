// Error bars from step refinement (compare/verdict/refinement.h): the estimate's formulas, the
// verdict's rule, and the observed order on a smooth case without contact.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "compare/verdict/refinement.h"
#include "core/text.h"
#include "oscillating_cloth.h"

namespace clothcmp {
namespace {

TEST(ErrorBar, HalvingDifferencesGiveTheirOrderAndRichardsonsEstimate) {
  // d1 = C h^p (1 - 2^-p), d2 = d1 / 2^p: first order, then second.
  const ErrorBar first = error_bar(2, 0.004, 0.002, 1);
  EXPECT_NEAR(first.observed_order, 1.0, 1e-12);
  EXPECT_TRUE(first.asymptotic);
  EXPECT_FALSE(first.order_assumed);
  EXPECT_NEAR(first.estimate, kObservedOrderSafety * 0.004 * 2.0, 1e-15);

  const ErrorBar second = error_bar(2, 0.004, 0.001, 2);
  EXPECT_NEAR(second.observed_order, 2.0, 1e-12);
  EXPECT_TRUE(second.asymptotic);
  EXPECT_NEAR(second.estimate, kObservedOrderSafety * 0.004 * 4.0 / 3.0, 1e-15);
}

TEST(ErrorBar, AnOrderFarFromTheExpectedOneGivesNoErrorBar) {
  const ErrorBar stalled = error_bar(2, 0.004, 0.0039, 1);  // p ~ 0.04: not converging
  EXPECT_FALSE(stalled.asymptotic);
  EXPECT_TRUE(std::isnan(stalled.estimate));
  EXPECT_NEAR(stalled.observed_order, std::log2(0.004 / 0.0039), 1e-12);

  const ErrorBar flipped = error_bar(2, 0.004, -0.002, 1);  // a signed figure changing sign
  EXPECT_FALSE(flipped.asymptotic);
  EXPECT_TRUE(std::isnan(flipped.observed_order));

  const ErrorBar still = error_bar(2, 0.0, 0.0, 1);  // the figure does not move at all
  EXPECT_TRUE(still.asymptotic);
  EXPECT_EQ(still.estimate, 0.0);
}

TEST(ErrorBar, OneLevelAssumesTheOrderWithTheLargerSafetyFactor) {
  const ErrorBar bar = error_bar(1, -0.003, std::nan(""), 1);
  EXPECT_EQ(bar.levels, 1);
  EXPECT_TRUE(bar.order_assumed);
  EXPECT_TRUE(std::isnan(bar.observed_order));
  EXPECT_NEAR(bar.estimate, kAssumedOrderSafety * 0.003 * 2.0, 1e-15);
  EXPECT_EQ(error_bar(0, 0.003, 0.001, 1).levels, 0);
}

TEST(GapVerdict, AGapCountsOnlyBeyondTheSumOfBothEstimates) {
  const ErrorBar a = error_bar(2, 0.004, 0.002, 1);  // e = 0.01
  const ErrorBar b = error_bar(2, 0.002, 0.001, 1);  // e = 0.005
  EXPECT_EQ(gap_verdict(0.016, a, b, "a", "b").verdict, Verdict::differ);
  EXPECT_EQ(gap_verdict(-0.016, a, b, "a", "b").verdict, Verdict::differ);  // |b - a|
  EXPECT_EQ(gap_verdict(0.014, a, b, "a", "b").verdict, Verdict::within_error);

  const GapVerdict stalled = gap_verdict(1.0, a, error_bar(2, 0.004, 0.0039, 1), "a", "stalled");
  EXPECT_EQ(stalled.verdict, Verdict::inconclusive);
  EXPECT_NE(stalled.why.find("stalled is not in the asymptotic range"), std::string::npos)
      << stalled.why;
  EXPECT_EQ(gap_verdict(1.0, a, ErrorBar{}, "a", "b").verdict, Verdict::no_error_bar);
}

// The oscillating cloth of tests/oscillating_cloth.h (no contact, no cap) over 0.3 s, read
// from text so that runs may override its values.
SceneDef smooth_scene() {
  SceneDef scene = parse_scene(R"({
    "cloth": {"width": 0.5, "height": 0.5, "num_width_points": 8, "num_height_points": 8,
              "damping": 0.0, "pinned": [[0, 0], [7, 0]]},
    "simulation": {"duration": 0.3},
    "mycloth": {"deformation_cap": false, "self_collision": false}})",
                               "smooth.json");
  const SceneDef fixture = oscillating_cloth::scene();
  EXPECT_EQ(build_model(scene).initial_positions, build_model(fixture).initial_positions);
  return scene;
}

RunSpec spec(const std::string& text) { return parse_run_spec(text, "test"); }

TEST(PlanRefinement, EachLevelHalvesTheStepWithPerSecondLaws) {
  const SceneDef scene = smooth_scene();
  const RefinementPlan plan = plan_refinement(
      prepare_runs({spec("mycloth:refine=2"), spec("bullet-deformable")}, scene), 1);
  ASSERT_EQ(plan.compared, 2u);
  ASSERT_EQ(plan.runs.size(), 5u);  // 2 levels of mycloth, the default 1 of Bullet
  const std::vector<std::size_t> mycloth_ladder = {0, 2, 3};
  EXPECT_EQ(plan.ladders[0], mycloth_ladder);
  EXPECT_EQ(plan.runs[2].label(), "mycloth-x2");
  EXPECT_EQ(plan.runs[3].label(), "mycloth-x4");
  EXPECT_EQ(plan.runs[4].label(), "bullet-deformable-x2");
  const int steps = plan.runs[0].options.at("steps_per_frame").get<int>();
  EXPECT_EQ(plan.runs[3].options.at("steps_per_frame").get<int>(), 4 * steps);
  EXPECT_EQ(plan.runs[4].options.at("steps_per_frame").get<int>(),
            2 * plan.runs[1].options.at("steps_per_frame").get<int>());
  EXPECT_EQ(plan.runs[3].options.at("damping_model"), "per_second");
  EXPECT_EQ(plan.runs[3].options.at("friction_model"), "per_second");
  EXPECT_EQ(plan.runs[3].options.at("plane_contact"), "resting");
  // CS184's run's own plane rule is not step-consistent, its refinements' are; Bullet's
  // paths do not say.
  EXPECT_EQ(step_consistent_plane_contact(plan.runs[0]), false);
  EXPECT_EQ(step_consistent_plane_contact(plan.runs[3]), true);
  EXPECT_EQ(step_consistent_plane_contact(plan.runs[4]), std::nullopt);
  // The drag rate removes the per-step percentage at the compared run's step.
  const double dt = plan.runs[0].options.at("dt").get<double>();
  const double keep = std::exp(-plan.runs[3].options.at("damping_rate").get<double>() * dt);
  EXPECT_NEAR(keep, 1.0 - plan.runs[0].options.at("damping").get<double>() / 100.0, 1e-15);
  EXPECT_EQ(plan.runs[3].model, plan.runs[0].model);

  EXPECT_EQ(plan_refinement(prepare_runs({spec("mycloth"), spec("bullet-deformable")}, scene), 0)
                .runs.size(),
            2u);
  EXPECT_THROW(
      plan_refinement(prepare_runs({spec("mycloth"), spec("mycloth:label=mycloth-x2")}, scene), 1),
      BadInput);
}

// The observed order at the last frame of the RMS vertex distance between levels.
double observed_rms_order(const std::string& run_text) {
  const SceneDef scene = smooth_scene();
  const RefinementPlan plan = plan_refinement(prepare_runs({spec(run_text)}, scene), 2);
  const std::vector<SampledRun> all = run_solvers(plan.runs, 2, false);
  const std::vector<RunRefinement> refinement = measure_refinement(plan, all, 2);
  const std::vector<MetricsColumn> columns = metrics_columns(refinement.front().steps);
  for (const MetricsColumn& column : columns) {
    if (column.name != "rms") continue;
    const std::size_t last = refinement.front().steps.front().metrics.size() - 1;
    const ErrorBar bar = column_error_bar(refinement.front(), column, last);
    EXPECT_EQ(bar.levels, 2) << run_text;
    EXPECT_EQ(bar.expected_order, 1) << run_text;
    return bar.observed_order;
  }
  ADD_FAILURE() << "no rms column";
  return NAN;
}

TEST(Refinement, EveryIntegratorShowsItsOrderWithoutContact) {
  for (const std::string integrator : {"verlet", "symplectic_euler", "implicit_euler", "xpbd"}) {
    const double order = observed_rms_order("mycloth:integrator=" + integrator);
    EXPECT_NEAR(order, 1.0, 0.3) << integrator;
  }
  EXPECT_NEAR(observed_rms_order("bullet-deformable"), 1.0, 0.3);
}

TEST(Refinement, AStiffnessChangeDiffersAndAnotherIntegratorAgreesWithinError) {
  const SceneDef scene = smooth_scene();
  const auto verdict_of = [&](const std::string& b) {
    const RefinementPlan plan = plan_refinement(prepare_runs({spec("mycloth"), spec(b)}, scene), 2);
    const std::vector<SampledRun> all = run_solvers(plan.runs, 2, false);
    const std::vector<RunRefinement> refinement = measure_refinement(plan, all, 2);
    const std::vector<SampledRun> compared(all.begin(), all.begin() + 2);
    const std::vector<PairSeries> pairs = compare_runs(*compared[0].model, compared, 2);
    const std::vector<MetricsColumn> columns = metrics_columns(pairs);
    for (const FigureVerdict& v : pair_verdicts(pairs[0], &refinement[0], &refinement[1], columns,
                                                pairs[0].metrics.size() - 1)) {
      if (v.column->name == "rms") return v.verdict;
    }
    return GapVerdict{};
  };
  const GapVerdict stiffer = verdict_of("mycloth:/cloth/ks=10000");
  EXPECT_EQ(stiffer.verdict, Verdict::differ) << stiffer.why;
  const GapVerdict symplectic = verdict_of("mycloth:integrator=symplectic_euler");
  EXPECT_EQ(symplectic.verdict, Verdict::within_error) << symplectic.why;
}

}  // namespace
}  // namespace clothcmp
