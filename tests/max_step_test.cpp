// The explicit step bound (core/step_bound.h) and the max stable step study
// (compare/stability/max_step.h, compare/stability/max_step_plot.h).
#include "compare/stability/max_step.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "compare/run/solvers.h"
#include "compare/stability/max_step_plot.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "core/step_bound.h"
#include "mycloth/mycloth.h"

namespace clothcmp {
namespace {

// One spring along x from a pinned point at x = 0 to a free mass at x = 1 m: m = 1 x 1 x
// density / 2 = 0.05 kg, k = 5000 N/m, so omega = sqrt(k / m) = 316.2 rad/s and 2 / omega =
// 6.325 ms. Gravity along the spring pulls the mass from its rest length, so it oscillates
// along the spring alone (amplitude m g / k = 0.1 mm) about x = 1 + m g / k: a linear
// oscillator, whose Verlet run is stable exactly below 2 / omega (zero damping). No cap, no
// collider, no self-collision.
std::string single_spring_json(double duration, double damping = 0.0, bool pinned = true) {
  return R"({"cloth": {"width": 1.0, "height": 1.0, "num_width_points": 2, "num_height_points": 1,
     "density": 0.1, "ks": 5000.0, "damping": )" +
         std::to_string(damping) + R"(, "enable_shearing": false, "enable_bending": false)" +
         (pinned ? R"(, "pinned": [[0, 0]])" : "") + R"(},
   "simulation": {"duration": )" +
         std::to_string(duration) + R"(, "gravity": [9.8, 0.0, 0.0]},
   "mycloth": {"deformation_cap": false, "self_collision": false}})";
}

SceneDef single_spring(double duration, double damping = 0.0, bool pinned = true) {
  return parse_scene(single_spring_json(duration, damping, pinned), "single_spring");
}

constexpr double kMass = 0.05;  // kg
constexpr double kKs = 5000.0;  // N/m

TEST(StepBound, OneSpringToAPinIsExactlyKOverM) {
  const Model model = build_model(single_spring(1.0));
  EXPECT_NEAR(gershgorin_omega_max(model), std::sqrt(kKs / kMass), 1e-9);
  EXPECT_NEAR(explicit_step_bound(model), 2.0 / std::sqrt(kKs / kMass), 1e-15);
}

TEST(StepBound, FreePairIsExactlyTwoKOverM) {
  const Model model = build_model(single_spring(1.0, 0.0, false));
  EXPECT_NEAR(gershgorin_omega_max(model), std::sqrt(2.0 * kKs / kMass), 1e-9);
}

TEST(StepBound, NoSpringsIsZeroAndNoBound) {
  SceneDef scene = single_spring(1.0);
  scene.cloth.enable_structural = false;
  const Model model = build_model(scene);
  EXPECT_EQ(gershgorin_omega_max(model), 0.0);
  EXPECT_TRUE(std::isinf(explicit_step_bound(model)));
}

// The stiffness matrix at rest over the free vertices' coordinates: sum over springs of
// k (e_a - e_b)(e_a - e_b)^T (x) n n^T, pinned rows and columns left out.
Eigen::MatrixXd rest_stiffness(const Model& model, std::vector<int>& free_index) {
  free_index.assign(model.vertex_count(), -1);
  int n = 0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    if (!model.pinned[i]) free_index[i] = n++;
  }
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  for (const Spring& s : model.springs) {
    const Vec3 d = model.initial_positions[s.a] - model.initial_positions[s.b];
    const Eigen::Matrix3d block = model.stiffness(s) * d.normalized() * d.normalized().transpose();
    const int a = free_index[s.a], b = free_index[s.b];
    if (a >= 0) k.block<3, 3>(3 * a, 3 * a) += block;
    if (b >= 0) k.block<3, 3>(3 * b, 3 * b) += block;
    if (a >= 0 && b >= 0) {
      k.block<3, 3>(3 * a, 3 * b) -= block;
      k.block<3, 3>(3 * b, 3 * a) -= block;
    }
  }
  return k;
}

