// The two damping laws. per_step (CS184's): the velocity term loses d per cent at every
// step, so refining the step changes the physics. per_second: velocity decays as
// exp(-rate t) whatever the step, with the rate chosen so that both laws agree at the
// scene's own step.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"
#include "oscillating_cloth.h"

namespace {

using clothcmp::Integrator;
using clothcmp::StepLaw;
using clothcmp::Vec3;

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Free points (every spring kind off) falling with CS184's 0.2 % damping: the integrator
// tests' free fall, at 2 x 2 points.
clothcmp::SceneDef falling_scene(StepLaw law) {
  clothcmp::SceneDef scene = oscillating_cloth::free_fall_scene();
  scene.cloth.num_width_points = 2;
  scene.cloth.num_height_points = 2;
  scene.cloth.damping = 0.2;
  scene.mycloth.damping_model = law;
  return scene;
}

// Falling speed after 3 s: 16 time constants of the 5.4 /s decay, so within 1e-7 of the
// terminal speed (measured: 3 s and 4 s differ by 9e-8 relative).
double speed_after_three_seconds(StepLaw law, Integrator integrator, int steps_per_frame) {
  const clothcmp::SceneDef scene = falling_scene(law);
  const clothcmp::Model model = clothcmp::build_model(scene);
  const mycloth::Options options = oscillating_cloth::options(scene, integrator, steps_per_frame);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  const long steps = std::lround(3.0 / setup.dt);
  for (long s = 0; s < steps; ++s) mycloth::step(model, setup, state);
  EXPECT_FALSE(state.failure.failed);
  std::vector<Vec3> v(model.vertex_count());
  mycloth::velocities(setup, state, v);
  return -v[0].y();
}

class TerminalSpeed : public testing::TestWithParam<Integrator> {};

// per_second: u_{n+1} = keep u_n + g dt (Verlet; symplectic Euler damps the sum,
// keep (u_n + g dt)) with keep = exp(-r dt), so the terminal speed is
// g dt / (1 - exp(-r dt)) = (g / r)(1 + r dt / 2 + ...): independent of the step to
// first order. r = -ln(0.998) * 2700 = 5.405 /s, g / r = 1.81300 m/s. Measured, Verlet:
// 1.814815 m/s at 30 steps per frame, 1.813907 at 60, a change of -0.050 %; symplectic
// Euler: 1.811185 and 1.812092, +0.050 %. Bound: 1 %.
TEST_P(TerminalSpeed, PerSecondDampingDoesNotDependOnTheStep) {
  const double coarse = speed_after_three_seconds(StepLaw::per_second, GetParam(), 30);
  const double fine = speed_after_three_seconds(StepLaw::per_second, GetParam(), 60);
  RecordProperty("relative_change", clothcmp::format_double(fine / coarse - 1.0));
  EXPECT_LT(std::fabs(fine / coarse - 1.0), 0.01);
  // Both near g / r (within r dt / 2 = 0.1 % at the scene's step).
  const double rate = -std::log1p(-0.002) * 2700.0;
  EXPECT_NEAR(coarse, 9.8 / rate, 0.002 * 9.8 / rate);
  EXPECT_NEAR(fine, 9.8 / rate, 0.002 * 9.8 / rate);
}

// per_step (CS184's, the old behaviour): keep = 1 - d/100 whatever the step, so the
// terminal speed g dt / (d/100) is proportional to the step. Measured: 1.814815 m/s at
// 30 steps per frame, 0.907407 at 60, a ratio of 0.5000 (to 1e-7); bound: within 1 % of
// one half.
TEST_P(TerminalSpeed, PerStepDampingHalvesItWithTheStep) {
  const double coarse = speed_after_three_seconds(StepLaw::per_step, GetParam(), 30);
  const double fine = speed_after_three_seconds(StepLaw::per_step, GetParam(), 60);
  RecordProperty("ratio", clothcmp::format_double(fine / coarse));
  EXPECT_NEAR(fine / coarse, 0.5, 0.005);
  // The closed forms: Verlet g dt / (1 - keep), symplectic Euler keep g dt / (1 - keep).
  const double dt = 1.0 / 2700.0, keep = 0.998;
  const double expected = (GetParam() == Integrator::verlet ? 1.0 : keep) * 9.8 * dt / (1 - keep);
  EXPECT_NEAR(coarse, expected, 1e-6 * expected);
}

INSTANTIATE_TEST_SUITE_P(Integrators, TerminalSpeed,
                         testing::Values(Integrator::verlet, Integrator::symplectic_euler),
                         [](const testing::TestParamInfo<Integrator>& info) {
                           return std::string(clothcmp::integrator_name(info.param));
                         });

// options_from: damping_rate = -ln(1 - d/100) / dt_scene, so per_second at the scene's own
// step keeps exp(-rate dt) = 1 - d/100 of the velocity, as per_step does. log1p and exp
// each round to within an ulp or so: a few ulps of 1 - d/100 apart at most.
TEST(DampingLaws, PerSecondAtTheScenesStepIsCs184sFactor) {
  for (const double d : {0.0, 0.2, 1.0, 20.0, 50.0, 99.0}) {
    SCOPED_TRACE("damping " + clothcmp::format_double(d));
    clothcmp::SceneDef scene = falling_scene(StepLaw::per_second);
    scene.cloth.damping = d;
    const mycloth::Options options = mycloth::options_from(scene);
    EXPECT_EQ(options.damping_model, StepLaw::per_second);
    EXPECT_EQ(options.damping_percent, d);
    EXPECT_EQ(options.dt, scene.step_dt());
    // log(1 - x) with 1 - x rounded is off by up to eps / x relative (5e-14 at x = 0.002):
    // hence 1e-12 against this plain form; the factor below is the precise check.
    const double rate = -std::log(1.0 - d / 100.0) / scene.step_dt();
    EXPECT_NEAR(options.damping_rate, rate, 1e-12 * rate);
    const clothcmp::Model model = clothcmp::build_model(scene);
    const double keep = 1.0 - d / 100.0;
    EXPECT_NEAR(mycloth::make_setup(model, options).velocity_keep, keep, 4 * kEps * keep);

    // per_step: exactly CS184's factor, at any step.
    mycloth::Options per_step = options;
    per_step.damping_model = StepLaw::per_step;
    EXPECT_EQ(mycloth::make_setup(model, per_step).velocity_keep, keep);
    per_step.steps_per_frame = 60;
    per_step.dt = scene.frame_interval() / 60;
    EXPECT_EQ(mycloth::make_setup(model, per_step).velocity_keep, keep);

    // per_second at half the step: the square root of the factor, per step.
    mycloth::Options half = options;
    half.steps_per_frame = 60;
    half.dt = scene.frame_interval() / 60;
    EXPECT_NEAR(mycloth::make_setup(model, half).velocity_keep, std::sqrt(keep), 4 * kEps);
  }
}

// The default of a scene is per_step with CS184's 0.2 %.
TEST(DampingLaws, DefaultIsCs184sPerStep) {
  const clothcmp::SceneDef scene;
  const mycloth::Options options = mycloth::options_from(scene);
  EXPECT_EQ(options.damping_model, StepLaw::per_step);
  EXPECT_EQ(options.damping_percent, 0.2);
  EXPECT_EQ(mycloth::make_setup(clothcmp::build_model(scene), options).velocity_keep, 0.998);
}

// At the scene's step the two laws give the same run to rounding: CS184's pinned2 for
// 10 frames, where per_step is CS184's run (mycloth_reference_test holds it to the
// reference). The factors differ by at most a few ulps; measured distance after 300 steps
// 0 m (the factors are equal here); bound 1e-12 m.
TEST(DampingLaws, BothLawsGiveTheSameRunAtTheScenesStep) {
  clothcmp::SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/pinned2.json");
  scene.mycloth.self_collision = false;
  const clothcmp::Model model = clothcmp::build_model(scene);
  std::vector<Vec3> positions[2];
  for (const StepLaw law : {StepLaw::per_step, StepLaw::per_second}) {
    mycloth::Options options = mycloth::options_from(scene);
    options.damping_model = law;
    const mycloth::Setup setup = mycloth::make_setup(model, options);
    mycloth::State state = mycloth::make_state(model, options);
    for (int s = 0; s < 300; ++s) mycloth::step(model, setup, state);
    ASSERT_FALSE(state.failure.failed);
    positions[static_cast<int>(law)] = state.position;
  }
  double largest = 0.0, moved = 0.0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    largest = std::max(largest, (positions[0][i] - positions[1][i]).norm());
    moved = std::max(moved, (positions[0][i] - model.initial_positions[i]).norm());
  }
  RecordProperty("max_difference_m", clothcmp::format_double(largest));
  EXPECT_LT(largest, 1e-12);
  EXPECT_GT(moved, 0.01);
}

}  // namespace
