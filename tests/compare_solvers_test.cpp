// The solver registry: every option's default comes from the scene and lies in its range,
// given options override it, the step is checked in one place, and every solver and
// integrator can be built from a RunSpec.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "compare/run/solvers.h"
#include "core/run_spec.h"
#include "core/scene.h"

namespace {

using clothcmp::BadInput;
using clothcmp::OptionSpec;
using clothcmp::OptionType;
using clothcmp::PreparedRun;
using clothcmp::SceneDef;

SceneDef scene_file(const std::string& name) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + name);
}

PreparedRun prepared(const std::string& text, const SceneDef& scene) {
  return clothcmp::prepare_run(clothcmp::parse_run_spec(text, "test"), scene);
}

TEST(SolverRegistry, DefaultsComeFromTheSceneAndLieInTheirRanges) {
  for (const char* name : {"drape_sphere.json", "drape_plane.json", "cs184/pinned2.json",
                           "cs184/selfCollision.json"}) {
    const SceneDef scene = scene_file(name);
    for (const clothcmp::SolverEntry& entry : clothcmp::solver_registry()) {
      const PreparedRun run = prepared(entry.name, scene);
      EXPECT_TRUE(run.given.empty());
      for (const OptionSpec& o : entry.options) {
        ASSERT_TRUE(run.options.contains(o.name)) << entry.name << " " << o.name;
        const nlohmann::json& v = run.options.at(o.name);
        switch (o.type) {
          case OptionType::boolean:
            EXPECT_TRUE(v.is_boolean()) << o.name;
            break;
          case OptionType::choice:
            ASSERT_TRUE(v.is_string()) << o.name;
            EXPECT_NE(std::find(o.choices.begin(), o.choices.end(), v.get<std::string>()),
                      o.choices.end())
                << o.name;
            break;
          case OptionType::integer:
          case OptionType::number: {
            ASSERT_TRUE(v.is_number()) << o.name;
            const double x = v.get<double>();
            EXPECT_GE(x, o.min) << entry.name << " " << o.name;
            EXPECT_LE(x, o.max) << entry.name << " " << o.name;
            if (o.min_open) {
              EXPECT_GT(x, o.min) << o.name;
            }
            break;
          }
        }
      }
    }
  }
  const SceneDef scene = scene_file("drape_sphere.json");
  const PreparedRun run = prepared("mycloth", scene);
  EXPECT_EQ(run.options.at("steps_per_frame"), scene.steps_per_frame());
  EXPECT_EQ(run.options.at("damping"), scene.cloth.damping);
  EXPECT_EQ(run.options.at("self_collision"), scene.mycloth.self_collision);
  EXPECT_EQ(run.options.at("integrator"), "verlet");
}

TEST(SolverRegistry, GivenOptionsOverrideAndReachTheSolver) {
  const SceneDef scene = scene_file("drape_sphere.json");
  const PreparedRun run = prepared(
      "mycloth:integrator=symplectic_euler:steps_per_frame=3:damping_model=per_second", scene);
  EXPECT_EQ(run.label(),
            "mycloth:integrator=symplectic_euler:steps_per_frame=3:damping_model=per_second");
  const auto solver = clothcmp::make_solver(run);
  EXPECT_DOUBLE_EQ(solver->dt(), scene.frame_interval() / 3);
  const nlohmann::json settings = solver->settings();
  EXPECT_EQ(settings["integrator"], "symplectic_euler");
  EXPECT_EQ(settings["damping_model"], "per_second");
  EXPECT_EQ(settings["steps_per_frame"], 3);

  // dt given instead of the steps: converted to whole steps per frame.
  const auto by_dt = clothcmp::make_solver(prepared("mycloth:dt=0.001111111111111111", scene));
  EXPECT_DOUBLE_EQ(by_dt->dt(), scene.frame_interval() / 10);

  // Bullet's substeps reach its step.
  const auto deformable =
      clothcmp::make_solver(prepared("bullet-deformable:substeps_per_frame=60", scene));
  EXPECT_DOUBLE_EQ(deformable->dt(), scene.frame_interval() / 60);
  EXPECT_EQ(deformable->name(), "bullet-deformable");
}

