// One mass on one spring: a 2 x 1 cloth with one point pinned, structural springs only,
// no damping, no deformation cap, no self-collision. Its period is 2 pi sqrt(m/k) and
// Verlet keeps its energy bounded.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;

// The free point (1, 0) is tied to the pinned point (0, 0) by one 1 m structural spring;
// point mass = 1 * 1 * density / 2.
clothcmp::SceneDef one_spring_scene(double gravity_x) {
  const std::string text = R"({
    "cloth": {"width": 1.0, "height": 1.0, "num_width_points": 2, "num_height_points": 1,
              "density": 150.0, "ks": 5000.0, "damping": 0.0,
              "enable_structural": true, "enable_shearing": false, "enable_bending": false,
              "pinned": [[0, 0]]},
    "simulation": {"gravity": [)" +
                           std::to_string(gravity_x) + R"(, 0.0, 0.0]},
    "mycloth": {"deformation_cap": false, "self_collision": false}
  })";
  return clothcmp::parse_scene(text, "one_spring.json");
}

struct SpringCase {
  double gravity_x;        // m/s^2 along the spring
  double initial_stretch;  // m, the free point moved from rest length, at rest
  const char* name;
};

class OneSpring : public ::testing::TestWithParam<SpringCase> {};

TEST_P(OneSpring, PeriodAndEnergy) {
  const clothcmp::SceneDef scene = one_spring_scene(GetParam().gravity_x);
  const clothcmp::Model model = clothcmp::build_model(scene);
  ASSERT_EQ(model.vertex_count(), 2);
  ASSERT_EQ(model.springs.size(), 1u);
  ASSERT_TRUE(model.pinned[0] && !model.pinned[1]);
  const double m = model.mass[1];
  const double k = model.kind_stiffness[0];
  const double rest = model.springs[0].rest_length;
  const double period = 2.0 * std::numbers::pi * std::sqrt(m / k);
  // Equilibrium of the free point's x, and the amplitude about it.
  const double equilibrium = model.initial_positions[0].x() + rest + m * model.gravity.x() / k;
  const double start = model.initial_positions[1].x() + GetParam().initial_stretch;
  const double amplitude = std::fabs(start - equilibrium);
  ASSERT_GT(amplitude, 0.01);
  const double oscillation_energy = 0.5 * k * amplitude * amplitude;

  const mycloth::Options options = mycloth::options_from(scene);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  state.position[1].x() = start;
  state.previous_position[1] = state.position[1];

  std::vector<Vec3> velocity(2);
  const auto total_energy = [&] {
    mycloth::velocities(setup, state, velocity);
    return clothcmp::energies(model, state.position, velocity).total();
  };
  const double initial_energy = total_energy();

  const int steps = static_cast<int>(std::ceil(100.0 * period / setup.dt));
  std::vector<double> crossings;  // s, zero crossings of the displacement
  double previous = start - equilibrium;
  double worst_energy = 0.0, largest_displacement = 0.0;
  for (int n = 1; n <= steps; ++n) {
    mycloth::step(model, setup, state);
    ASSERT_FALSE(state.failure.failed);
    const double u = state.position[1].x() - equilibrium;
    if ((u < 0.0) != (previous < 0.0)) {
      // Linear interpolation between the two steps around the crossing.
      crossings.push_back((n - 1 + previous / (previous - u)) * setup.dt);
    }
    previous = u;
    largest_displacement = std::max(largest_displacement, std::fabs(u));
    worst_energy = std::max(worst_energy, std::fabs(total_energy() - initial_energy));
  }
  // The point stays on the spring's line.
  EXPECT_EQ(state.position[1].y(), model.initial_positions[1].y());
  EXPECT_EQ(state.position[1].z(), model.initial_positions[1].z());

  // Two crossings per period.
  ASSERT_GE(crossings.size(), 199u);
  const double measured = 2.0 * (crossings.back() - crossings.front()) / (crossings.size() - 1);
  RecordProperty("period_relative_error", clothcmp::format_double(measured / period - 1.0));
  EXPECT_NEAR(measured, period, 0.005 * period);
  // Over the first few periods alone, too.
  const double early = 2.0 * (crossings[10] - crossings[0]) / 10.0;
  EXPECT_NEAR(early, period, 0.005 * period);

  // Bounded energy over 100 periods: Verlet is symplectic, so the total (with the
  // velocity estimate (x - x_prev)/dt, half a step behind the position, an O(omega dt)
  // ~ 0.3 % error) oscillates but does not drift. Bound: 1 % of the oscillation energy
  // 1/2 k A^2 (the part that moves; the gravitational offset is arbitrary).
  RecordProperty("energy_relative_fluctuation",
                 clothcmp::format_double(worst_energy / oscillation_energy));
  EXPECT_LT(worst_energy, 0.01 * oscillation_energy);
  // And the amplitude neither grows nor decays.
  EXPECT_NEAR(largest_displacement, amplitude, 0.01 * amplitude);
}

INSTANTIATE_TEST_SUITE_P(Cases, OneSpring,
                         ::testing::Values(SpringCase{0.0, 0.1, "Stretched"},
                                           SpringCase{0.0, -0.05, "Compressed"},
                                           SpringCase{9.8, 0.0, "HungUnderGravity"}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