// The true omega_max of an 8 x 8 cloth with every spring kind (exact eigenvalues of M^-1 K;
// every mass is the same) is below Gershgorin's bound, and not far below it.
TEST(StepBound, BoundsTheTrueOmegaOfASmallCloth) {
  for (const bool pinned : {false, true}) {
    SceneDef scene;
    scene.cloth.num_width_points = 8;
    scene.cloth.num_height_points = 8;
    if (pinned) scene.cloth.pinned = {{0, 0}, {7, 0}};
    const Model model = build_model(scene);
    std::vector<int> free_index;
    const Eigen::MatrixXd k = rest_stiffness(model, free_index);
    const double largest =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(k).eigenvalues().maxCoeff();
    const double omega = std::sqrt(largest / model.mass[0]);
    const double bound = gershgorin_omega_max(model);
    EXPECT_GE(bound, omega) << "pinned " << pinned;
    EXPECT_LT(bound, 2.0 * omega) << "pinned " << pinned;
    EXPECT_LE(explicit_step_bound(model) * (1.0 - 1e-12), 2.0 / omega);
  }
}

// The default scene (50 x 50, 1 m, density 150, ks 5000, bending 0.2 ks, no pins): an interior
// vertex has 4 + 4 springs at 5000 N/m and 4 at 1000 N/m, all to free vertices, so
// omega_max^2 <= 2 x 44000 / 0.06 and the bound is 1.65 ms (the notes' "about 1.6 ms"). The
// true omega_max from power iteration on M^-1 K (a lower estimate of it) is below that.
TEST(StepBound, DefaultSceneAboveThePowerIterationEstimate) {
  const Model model = build_model(SceneDef{});
  const double m = model.mass[0];
  EXPECT_NEAR(gershgorin_omega_max(model), std::sqrt(2.0 * 44000.0 / m), 1e-6);
  EXPECT_NEAR(explicit_step_bound(model), 1.65e-3, 0.005e-3);

  // Power iteration with the Rayleigh quotient, K applied spring by spring.
  const int n = model.vertex_count();
  std::vector<Vec3> x(n), y(n);
  for (int i = 0; i < n; ++i) {
    x[i] = Vec3(std::sin(1.0 + i), std::cos(2.0 * i), std::sin(0.5 * i + 0.3));
  }
  double rayleigh = 0.0;
  for (int iteration = 0; iteration < 400; ++iteration) {
    std::fill(y.begin(), y.end(), Vec3::Zero());
    for (const Spring& s : model.springs) {
      const Vec3 d = (model.initial_positions[s.a] - model.initial_positions[s.b]).normalized();
      const Vec3 f = model.stiffness(s) * d * d.dot(x[s.a] - x[s.b]);
      y[s.a] += f;
      y[s.b] -= f;
    }
    double xy = 0.0, xx = 0.0, yy = 0.0;
    for (int i = 0; i < n; ++i) {
      xy += x[i].dot(y[i]);
      xx += x[i].squaredNorm();
      yy += y[i].squaredNorm();
    }
    rayleigh = xy / xx / m;  // omega^2 estimate, <= the largest eigenvalue
    for (int i = 0; i < n; ++i) x[i] = y[i] / std::sqrt(yy);
  }
  const double estimate = std::sqrt(rayleigh);
  EXPECT_GE(gershgorin_omega_max(model), estimate);
  EXPECT_LT(gershgorin_omega_max(model), 2.0 * estimate);
}

TEST(Bisection, FindsTheEdgeWithinTheTolerance) {
  int calls = 0;
  const auto stable = [&](double dt) {
    ++calls;
    return dt < 0.3;
  };
  const StepBisection found = find_max_stable_step(stable, 0.1, 1.0, 1e-3, 50);
  EXPECT_TRUE(found.bracketed);
  EXPECT_LT(found.stable_dt, 0.3);
  EXPECT_GE(found.unstable_dt, 0.3);
  EXPECT_LE(found.unstable_dt, found.stable_dt * (1.0 + 1e-3));
  EXPECT_EQ(found.evaluations, calls);
  EXPECT_LE(found.evaluations, 2 + 12);  // log2(ln 10 / ln 1.001) = 11.2 halvings

  // A tight bracket is kept as given: 0.31 / 0.29 needs 3 halvings to reach 1 %.
  const StepBisection tight = find_max_stable_step(stable, 0.29, 0.31, 0.01, 50);
  EXPECT_TRUE(tight.bracketed);
  EXPECT_EQ(tight.evaluations, 5);
}