TEST(SolverRegistry, EveryIntegratorBuildsAndSteps) {
  const SceneDef scene = scene_file("drape_sphere.json");
  for (const char* integrator : {"verlet", "symplectic_euler", "implicit_euler", "xpbd"}) {
    const PreparedRun run = prepared(std::string("mycloth:integrator=") + integrator, scene);
    const auto solver = clothcmp::make_solver(run);
    for (int i = 0; i < 3; ++i) solver->step();
    EXPECT_EQ(solver->settings()["integrator"], integrator);
    EXPECT_NEAR(solver->time(), 3 * solver->dt(), 1e-15);
  }
}

TEST(SolverRegistry, SceneOverridesBuildTheirOwnModel) {
  const SceneDef scene = scene_file("drape_sphere.json");
  const PreparedRun base = prepared("mycloth", scene);
  const PreparedRun stiff = prepared("mycloth:/cloth/ks=50000", scene);
  EXPECT_EQ(base.model->kind_stiffness[0], 5000.0);
  EXPECT_EQ(stiff.model->kind_stiffness[0], 50000.0);
  EXPECT_EQ(stiff.label(), "mycloth:cloth.ks=50000");
  // The step of a scene override becomes the run's default step.
  const PreparedRun fine = prepared("mycloth:/simulation/steps_per_frame=60", scene);
  EXPECT_EQ(fine.options.at("steps_per_frame"), 60);
}

TEST(SolverRegistry, BadSpecificationsAreBadInput) {
  const SceneDef scene = scene_file("drape_sphere.json");
  for (const char* text :
       {"nosuch", "mycloth:nosuch=1", "mycloth:integrator=3", "mycloth:steps_per_frame=-1",
        "mycloth:dt=0", "mycloth:dt=0.003", "bullet-classic:deformable_mode=implicit",
        "mycloth:/cloth/ks=\"x\"",
        // scene overrides the run's solver never reads
        "bullet-deformable:/bullet/contact_hardness=0.5",
        "bullet-deformable:/bullet/position_iterations=8",
        "bullet-classic:/bullet/deformable_mode=\"implicit\"", "mycloth:/bullet/margin=0.01",
        "bullet-classic:/mycloth/self_collision=true"}) {
    EXPECT_THROW(prepared(text, scene), BadInput) << text;
  }
  // The same overrides where they are read are fine.
  for (const char* text :
       {"bullet-classic:/bullet/contact_hardness=0.5",
        "bullet-deformable:/bullet/deformable_mode=\"implicit\"",
        "mycloth:/mycloth/self_collision=true", "bullet-deformable:/bullet/margin=0.01"}) {
    EXPECT_NO_THROW(prepared(text, scene)) << text;
  }
  // An integrator's own option given to another integrator would do nothing: bad input,
  // saying which option acts with what.
  try {
    prepared("mycloth:integrator=verlet:newton_iterations=5", scene);
    ADD_FAILURE() << "expected BadInput";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("option \"newton_iterations\" acts only with "
                                         "integrator=implicit_euler; this run's integrator is "
                                         "verlet"),
              std::string::npos)
        << e.what();
  }
  for (const char* text : {"mycloth:contact_in_solve=true", "mycloth:cg_tolerance=1e-6",
                           "mycloth:integrator=xpbd:linear_solver=cholesky",
                           "mycloth:integrator=implicit_euler:xpbd_iterations=3",
                           // resting plane contacts under CS184's per-step friction
                           "mycloth:plane_contact=resting"}) {
    EXPECT_THROW(prepared(text, scene), BadInput) << text;
  }
  for (const char* text :
       {"mycloth:integrator=implicit_euler:contact_in_solve=true:cg_iterations=50",
        "mycloth:integrator=xpbd:xpbd_iterations=3",
        "mycloth:friction_model=per_second:plane_contact=resting"}) {
    EXPECT_NO_THROW(prepared(text, scene)) << text;
  }
  EXPECT_THROW(clothcmp::prepare_runs({clothcmp::parse_run_spec("mycloth", "a"),
                                       clothcmp::parse_run_spec("mycloth", "b")},
                                      scene),
               BadInput);
}

}  // namespace
