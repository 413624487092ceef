// The built-in solvers' registry entries: mycloth and the two Bullet paths, with their
// options, factories and facts (compare/run/solvers.h's SolverEntry).
#include "compare/run/builtin_solvers.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bullet_ref/bullet_ref.h"
#include "core/run_files.h"
#include "core/text.h"
#include "core/timing.h"
#include "mycloth/mycloth.h"

namespace clothcmp {

using nlohmann::json;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

constexpr std::string_view kIntegratorNames[] = {"verlet", "symplectic_euler", "implicit_euler",
                                                 "xpbd"};

constexpr std::string_view kStepLawNames[] = {"per_step", "per_second"};

constexpr std::string_view kLinearSolverNames[] = {"cg", "cholesky"};

constexpr std::string_view kContactRuleNames[] = {"cs184", "bullet_deformable"};

constexpr std::string_view kPlaneContactNames[] = {"crossing", "resting"};

constexpr std::string_view kDeformableModeNames[] = {"explicit", "implicit"};

std::size_t choice_index(const json& value, std::span<const std::string_view> choices) {
  const std::string& text = value.get_ref<const std::string&>();
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (choices[i] == text) return i;
  }
  return 0;  // unreachable: values are checked against the choices when prepared
}

OptionSpec choice(std::string name, std::span<const std::string_view> choices,
                  std::string description, std::function<json(const SceneDef&)> default_of) {
  OptionSpec spec;
  spec.name = std::move(name);
  spec.type = OptionType::choice;
  spec.choices.assign(choices.begin(), choices.end());
  spec.description = std::move(description);
  spec.default_of = std::move(default_of);
  return spec;
}

OptionSpec boolean(std::string name, std::string description,
                   std::function<json(const SceneDef&)> default_of) {
  OptionSpec spec;
  spec.name = std::move(name);
  spec.type = OptionType::boolean;
  spec.description = std::move(description);
  spec.default_of = std::move(default_of);
  return spec;
}

}  // namespace

OptionSpec integer(std::string name, double min, double max, std::string description,
                   std::function<json(const SceneDef&)> default_of) {
  OptionSpec spec;
  spec.name = std::move(name);
  spec.type = OptionType::integer;
  spec.min = min;
  spec.max = max;
  spec.description = std::move(description);
  spec.default_of = std::move(default_of);
  return spec;
}

OptionSpec number(std::string name, std::string unit, double min, bool min_open, double max,
                  std::string description, std::function<json(const SceneDef&)> default_of) {
  OptionSpec spec;
  spec.name = std::move(name);
  spec.type = OptionType::number;
  spec.unit = std::move(unit);
  spec.min = min;
  spec.min_open = min_open;
  spec.max = max;
  spec.description = std::move(description);
  spec.default_of = std::move(default_of);
  return spec;
}

// Steps per frame from the options: dt when it was given (it must divide the frame
// interval, and agree with steps_per_frame when both were given), else the steps.
int resolve_steps(const PreparedRun& run, const std::string& steps_name) {
  const bool dt_given = std::find(run.given.begin(), run.given.end(), "dt") != run.given.end();
  const int steps = run.options.at(steps_name).get<int>();
  if (!dt_given) return steps;
  const double dt = run.options.at("dt").get<double>();
  const int dt_steps = steps_in_interval(run.scene.frame_interval(), dt);
  if (dt_steps == 0) {
    throw BadInput(run.spec.origin + ": " + run.label() +
                   ": option \"dt\": expected a step "
                   "dividing the frame interval " +
                   format_double(run.scene.frame_interval()) +
                   " s into a whole number of steps, got " + format_double(dt) + " s");
  }
  const bool steps_given =
      std::find(run.given.begin(), run.given.end(), steps_name) != run.given.end();
  if (steps_given && dt_steps != steps) {
    throw BadInput(run.spec.origin + ": " + run.label() + ": options \"dt\" and \"" + steps_name +
                   "\" disagree: " + std::to_string(dt_steps) + " against " +
                   std::to_string(steps) + " steps per frame");
  }
  return dt_steps;
}