TEST(Bisection, ExpandsABracketThatDoesNotHold) {
  const auto stable = [](double dt) { return dt < 0.3; };
  const StepBisection up = find_max_stable_step(stable, 0.01, 0.02, 0.01, 50);
  EXPECT_TRUE(up.bracketed);
  EXPECT_NEAR(up.stable_dt, 0.3, 0.01 * 0.3);
  const StepBisection down = find_max_stable_step(stable, 5.0, 10.0, 0.01, 50);
  EXPECT_TRUE(down.bracketed);
  EXPECT_NEAR(down.stable_dt, 0.3, 0.01 * 0.3);
}

TEST(Bisection, ReportsAnEdgeItCannotReach) {
  const auto always = [](double) { return true; };
  const StepBisection never_unstable = find_max_stable_step(always, 1.0, 2.0, 0.01, 50, 8, 10.0);
  EXPECT_FALSE(never_unstable.bracketed);
  EXPECT_EQ(never_unstable.stable_dt, 10.0);  // 2, 4, 8, then the cap
  EXPECT_TRUE(std::isinf(never_unstable.unstable_dt));
  EXPECT_EQ(never_unstable.evaluations, 4);

  const auto never = [](double) { return false; };
  const StepBisection never_stable = find_max_stable_step(never, 1.0, 2.0, 0.01, 50, 3);
  EXPECT_FALSE(never_stable.bracketed);
  EXPECT_EQ(never_stable.stable_dt, 0.0);
  EXPECT_EQ(never_stable.unstable_dt, 0.125);
  EXPECT_EQ(never_stable.evaluations, 5);  // 2, 1, then 3 halvings

  const StepBisection budget = find_max_stable_step(always, 1.0, 2.0, 0.01, 2);
  EXPECT_EQ(budget.evaluations, 2);
  EXPECT_THROW(find_max_stable_step(always, 2.0, 1.0, 0.01, 10), std::invalid_argument);
}

TEST(SceneAtStep, EverySolverRunsExactlyTheStep) {
  const SceneDef scene = single_spring(3.0);
  const SceneDef at = scene_at_step(scene, 0.004);
  EXPECT_EQ(at.steps_per_frame(), 3);  // ceil((1/90) / 0.004)
  EXPECT_NEAR(at.simulation.frames_per_second, 1.0 / 0.012, 1e-9);
  EXPECT_EQ(at.simulation.duration, 3.0);
  EXPECT_EQ(at.frame_count(), 250);
  for (const char* text :
       {"mycloth", "mycloth:steps_per_frame=7", "bullet-deformable:substeps_per_frame=5"}) {
    const PreparedRun base = prepare_run(parse_run_spec(text, "test"), scene);
    const PreparedRun run = prepare_run(spec_at_step(base, at.steps_per_frame()), at);
    EXPECT_NEAR(run.options.at("dt").get<double>(), 0.004, 1e-15) << text;
    if (run.spec.solver == "mycloth") {
      EXPECT_NEAR(make_solver(run)->dt(), 0.004, 1e-15);
    }
  }
  // A step that divides the frame interval keeps the scene's frames.
  const SceneDef same = scene_at_step(scene, scene.step_dt());
  EXPECT_EQ(same.simulation.frames_per_second, 90.0);
  EXPECT_EQ(same.steps_per_frame(), 30);
  EXPECT_EQ(scene_at_step(scene, 0.004, 123.0).cloth.ks, 123.0);
}

TEST(SceneAtStep, DropsTheScenesOwnStepsAndPinsAPerSecondRate) {
  const SceneDef scene = parse_scene(
      R"({"cloth": {"num_width_points": 4, "num_height_points": 4},
          "simulation": {"frames_per_second": 100, "dt": 0.001, "duration": 1.0},
          "bullet": {"substeps_per_frame": 10}})",
      "steps");
  const SceneDef at = scene_at_step(scene, 0.0021);
  EXPECT_FALSE(at.simulation.dt.has_value());
  EXPECT_FALSE(at.bullet.dt.has_value());
  EXPECT_FALSE(at.bullet.substeps_per_frame.has_value());

  const PreparedRun base =
      prepare_run(parse_run_spec("mycloth:damping_model=per_second:dt=0.0005", "test"), scene);
  const RunSpec spec = spec_at_step(base, 7);
  const PreparedRun run = prepare_run(spec, at);
  EXPECT_EQ(run.options.at("steps_per_frame"), 7);
  EXPECT_DOUBLE_EQ(run.options.at("damping_rate").get<double>(),
                   base.options.at("damping_rate").get<double>());
}

