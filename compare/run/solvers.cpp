#include "compare/run/solvers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "bullet_ref/bullet_ref.h"
#include "core/run_files.h"
#include "core/text.h"
#include "core/timing.h"
#include "mycloth/mycloth.h"

namespace clothcmp {
namespace {

using nlohmann::json;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

constexpr std::string_view kIntegratorNames[] = {"verlet", "symplectic_euler", "implicit_euler",
                                                 "xpbd"};
constexpr std::string_view kStepLawNames[] = {"per_step", "per_second"};
constexpr std::string_view kLinearSolverNames[] = {"cg", "cholesky"};
constexpr std::string_view kContactRuleNames[] = {"cs184", "bullet_deformable"};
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

// The step options every solver has: steps per frame, or dt dividing the frame interval.
void add_step_options(std::vector<OptionSpec>& options, const std::string& steps_name,
                      std::function<int(const SceneDef&)> default_steps) {
  options.push_back(integer(steps_name, 1, 1e7,
                            "steps per output frame; the step is the frame interval / this",
                            [default_steps](const SceneDef& s) { return default_steps(s); }));
  options.push_back(
      number("dt", "s", 0.0, true, kInfinity,
             "the step, instead of " + steps_name + "; must divide the frame interval",
             [default_steps](const SceneDef& s) { return s.frame_interval() / default_steps(s); }));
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
  add_step_options(o, "steps_per_frame", [](const SceneDef& s) { return s.steps_per_frame(); });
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

std::unique_ptr<Solver> make_mycloth(const PreparedRun& run) {
  const OptionValues& v = run.options;
  mycloth::Options o = mycloth::options_from(run.scene);
  o.integrator = static_cast<Integrator>(choice_index(v.at("integrator"), kIntegratorNames));
  o.steps_per_frame = v.at("steps_per_frame").get<int>();
  o.dt = run.scene.frame_interval() / o.steps_per_frame;
  o.damping_model = static_cast<StepLaw>(choice_index(v.at("damping_model"), kStepLawNames));
  o.damping_percent = v.at("damping").get<double>();
  o.damping_rate = v.at("damping_rate").get<double>();
  o.friction_model = static_cast<StepLaw>(choice_index(v.at("friction_model"), kStepLawNames));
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
  return mycloth::make_solver(*run.model, o);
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

int bullet_default_substeps(const SceneDef& s) {
  return s.bullet.substeps_per_frame ? *s.bullet.substeps_per_frame : s.steps_per_frame();
}

std::vector<OptionSpec> bullet_options(bullet_ref::Path path) {
  std::vector<OptionSpec> o;
  add_step_options(o, "substeps_per_frame", bullet_default_substeps);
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
    const int steps = run.options.at("substeps_per_frame").get<int>();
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

std::string range_text(const OptionSpec& o) {
  switch (o.type) {
    case OptionType::boolean:
      return "true or false";
    case OptionType::choice: {
      std::string text = "one of ";
      for (std::size_t i = 0; i < o.choices.size(); ++i) {
        text += (i ? ", " : "") + std::string(o.choices[i]);
      }
      return text;
    }
    case OptionType::integer:
      return "an integer in [" + std::to_string(static_cast<long long>(o.min)) + ", " +
             std::to_string(static_cast<long long>(o.max)) + "]";
    case OptionType::number: {
      const std::string high = std::isinf(o.max) ? "inf)" : format_double(o.max) + "]";
      return "a number in " + std::string(o.min_open ? "(" : "[") + format_double(o.min) + ", " +
             high;
    }
  }
  return "";
}

std::string value_text(const json& value) {
  return value.is_string() ? "\"" + value.get<std::string>() + "\"" : value.dump();
}

// The value checked against the option's type and range; throws BadInput.
json checked_value(const OptionSpec& o, const json& value, const std::string& where) {
  const auto bad = [&]() {
    throw BadInput(where + ": option \"" + o.name + "\": expected " + range_text(o) + ", got " +
                   value_text(value));
  };
  switch (o.type) {
    case OptionType::boolean:
      if (!value.is_boolean()) bad();
      return value;
    case OptionType::choice: {
      if (!value.is_string()) bad();
      const std::string& text = value.get_ref<const std::string&>();
      if (std::find(o.choices.begin(), o.choices.end(), text) == o.choices.end()) {
        const std::string best = closest_name(text, o.choices);
        throw BadInput(where + ": option \"" + o.name + "\": expected " + range_text(o) + ", got " +
                       value_text(value) +
                       (best.empty() ? "" : "; did you mean \"" + best + "\"?"));
      }
      return value;
    }
    case OptionType::integer: {
      if (!value.is_number_integer()) bad();
      const double x = value.get<double>();
      if (x < o.min || x > o.max) bad();
      return value.get<std::int64_t>();
    }
    case OptionType::number: {
      if (!value.is_number()) bad();
      const double x = value.get<double>();
      if (!std::isfinite(x) || x < o.min || (o.min_open && x == o.min) || x > o.max) bad();
      return x;
    }
  }
  return value;
}

// A run's scene override that its solver never reads is refused rather than ignored: the
// run would be the same, bit for bit, under a label that says otherwise. The scene file's
// own values are shared by every run and only warned about (compare/warnings.h).
void reject_overrides_without_effect(const RunSpec& spec, const std::string& where) {
  if (!spec.scene_patch.is_object()) return;
  struct Unread {
    std::string_view solver, section, key, reader;  // key "" = the whole section
  };
  static constexpr Unread kUnread[] = {
      {"mycloth", "bullet", "", "the Bullet paths"},
      {"bullet-classic", "mycloth", "", "mycloth"},
      {"bullet-deformable", "mycloth", "", "mycloth"},
      {"bullet-deformable", "bullet", "contact_hardness", "bullet-classic"},
      {"bullet-deformable", "bullet", "position_iterations", "bullet-classic"},
      {"bullet-classic", "bullet", "deformable_mode", "bullet-deformable"},
  };
  for (const Unread& u : kUnread) {
    if (spec.solver != u.solver) continue;
    const auto section = spec.scene_patch.find(std::string(u.section));
    if (section == spec.scene_patch.end()) continue;
    if (u.key.empty() || (section->is_object() && section->contains(std::string(u.key)))) {
      const std::string path =
          "/" + std::string(u.section) + (u.key.empty() ? "" : "/") + std::string(u.key);
      throw BadInput(where + ": scene override " + path + " has no effect on " + spec.solver +
                     " (only " + std::string(u.reader) + " read" +
                     (u.reader == "the Bullet paths" ? "" : "s") + " it)");
    }
  }
}

}  // namespace

SceneDef scene_with_overrides(const SceneDef& scene, const RunSpec& spec,
                              const std::string& label) {
  if (spec.scene_patch.empty()) return scene;
  if (!spec.scene_patch.is_object()) {
    throw BadInput(spec.origin + ": " + label + ": expected the scene overrides as an object");
  }
  if (scene.text.empty()) {
    throw BadInput(spec.origin + ": " + label + ": scene overrides need a scene read from a file");
  }
  json document = json::parse(scene.text, nullptr, false);
  if (document.is_discarded() || !document.is_object()) {
    throw BadInput(scene.source + ": cannot apply the overrides of run " + label);
  }
  document.merge_patch(spec.scene_patch);
  SceneDef patched = parse_scene(document.dump(), scene.source + " (run " + label + ")");
  patched.source = scene.source;
  return patched;
}

const std::vector<SolverEntry>& solver_registry() {
  static const std::vector<SolverEntry> registry = {
      {"mycloth", "our mass-spring solver; its verlet integrator is CS184's ClothSim exactly",
       mycloth_options(), "steps_per_frame", make_mycloth, mycloth_order, mycloth_cost},
      // Both Bullet paths are first order: a semi-implicit Euler velocity update.
      {"bullet-classic",
       "Bullet 3.24 btSoftBody in a btSoftRigidDynamicsWorld (position-based links, kLST)",
       bullet_options(bullet_ref::Path::classic), "substeps_per_frame",
       make_bullet(bullet_ref::Path::classic), [](const OptionValues&) { return 1; },
       [](const OptionValues&) { return 700.0; }},
      {"bullet-deformable",
       "Bullet 3.24 btDeformableMultiBodyDynamicsWorld with btDeformableMassSpringForce (N/m)",
       bullet_options(bullet_ref::Path::deformable), "substeps_per_frame",
       make_bullet(bullet_ref::Path::deformable), [](const OptionValues&) { return 1; },
       [](const OptionValues&) { return 700.0; }},
  };
  return registry;
}

std::vector<std::string_view> solver_names() {
  std::vector<std::string_view> names;
  for (const SolverEntry& entry : solver_registry()) names.push_back(entry.name);
  return names;
}

std::vector<RunSpec> default_runs(const std::string& origin) {
  std::vector<RunSpec> specs;
  for (const std::string_view name : solver_names()) {
    specs.push_back(parse_run_spec(std::string(name), origin));
  }
  return specs;
}

json PreparedRun::options_json() const {
  json j = json::object();
  for (const auto& [name, value] : options) j[name] = value;
  return j;
}

PreparedRun prepare_run(const RunSpec& spec, const SceneDef& scene) {
  PreparedRun run;
  run.spec = spec;
  for (const SolverEntry& entry : solver_registry()) {
    if (entry.name == spec.solver) run.entry = &entry;
  }
  const std::vector<std::string_view> names = solver_names();
  if (run.entry == nullptr) {
    const std::string best = closest_name(spec.solver, names);
    throw BadInput(spec.origin + ": unknown solver \"" + spec.solver + "\"; " +
                   (best.empty() ? "" : "did you mean \"" + best + "\"? ") + "expected one of " +
                   join(names));
  }
  if (run.spec.label.empty()) run.spec.label = automatic_label(spec);
  const std::string where = spec.origin + ": " + run.spec.label;

  std::vector<std::string_view> option_names;
  for (const OptionSpec& o : run.entry->options) option_names.push_back(o.name);
  for (const auto& [name, value] : spec.options) {
    // A copy: lambdas capture structured bindings only from Clang 16.
    const std::string& option = name;
    const auto found = std::find_if(run.entry->options.begin(), run.entry->options.end(),
                                    [&option](const OptionSpec& o) { return o.name == option; });
    if (found == run.entry->options.end()) {
      const std::string best = closest_name(name, option_names);
      throw BadInput(where + ": unknown option \"" + name + "\" of " + spec.solver + "; " +
                     (best.empty() ? "" : "did you mean \"" + best + "\"? ") + "expected one of " +
                     join(option_names));
    }
    if (std::find(run.given.begin(), run.given.end(), name) != run.given.end()) {
      throw BadInput(where + ": option \"" + name + "\" given twice");
    }
    run.options[name] = checked_value(*found, value, where);
    run.given.push_back(name);
  }
  reject_overrides_without_effect(run.spec, where);
  run.scene = scene_with_overrides(scene, spec, run.spec.label);
  for (const OptionSpec& o : run.entry->options) {
    if (!run.options.contains(o.name)) run.options[o.name] = o.default_of(run.scene);
  }
  // An option given where it does nothing (newton_iterations with verlet) would be
  // silently ignored: say so instead.
  for (const OptionSpec& o : run.entry->options) {
    if (o.applies_with_option.empty() ||
        std::find(run.given.begin(), run.given.end(), o.name) == run.given.end()) {
      continue;
    }
    const json& other = run.options.at(o.applies_with_option);
    if (other.is_string() && other.get<std::string>() == o.applies_with_value) continue;
    throw BadInput(where + ": option \"" + o.name + "\" acts only with " + o.applies_with_option +
                   "=" + o.applies_with_value + "; this run's " + o.applies_with_option + " is " +
                   (other.is_string() ? other.get<std::string>() : other.dump()));
  }
  if (!run.entry->steps_option.empty()) {
    const int steps = resolve_steps(run, run.entry->steps_option);
    run.options[run.entry->steps_option] = steps;
    run.options["dt"] = run.scene.frame_interval() / steps;
  }
  run.model = std::make_shared<const Model>(build_model(run.scene));
  return run;
}

std::vector<PreparedRun> prepare_runs(const std::vector<RunSpec>& specs, const SceneDef& scene) {
  std::vector<PreparedRun> runs;
  std::set<std::string> labels;
  std::shared_ptr<const Model> scene_model;  // one model for every run without overrides
  for (const RunSpec& spec : specs) {
    runs.push_back(prepare_run(spec, scene));
    if (spec.scene_patch.empty()) {
      if (!scene_model) scene_model = runs.back().model;
      runs.back().model = scene_model;
    }
    if (!labels.insert(runs.back().label()).second) {
      throw BadInput(spec.origin + ": two runs are labelled \"" + runs.back().label() +
                     "\"; give one a label=NAME");
    }
  }
  return runs;
}

std::vector<RunSpec> parse_run_specs(const std::vector<std::string>& texts,
                                     const std::string& origin) {
  std::vector<RunSpec> specs;
  for (const std::string& text : texts) specs.push_back(parse_run_spec(text, origin));
  return specs;
}

std::unique_ptr<Solver> make_solver(const PreparedRun& run) { return run.entry->make(run); }

RunSpec refined_spec(const PreparedRun& run, int factor) {
  RunSpec spec = run.spec;
  spec.refine = 0;
  spec.label = run.label() + "-x" + std::to_string(factor);
  const auto set = [&spec](const std::string& name, json value) {
    std::erase_if(spec.options, [&name](const auto& option) { return option.first == name; });
    spec.options.emplace_back(name, std::move(value));
  };
  const std::string& steps_name = run.entry->steps_option;
  std::erase_if(spec.options, [](const auto& option) { return option.first == "dt"; });
  set(steps_name, run.options.at(steps_name).get<std::int64_t>() * factor);
  if (run.options.contains("damping_model") &&
      run.options.at("damping_model").get<std::string>() == "per_step") {
    // The drag rate that removes the run's per-step percentage at the run's own step.
    const double dt = run.options.at("dt").get<double>();
    const double percent = run.options.at("damping").get<double>();
    set("damping_model", "per_second");
    set("damping_rate", percent >= 100.0 ? 1e9 : -std::log1p(-percent / 100.0) / dt);
  }
  if (run.options.contains("friction_model")) set("friction_model", "per_second");
  return spec;
}

int expected_order(const PreparedRun& run) { return run.entry->expected_order(run.options); }

double step_cost_hint(const PreparedRun& run) {
  return run.entry->cost_hint(run.options) * static_cast<double>(run.model->vertex_count());
}

std::string describe_solvers(const SceneDef& scene) {
  std::string text;
  for (const SolverEntry& entry : solver_registry()) {
    text += entry.name + ": " + entry.description + "\n";
    for (const OptionSpec& o : entry.options) {
      const json value = o.default_of(scene);
      std::string unit = o.unit.empty() ? "" : " " + o.unit;
      char line[512];
      std::snprintf(
          line, sizeof line, "  %-22s default %-18s %s%s\n", o.name.c_str(),
          (value.is_string()
               ? value.get<std::string>()
               : (value.is_number_float() ? format_double(value.get<double>()) : value.dump()))
              .c_str(),
          range_text(o).c_str(), unit.c_str());
      text += line;
      text += "      " + o.description + "\n";
    }
    text += "\n";
  }
  text +=
      "A run: SOLVER[:KEY=VALUE]... with label=NAME to name it and /PATH=VALUE to override a "
      "scene value, e.g.\n  mycloth:integrator=implicit_euler:steps_per_frame=3\n"
      "  bullet-deformable:substeps_per_frame=120\n  mycloth:/cloth/ks=50000:label=stiff\n";
  return text;
}

}  // namespace clothcmp