namespace {

// `spec`, which acts only when `option` is `value`.

OptionSpec only_with(OptionSpec spec, std::string option, std::string value) {
  spec.applies_with_option = std::move(option);
  spec.applies_with_value = std::move(value);
  return spec;
}

std::vector<OptionSpec> mycloth_options() {
  using mycloth::options_from;
  std::vector<OptionSpec> o;
  o.push_back(choice("integrator", kIntegratorNames,
                     "verlet is CS184's; symplectic_euler is Bullet's explicit deformable "
                     "integrator; implicit_euler is backward Euler (Baraff-Witkin); xpbd is "
                     "extended position-based dynamics, one substep per step",
                     [](const SceneDef& s) { return integrator_name(s.mycloth.integrator); }));
  for (OptionSpec& step : step_options(&SceneDef::steps_per_frame)) {
    o.push_back(std::move(step));
  }
  o.push_back(choice("damping_model", kStepLawNames,
                     "per_step: CS184's percent per step; per_second: a drag rate in 1/s, the "
                     "same physics at every step",
                     [](const SceneDef& s) { return step_law_name(s.mycloth.damping_model); }));
  o.push_back(number("damping", "% per step", 0.0, false, 100.0,
                     "per_step law: per cent of the velocity removed at every step",
                     [](const SceneDef& s) { return s.cloth.damping; }));
  o.push_back(number("damping_rate", "1/s", 0.0, false, 1e9,
                     "per_second law: v decays as exp(-rate t); default -ln(1 - damping/100) / "
                     "the scene's step, equal to per_step there",
                     [](const SceneDef& s) { return options_from(s).damping_rate; }));
  o.push_back(choice("friction_model", kStepLawNames,
                     "per_step: CS184's contact rule at every step; per_second: the friction "
                     "scaled to the step so the loss per second of contact is the scene's",
                     [](const SceneDef& s) { return step_law_name(s.mycloth.friction_model); }));
  o.push_back(only_with(choice("plane_contact", kPlaneContactNames,
                               "crossing: CS184's, a plane acts on a point that crossed it and "
                               "leaves it 0.1 mm above, so a point at rest hops; resting: also "
                               "on a point within that 0.1 mm, so one at rest is in contact on "
                               "every step (the rule of refined runs)",
                               [](const SceneDef&) { return "crossing"; }),
                        "friction_model", "per_second"));
  o.push_back(boolean("deformation_cap", "CS184's 10 % stretch limit (Provot 1995)",
                      [](const SceneDef& s) { return s.mycloth.deformation_cap; }));
  o.push_back(number("deformation_cap_ratio", "", 1.0, true, 100.0,
                     "longest a spring may be, as a multiple of its rest length",
                     [](const SceneDef& s) { return s.mycloth.deformation_cap_ratio; }));
  o.push_back(boolean("self_collision", "CS184's spatial-hash self-collision",
                      [](const SceneDef& s) { return s.mycloth.self_collision; }));
  o.push_back(integer("constraint_passes", 1, 1000,
                      "passes of the colliders and the deformation cap per step, at most "
                      "(CS184: 1); more go on until the cap has nothing left to shorten, "
                      "for large steps",
                      [](const SceneDef& s) { return options_from(s).constraint_passes; }));
  o.push_back(only_with(
      integer("newton_iterations", 1, 100, "implicit_euler: Newton iterations per step, at most",
              [](const SceneDef& s) { return options_from(s).newton_iterations; }),
      "integrator", "implicit_euler"));
  o.push_back(
      only_with(number("newton_tolerance", "", 0.0, true, 1.0,
                       "implicit_euler: Newton stops when the residual is this small, relative "
                       "to the weight of the cloth over one step",
                       [](const SceneDef& s) { return options_from(s).newton_tolerance; }),
                "integrator", "implicit_euler"));
  o.push_back(only_with(choice("linear_solver", kLinearSolverNames,
                               "implicit_euler: conjugate gradient or sparse Cholesky",
                               [](const SceneDef& s) {
                                 return options_from(s).linear_solver ==
                                                mycloth::LinearSolver::cholesky
                                            ? "cholesky"
                                            : "cg";
                               }),
                        "integrator", "implicit_euler"));
  o.push_back(only_with(boolean("contact_in_solve",
                                "implicit_euler: sphere and plane contacts held inside the solve "
                                "(Baraff-Witkin's filter), not only by the colliders after it",
                                [](const SceneDef& s) { return options_from(s).contact_in_solve; }),
                        "integrator", "implicit_euler"));
  o.push_back(only_with(integer("cg_iterations", 1, 1e6,
                                "implicit_euler: conjugate gradient iterations per solve, at most",
                                [](const SceneDef& s) { return options_from(s).cg_iterations; }),
                        "integrator", "implicit_euler"));
  o.push_back(only_with(number("cg_tolerance", "", 0.0, true, 1.0,
                               "implicit_euler: relative residual of each linear solve",
                               [](const SceneDef& s) { return options_from(s).cg_tolerance; }),
                        "integrator", "implicit_euler"));
  o.push_back(only_with(choice("contact_rule", kContactRuleNames,
                               "cs184: the write-up's projection to the surface; "
                               "bullet_deformable: Bullet's deformable node contacts on "
                               "velocities (for --matched)",
                               [](const SceneDef&) { return "cs184"; }),
                        "integrator", "symplectic_euler"));
  o.push_back(only_with(number("contact_sdf_voxel", "m", 0.0, false, 1.0,
                               "bullet_deformable: spheres as Bullet's sparse signed distance "
                               "field of this voxel gives them (0: the exact sphere)",
                               [](const SceneDef& s) { return s.bullet.sdf_voxel; }),
                        "contact_rule", "bullet_deformable"));
  o.push_back(only_with(integer("xpbd_iterations", 1, 1000, "xpbd: constraint passes per step",
                                [](const SceneDef& s) { return options_from(s).xpbd_iterations; }),
                        "integrator", "xpbd"));
  return o;
}

mycloth::Options mycloth_options_of(const PreparedRun& run) {
  const OptionValues& v = run.options;
  mycloth::Options o = mycloth::options_from(run.scene);
  o.integrator = static_cast<Integrator>(choice_index(v.at("integrator"), kIntegratorNames));
  o.steps_per_frame = v.at("steps_per_frame").get<int>();
  o.dt = run.scene.frame_interval() / o.steps_per_frame;
  o.damping_model = static_cast<StepLaw>(choice_index(v.at("damping_model"), kStepLawNames));
  o.damping_percent = v.at("damping").get<double>();
  o.damping_rate = v.at("damping_rate").get<double>();
  o.friction_model = static_cast<StepLaw>(choice_index(v.at("friction_model"), kStepLawNames));
  o.plane_contact = choice_index(v.at("plane_contact"), kPlaneContactNames) == 1
                        ? mycloth::PlaneContact::resting
                        : mycloth::PlaneContact::crossing;
  o.deformation_cap = v.at("deformation_cap").get<bool>();
  o.deformation_cap_ratio = v.at("deformation_cap_ratio").get<double>();
  o.self_collision = v.at("self_collision").get<bool>();
  o.constraint_passes = v.at("constraint_passes").get<int>();
  o.newton_iterations = v.at("newton_iterations").get<int>();
  o.newton_tolerance = v.at("newton_tolerance").get<double>();
  o.linear_solver = choice_index(v.at("linear_solver"), kLinearSolverNames) == 1
                        ? mycloth::LinearSolver::cholesky
                        : mycloth::LinearSolver::conjugate_gradient;
  o.contact_in_solve = v.at("contact_in_solve").get<bool>();
  o.contact_rule = choice_index(v.at("contact_rule"), kContactRuleNames) == 1
                       ? mycloth::ContactRule::bullet_deformable
                       : mycloth::ContactRule::cs184;
  o.contact_sdf_voxel = v.at("contact_sdf_voxel").get<double>();
  o.cg_iterations = v.at("cg_iterations").get<int>();
  o.cg_tolerance = v.at("cg_tolerance").get<double>();
  o.xpbd_iterations = v.at("xpbd_iterations").get<int>();
  return o;
}

std::unique_ptr<Solver> make_mycloth(const PreparedRun& run) {
  return mycloth::make_solver(*run.model, mycloth_options_of(run));
}

// Every integrator's positions are first order in a scene: symplectic and implicit Euler

// and XPBD (one substep per step) by construction, and CS184's Verlet by its start: with

// x_prev = x_0 its first step moves a dt^2 where the motion moves a dt^2 / 2, an error of

// a t dt / 2 that it keeps (second order only from a start in equilibrium).

int mycloth_order(const OptionValues&) { return 1; }

// Measured on this machine at 50x50 (README, Speed): verlet ~12 ns per vertex-step,

// implicit Euler ~500, XPBD ~110; self-collision adds about half of verlet's cost.

double mycloth_cost(const OptionValues& v) {
  const std::string integrator = v.at("integrator").get<std::string>();
  double cost = integrator == "implicit_euler" ? 500.0 : integrator == "xpbd" ? 110.0 : 12.0;
  if (v.at("self_collision").get<bool>()) cost += 6.0;
  return cost;
}

// Peak resident bytes per vertex, measured (docs/hardening.md): the slope of peak RSS from

// 128x128 to 256x256 drapes of 0.4 s, less the stability ring, rounded up by a quarter so

// the estimate errs high.

std::uint64_t mycloth_bytes(const OptionValues& v) {
  const auto found = v.find("integrator");
  const std::string integrator =
      found != v.end() && found->second.is_string() ? found->second.get<std::string>() : "";
  if (integrator == "implicit_euler") return 2100;
  if (integrator == "xpbd") return 1400;
  return 1000;  // verlet, symplectic_euler
}

// The stability suite's mycloth runs: every integrator at the scene's step, and

// implicit_euler at one step per frame, alone and with the contacts held inside the solve

// and the colliders and the cap repeated until the cap settles: at one step per frame

// CS184's single pass of them after the solve is what fails (mycloth/mycloth.h).

const std::vector<std::string> kMyclothStabilityRuns = {
    "label=verlet",
    "integrator=symplectic_euler:label=symplectic_euler",
    "integrator=implicit_euler:label=implicit_euler",
    "integrator=xpbd:label=xpbd",
    "integrator=implicit_euler:steps_per_frame=1:damping_model=per_second:"
    "label=implicit_euler-1_per_frame",
    "integrator=implicit_euler:steps_per_frame=1:damping_model=per_second:"
    "constraint_passes=100:contact_in_solve=true:label=implicit_euler-1_per_frame-contacts"};

SolverEntry mycloth_entry() {
  SolverEntry e;
  e.name = "mycloth";
  e.description = "our mass-spring solver; its verlet integrator is CS184's ClothSim exactly";
  e.role = SolverRole::ours;
  e.options = mycloth_options();
  e.steps_option = kStepsOption;
  e.make = make_mycloth;
  e.step_consistent_planes = [](const PreparedRun& run) {
    return mycloth::step_consistent_plane_contact(mycloth_options_of(run));
  };
  e.expected_order = mycloth_order;
  e.cost_hint = mycloth_cost;
  e.bytes_per_vertex = mycloth_bytes;
  e.default_run = true;
  e.sweep_families = {"integrator=verlet", "integrator=symplectic_euler",
                      "integrator=implicit_euler", "integrator=xpbd"};
  e.sweep_ladder = {1, 2, 4, 8, 16, 32, 64};
  e.stability_runs = kMyclothStabilityRuns;
  e.scene_keys.emplace_back().section = "mycloth";
  return e;
}

int bullet_default_substeps(const SceneDef& s) {
  return s.bullet.substeps_per_frame ? *s.bullet.substeps_per_frame : s.steps_per_frame();
}

std::vector<OptionSpec> bullet_options(bullet_ref::Path path) {
  // Bullet's own word, a substep, stays an alias: older specs and stored scenes use it.
  std::vector<OptionSpec> o = step_options(bullet_default_substeps, {"substeps_per_frame"});
  o.push_back(number("margin", "m", 0.0, false, kInfinity, "soft body collision margin",
                     [](const SceneDef& s) { return s.bullet.margin; }));
  o.push_back(number("sdf_voxel", "m", 0.0, true, kInfinity, "sparse SDF voxel size",
                     [](const SceneDef& s) { return s.bullet.sdf_voxel; }));
  if (path == bullet_ref::Path::classic) {
    o.push_back(integer("position_iterations", 1, 1e6,
                        "position solver passes per step (piterations)",
                        [](const SceneDef& s) { return s.bullet.position_iterations; }));
    o.push_back(number("contact_hardness", "", 0.0, false, 1.0, "kKHR and kCHR",
                       [](const SceneDef& s) { return s.bullet.contact_hardness; }));
  } else {
    o.push_back(choice(
        "deformable_mode", kDeformableModeNames,
        "explicit (symplectic Euler) or implicit with velocity projection", [](const SceneDef& s) {
          return s.bullet.deformable_mode == DeformableMode::implicit ? "implicit" : "explicit";
        }));
  }
  return o;
}

std::function<std::unique_ptr<Solver>(const PreparedRun&)> make_bullet(bullet_ref::Path path) {
  return [path](const PreparedRun& run) -> std::unique_ptr<Solver> {
    SceneDef scene = run.scene;
    BulletDef& b = scene.bullet;
    const int steps = run.options.at(kStepsOption).get<int>();
    b.substeps_per_frame = steps;
    b.dt = scene.frame_interval() / steps;
    b.margin = run.options.at("margin").get<double>();
    b.sdf_voxel = run.options.at("sdf_voxel").get<double>();
    if (path == bullet_ref::Path::classic) {
      b.position_iterations = run.options.at("position_iterations").get<int>();
      b.contact_hardness = run.options.at("contact_hardness").get<double>();
    } else {
      b.deformable_mode = choice_index(run.options.at("deformable_mode"), kDeformableModeNames) == 1
                              ? DeformableMode::implicit
                              : DeformableMode::explicit_;
    }
    return bullet_ref::make_solver(path, *run.model, scene);
  };
}

// A key of the scene's bullet section only one path reads; `shown` is its value as the

// warning shows it when the scene file sets it away from the loader's default.

template <class T>

SceneKey bullet_key(std::string key, T BulletDef::*field, std::function<std::string(T)> shown,
                    std::string note = "", std::string sets = "") {
  SceneKey k;
  k.section = "bullet";
  k.key = std::move(key);
  k.set_value = [field, shown](const SceneDef& s) -> std::optional<std::string> {
    if (s.bullet.*field == BulletDef{}.*field) return std::nullopt;
    return shown(s.bullet.*field);
  };
  k.unread_note = std::move(note);
  k.sets = std::move(sets);
  return k;
}

std::vector<SceneKey> bullet_scene_keys(bullet_ref::Path path) {
  SceneKey section;
  section.section = "bullet";
  section.readers = "the Bullet paths";
  if (path == bullet_ref::Path::deformable) {
    return {section, bullet_key<DeformableMode>("deformable_mode", &BulletDef::deformable_mode,
                                                [](DeformableMode) { return ""; })};
  }
  return {section,
          bullet_key<double>(
              "contact_hardness", &BulletDef::contact_hardness,
              [](double value) { return format_text("%g", value); },
              "its contact solver does not read kKHR or kCHR; bit for bit the "
              "same run",
              "bullet-classic's contacts"),
          bullet_key<int>(
              "position_iterations", &BulletDef::position_iterations,
              [](int value) { return std::to_string(value); }, "classic's piterations")};
}

// Both Bullet paths are first order (a semi-implicit Euler velocity update) and cost about

// the same; their memory is measured as mycloth's is (mycloth_bytes).

SolverEntry bullet_entry(bullet_ref::Path path) {
  const bool classic = path == bullet_ref::Path::classic;
  SolverEntry e;
  e.name = classic ? "bullet-classic" : "bullet-deformable";
  e.description =
      classic ? "Bullet 3.24 btSoftBody in a btSoftRigidDynamicsWorld (position-based links, kLST)"
              : "Bullet 3.24 btDeformableMultiBodyDynamicsWorld with btDeformableMassSpringForce "
                "(N/m)";
  e.role = SolverRole::reference;
  e.options = bullet_options(path);
  e.steps_option = kStepsOption;
  e.make = make_bullet(path);
  e.expected_order = [](const OptionValues&) { return 1; };
  e.cost_hint = [](const OptionValues&) { return 700.0; };
  e.bytes_per_vertex = [classic](const OptionValues&) -> std::uint64_t {
    return classic ? 3000 : 3400;
  };
  e.default_run = true;
  e.sweep_families =
      classic ? std::vector<std::string>{"position_iterations=4", "position_iterations=16"}
              : std::vector<std::string>{""};
  e.sweep_ladder = {5, 10, 20, 40};
  e.stability_runs = {""};
  e.scene_keys = bullet_scene_keys(path);
  if (classic) {
    e.comparison_note =
        "bullet-classic is position-based: its links are PBD distance constraints with a "
        "unitless stiffness kLST per pass, mapped from ks through the step and the iterations "
        "and calibrated so that a hanging cloth sags as mycloth's springs do (the factor is in "
        "its settings, klst_calibration; docs/bullet-mapping.md). Only the static sag is fitted: "
        "its dynamics, and how its stiffness changes with the step, remain PBD's";
  }
  return e;
}

}  // namespace

std::vector<SolverEntry> builtin_solvers() {
  return {mycloth_entry(), bullet_entry(bullet_ref::Path::classic),
          bullet_entry(bullet_ref::Path::deformable)};
}

}  // namespace clothcmp