TEST(SceneAtStep, RefusesOverridesTheStudySets) {
  EXPECT_THROW(check_study_spec(parse_run_spec("mycloth:/simulation/dt=0.001", "x"), false),
               BadInput);
  EXPECT_THROW(check_study_spec(parse_run_spec("bullet-classic:/bullet/dt=0.001", "x"), false),
               BadInput);
  EXPECT_NO_THROW(check_study_spec(parse_run_spec("mycloth:/cloth/ks=100", "x"), false));
  EXPECT_THROW(check_study_spec(parse_run_spec("mycloth:/cloth/ks=100", "x"), true), BadInput);
}

// The bisection through simulate() and its failure rules finds verlet's max
// stable step on one spring within 2 % of 2 / omega (with zero damping it is exactly that).
TEST(MaxStableStep, VerletOnOneSpringIsTwoOverOmega) {
  const SceneDef scene = single_spring(60.0);
  MaxStepSearch search;
  search.relative_tolerance = 0.002;
  const MaxStepPoint point =
      max_stable_step(scene, parse_run_spec("mycloth:integrator=verlet", "test"), search);
  const double bound = 2.0 / std::sqrt(kKs / kMass);
  EXPECT_NEAR(point.bound, bound, 1e-15);
  EXPECT_TRUE(point.search.bracketed);
  EXPECT_NEAR(point.search.stable_dt, bound, 0.02 * bound);
  EXPECT_LE(point.search.stable_dt, bound * (1.0 + 1e-3));
  EXPECT_GE(point.search.unstable_dt, bound * (1.0 - 1e-3));
  EXPECT_TRUE(point.failure.failed);
}

// The same edge with the run stepped directly and judged by the growth of the oscillation
// alone (independent of simulate()'s rules): within 0.01 % of 2 / omega without damping,
// and of sqrt(4 - 2 d) / omega with CS184's damping d = 0.002.
TEST(MaxStableStep, DirectGrowthRuleFindsTheVerletBound) {
  for (const double percent : {0.0, 0.2}) {
    const SceneDef scene = single_spring(1.0, percent);
    const Model model = build_model(scene);
    const double amplitude = kMass * 9.8 / kKs;  // m
    const double rest = 1.0 + amplitude;         // m, the equilibrium x of the free mass
    const auto stable = [&](double dt) {
      mycloth::Options options = mycloth::options_from(scene);
      options.dt = dt;
      const mycloth::Setup setup = mycloth::make_setup(model, options);
      mycloth::State state = mycloth::make_state(model, options);
      for (int s = 0; s < 4000; ++s) {
        mycloth::step(model, setup, state);
        if (!(std::fabs(state.position[1].x() - rest) < 1e3 * amplitude)) return false;
      }
      return true;
    };
    const double omega = std::sqrt(kKs / kMass);
    const double edge = std::sqrt(4.0 - 2.0 * percent / 100.0) / omega;
    const StepBisection found = find_max_stable_step(stable, 0.5 / omega, 4.0 / omega, 1e-5, 60);
    EXPECT_TRUE(found.bracketed);
    // 1e-4: finer than the 5e-4 between the two edges.
    EXPECT_NEAR(found.stable_dt, edge, 1e-4 * edge) << "damping " << percent;
  }
}

TEST(MaxStableKs, VerletOnOneSpringAtAFixedStep) {
  const SceneDef scene = single_spring(10.0);
  MaxStepSearch search;
  search.relative_tolerance = 0.005;
  const double dt = 0.002;
  const MaxKsPoint point = max_stable_ks(scene, parse_run_spec("mycloth", "test"), dt, search);
  const double edge = 4.0 * kMass / (dt * dt);  // omega dt = 2
  EXPECT_NEAR(point.bound_ks, edge, 1e-9 * edge);
  EXPECT_TRUE(point.bracketed);
  EXPECT_NEAR(point.stable_ks, edge, 0.02 * edge);
}

MaxStepSettings small_study() {
  MaxStepSettings settings;
  settings.runs = parse_run_specs({"mycloth:label=verlet", "mycloth:integrator=symplectic_euler",
                                   "mycloth:integrator=implicit_euler:label=implicit"},
                                  "test");
  settings.ks = {500.0, 5000.0};
  settings.fixed_dt = 0.002;
  settings.search.relative_tolerance = 0.02;
  return settings;
}

TEST(MaxStepStudy, TablesDoNotDependOnThreads) {
  const SceneDef scene = single_spring(10.0);
  MaxStepSettings settings = small_study();
  const MaxStepStudy one = max_step_study(scene, "single_spring", settings);
  settings.threads = 3;
  const MaxStepStudy three = max_step_study(scene, "single_spring", settings);
  EXPECT_EQ(max_step_csv(one), max_step_csv(three));
  EXPECT_EQ(max_step_json(one), max_step_json(three));

  ASSERT_EQ(one.runs.size(), 3u);
  ASSERT_EQ(one.steps.size(), 6u);
  ASSERT_EQ(one.stiffness.size(), 3u);
  for (const MaxStepPoint& p : one.steps) {
    const double bound = 2.0 / std::sqrt(p.ks / kMass);
    EXPECT_NEAR(p.bound, bound, 1e-12);
    if (one.runs[p.run].label == "implicit") {
      EXPECT_FALSE(p.search.bracketed);  // stable at every step tried
      EXPECT_GT(p.search.stable_dt, 10.0 * bound);
    } else {
      EXPECT_TRUE(p.search.bracketed) << one.runs[p.run].label;
      EXPECT_NEAR(p.search.stable_dt, bound, 0.03 * bound) << one.runs[p.run].label;
    }
  }
  const std::string csv = max_step_csv(one);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "search,label,solver,spec,ks,dt,bound,stable,unstable,stable_over_bound,evaluations,"
            "bracketed,rule,failure,limit");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 6 + 3);
  EXPECT_EQ(max_step_json(one).at("steps").size(), 6u);
}

TEST(MaxStepStudy, RefusesABadStudyBeforeRunning) {
  const SceneDef scene = single_spring(1.0);
  MaxStepSettings settings;
  settings.runs = parse_run_specs({"mycloth:/cloth/ks=100"}, "test");
  EXPECT_THROW(max_step_study(scene, "x", settings), BadInput);
  settings.runs = parse_run_specs({"mycloth", "mycloth"}, "test");
  EXPECT_THROW(max_step_study(scene, "x", settings), BadInput);
  settings.runs = parse_run_specs({"mycloth"}, "test");
  settings.ks = {-1.0};
  EXPECT_THROW(max_step_study(scene, "x", settings), BadInput);
}

TEST(MaxStepPlot, OneCurvePerRunAndTheBoundDashed) {
  MaxStepStudy study;
  study.scene_name = "drape";
  study.runs = {{"verlet", "mycloth", "mycloth"}, {"implicit", "mycloth", "mycloth:x"}};
  for (std::size_t r = 0; r < 2; ++r) {
    for (const double ks : {500.0, 5000.0, 50000.0}) {
      MaxStepPoint p;
      p.run = r;
      p.ks = ks;
      p.bound = 0.1 / std::sqrt(ks);
      p.search.stable_dt = r == 0 ? 0.9 * p.bound : 0.5;
      p.search.unstable_dt = r == 0 ? p.bound : INFINITY;
      p.search.bracketed = r == 0;
      study.steps.push_back(p);
    }
  }
  const WorkPrecisionPlot plot = max_step_plot(study);
  ASSERT_EQ(plot.curves.size(), 3u);  // two runs, one shared bound
  EXPECT_EQ(plot.curves[2].name, "2/omega_max (Gershgorin)");
  EXPECT_TRUE(plot.curves[2].dashed);
  EXPECT_FALSE(plot.curves[0].dashed);
  const std::string svg = max_step_svg(study);
  EXPECT_EQ(svg, max_step_svg(study));
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
  EXPECT_NE(svg.find("max stable step (ms)"), std::string::npos);
  EXPECT_NE(svg.find("a lower bound"), std::string::npos);

  study.steps[0].bound *= 2.0;  // the bounds differ: one per run
  EXPECT_EQ(max_step_plot(study).curves.size(), 4u);
}

}  // namespace
}  // namespace clothcmp
