#include "compare/stability/max_step.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <memory>
#include <stdexcept>
#include <string_view>
#include <thread>

#include "compare/figures/figures.h"
#include "compare/run/parallel.h"
#include "compare/run/run.h"
#include "core/run_files.h"
#include "core/step_bound.h"
#include "core/text.h"
#include "core/timing.h"

namespace clothcmp {
namespace {

using nlohmann::json;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// What the study changes in a scene: the step (steps per frame and frames per second) and ks.
struct SceneChange {
  std::optional<int> steps_per_frame;
  std::optional<double> frames_per_second;
  std::optional<double> ks;  // N/m
};

SceneDef changed_scene(const SceneDef& scene, const SceneChange& change) {
  if (scene.text.empty()) {
    // A scene built in code: its fields are the whole scene.
    SceneDef changed = scene;
    if (change.steps_per_frame) {
      changed.simulation.frames_per_second = *change.frames_per_second;
      changed.simulation.steps_per_frame = *change.steps_per_frame;
      changed.simulation.dt.reset();
      changed.bullet.dt.reset();
      changed.bullet.substeps_per_frame.reset();
    }
    if (change.ks) changed.cloth.ks = *change.ks;
    return changed;
  }
  json document = json::parse(scene.text, nullptr, false);
  if (document.is_discarded() || !document.is_object()) {
    throw BadInput(scene.source + ": cannot change the step or ks of the scene");
  }
  json patch = json::object();
  if (change.steps_per_frame) {
    patch["simulation"] = {{"frames_per_second", *change.frames_per_second},
                           {"steps_per_frame", *change.steps_per_frame},
                           {"dt", nullptr}};
    if (document.contains("bullet")) {
      patch["bullet"] = {{"dt", nullptr}, {"substeps_per_frame", nullptr}};
    }
  }
  if (change.ks) patch["cloth"] = {{"ks", *change.ks}};
  document.merge_patch(patch);
  SceneDef changed = parse_scene(document.dump(), scene.source + " (max step study)");
  changed.source = scene.source;
  return changed;
}

SceneDef scene_with_ks(const SceneDef& scene, std::optional<double> ks) {
  if (!ks) return scene;
  SceneChange change;
  change.ks = ks;
  return changed_scene(scene, change);
}

bool given(const PreparedRun& run, const std::string& name) {
  return std::find(run.given.begin(), run.given.end(), name) != run.given.end();
}

// A run at step dt on the scene at ks, from `base`: the spec prepared on the scene at ks.
StepTrial trial(const SceneDef& scene, const PreparedRun& base, double dt,
                std::optional<double> ks) {
  const int steps = steps_per_frame_for(scene.frame_interval(), dt);
  const PreparedRun run = prepare_run(spec_at_step(base, steps), scene_at_step(scene, dt, ks));
  const std::unique_ptr<Solver> solver = make_solver(run);
  SimulateOptions options;
  options.label = run.label();
  const RunRecord record = simulate(run.scene, *run.model, *solver, options);
  StepTrial result;
  result.stable = !record.failure.failed;
  result.dt = solver->dt();
  result.steps = record.steps;
  result.failure = record.failure;
  return result;
}

std::string failure_text(const Failure& failure) {
  if (!failure.failed) return "";
  return failure.reason + " at t = " + format_double(failure.time) + " s";
}

// The predicate of a bisection, remembering why each unstable value failed.
struct FailureMemo {
  std::map<double, Failure> failures;
  Failure at(double value) const {
    const auto found = failures.find(value);
    return found == failures.end() ? Failure{} : found->second;
  }
};

// What breaks a rule below the bound, where the linear springs alone are stable.
const char* rule_cause(const std::string& rule) {
  if (rule == "strain") return "large strain";
  if (rule == "penetration" || rule == "tunnelling") return "contact";
  if (rule == "solver") return "the solver";
  return "contact, the cap or large strain";
}

// `unstable` the smallest failing value, `bound` the bound in the same unit: the linear springs
// are stable below it (a smaller step, a softer ks).
std::string limit_text(const Failure& failure, double unstable, double bound) {
  if (!failure.failed || !std::isfinite(unstable)) return "";
  const std::string rule = failure.rule.empty() ? "a" : failure.rule;
  if (!(std::isfinite(bound) && bound > 0.0)) return rule + " rule (no spring bound)";
  const double ratio = unstable / bound;
  const std::string where =
      format_text(" %s the linear spring bound (%.3g x)", ratio < 1.0 ? "below" : "above", ratio);
  if (!(ratio < 1.0)) return rule + " rule" + where;
  return rule + " rule" + where + ": " + rule_cause(failure.rule) +
         " sets the limit, not the springs' linear stability";
}

json json_number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }
// found / bound, NaN when the bound is not a finite positive number.
double over(double found, double bound) {
  return std::isfinite(bound) && bound > 0.0 ? found / bound
                                             : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

StepBisection find_max_stable_step(const std::function<bool(double dt)>& stable, double dt_stable,
                                   double dt_unstable, double relative_tolerance,
                                   int max_evaluations, int max_expansions, double largest) {
  if (!(dt_stable > 0.0 && dt_unstable > dt_stable)) {
    throw std::invalid_argument("find_max_stable_step: expected 0 < dt_stable < dt_unstable");
  }
  StepBisection result;
  const auto evaluate = [&](double dt) {
    ++result.evaluations;
    const bool ok = stable(dt);
    if (ok) {
      result.stable_dt = std::max(result.stable_dt, dt);
    } else {
      result.unstable_dt = std::min(result.unstable_dt, dt);
    }
    return ok;
  };
  const auto budget = [&] { return result.evaluations < max_evaluations; };

  if (dt_unstable > largest) {
    dt_unstable = largest;
    if (dt_stable >= dt_unstable) dt_stable = dt_unstable / 2.0;
  }
  if (!budget()) return result;
  if (evaluate(dt_unstable)) {
    // The edge is higher: double until a step fails (or the cap or the budget is reached).
    for (int e = 0; e < max_expansions && budget(); ++e) {
      const double next = std::min(2.0 * result.stable_dt, largest);
      if (next <= result.stable_dt || !evaluate(next)) break;
    }
  } else if (budget() && !evaluate(dt_stable)) {
    for (int e = 0; e < max_expansions && budget(); ++e) {
      if (evaluate(result.unstable_dt / 2.0)) break;
    }
  }
  result.bracketed = result.stable_dt > 0.0 && std::isfinite(result.unstable_dt);
  if (!result.bracketed) return result;
  while (result.unstable_dt > result.stable_dt * (1.0 + relative_tolerance) && budget()) {
    evaluate(std::sqrt(result.stable_dt * result.unstable_dt));
  }
  return result;
}

int steps_per_frame_for(double frame_interval, double dt) {
  const double ratio = frame_interval / dt;
  return std::max(1, static_cast<int>(std::ceil(ratio * (1.0 - kStepDivideTolerance))));
}

SceneDef scene_at_step(const SceneDef& scene, double dt, std::optional<double> ks) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw BadInput(scene.source + ": expected a step > 0, got " + format_double(dt) + " s");
  }
  SceneChange change;
  change.ks = ks;
  change.steps_per_frame = steps_per_frame_for(scene.frame_interval(), dt);
  change.frames_per_second =
      steps_in_interval(scene.frame_interval(), dt) == *change.steps_per_frame
          ? scene.simulation.frames_per_second
          : 1.0 / (*change.steps_per_frame * dt);
  return changed_scene(scene, change);
}

RunSpec spec_at_step(const PreparedRun& run, int steps_per_frame) {
  RunSpec spec = run.spec;
  const std::string& steps_name = run.entry->steps_option;
  std::erase_if(spec.options, [&](const auto& option) {
    return option.first == steps_name || option.first == "dt";
  });
  spec.options.emplace_back(steps_name, steps_per_frame);
  const auto law = run.options.find("damping_model");
  if (law != run.options.end() && law->second == "per_second" && !given(run, "damping_rate")) {
    spec.options.emplace_back("damping_rate", run.options.at("damping_rate"));
  }
  spec.refine = 0;
  return spec;
}

void check_study_spec(const RunSpec& spec, bool sets_ks) {
  if (!spec.scene_patch.is_object()) return;
  struct Key {
    const char* section;
    const char* key;
  };
  static constexpr Key kStepKeys[] = {{"simulation", "frames_per_second"},
                                      {"simulation", "steps_per_frame"},
                                      {"simulation", "dt"},
                                      {"bullet", "dt"},
                                      {"bullet", "substeps_per_frame"},
                                      {"cloth", "ks"}};
  for (const Key& k : kStepKeys) {
    if (!sets_ks && std::string_view(k.key) == "ks") continue;
    const auto section = spec.scene_patch.find(k.section);
    if (section == spec.scene_patch.end() || !section->is_object() || !section->contains(k.key)) {
      continue;
    }
    const std::string label = spec.label.empty() ? automatic_label(spec) : spec.label;
    throw BadInput(spec.origin + ": " + label + ": scene override /" + k.section + "/" + k.key +
                   " is set by the max step study itself; leave it out");
  }
}

StepTrial run_at_step(const SceneDef& scene, const RunSpec& spec, double dt,
                      std::optional<double> ks) {
  check_study_spec(spec, ks.has_value());
  return trial(scene, prepare_run(spec, scene_with_ks(scene, ks)), dt, ks);
}

MaxStepPoint max_stable_step(const SceneDef& scene, const RunSpec& spec,
                             const MaxStepSearch& search, std::optional<double> ks,
                             std::size_t run) {
  check_study_spec(spec, ks.has_value());
  const PreparedRun base = prepare_run(spec, scene_with_ks(scene, ks));
  MaxStepPoint point;
  point.run = run;
  point.ks = base.scene.cloth.ks;
  point.bound = explicit_step_bound(*base.model);
  const double start = std::isfinite(point.bound) ? point.bound : scene.step_dt();
  FailureMemo memo;
  const auto stable = [&](double dt) {
    const StepTrial t = trial(scene, base, dt, ks);
    if (!t.stable) memo.failures[dt] = t.failure;
    return t.stable;
  };
  point.search = find_max_stable_step(stable, start / 2.0, 2.0 * start, search.relative_tolerance,
                                      search.max_evaluations, search.max_expansions,
                                      base.scene.simulation.duration);
  point.failure = memo.at(point.search.unstable_dt);
  return point;
}

MaxKsPoint max_stable_ks(const SceneDef& scene, const RunSpec& spec, double dt,
                         const MaxStepSearch& search, std::size_t run) {
  check_study_spec(spec, true);
  const PreparedRun base = prepare_run(spec, scene);
  const double ks = base.scene.cloth.ks;
  const double bound = explicit_step_bound(*base.model);
  MaxKsPoint point;
  point.run = run;
  point.dt = dt;
  // Every spring's k is proportional to ks, so the bound scales as 1 / sqrt(ks).
  point.bound_ks = std::isfinite(bound) ? ks * (bound / dt) * (bound / dt) : kInfinity;
  const double start = std::isfinite(point.bound_ks) ? point.bound_ks : ks;
  FailureMemo memo;
  const auto stable = [&](double k) {
    const StepTrial t = trial(scene, prepare_run(spec, scene_with_ks(scene, k)), dt, k);
    if (!t.stable) memo.failures[k] = t.failure;
    return t.stable;
  };
  const StepBisection found =
      find_max_stable_step(stable, start / 2.0, 2.0 * start, search.relative_tolerance,
                           search.max_evaluations, search.max_expansions);
  point.stable_ks = found.stable_dt;
  point.unstable_ks = found.unstable_dt;
  point.evaluations = found.evaluations;
  point.bracketed = found.bracketed;
  point.failure = memo.at(found.unstable_dt);
  return point;
}

MaxStepStudy max_step_study(const SceneDef& scene, const std::string& scene_name,
                            const MaxStepSettings& settings) {
  const std::vector<PreparedRun> prepared = prepare_runs(settings.runs, scene);
  for (const PreparedRun& run : prepared) check_study_spec(run.spec, true);
  for (double ks : settings.ks) {
    if (!(ks > 0.0) || !std::isfinite(ks)) {
      throw BadInput("max step: expected every ks > 0 N/m, got " + format_double(ks));
    }
  }
  const double fixed_dt = settings.fixed_dt.value_or(scene.step_dt());
  if (!(fixed_dt > 0.0) || !std::isfinite(fixed_dt)) {
    throw BadInput("max step: expected a fixed step > 0 s, got " + format_double(fixed_dt));
  }
  const std::vector<double> ladder =
      settings.ks.empty() ? std::vector<double>{scene.cloth.ks} : settings.ks;

  MaxStepStudy study;
  study.scene_name = scene_name;
  study.search = settings.search;
  for (const PreparedRun& run : prepared) {
    study.runs.push_back({run.label(), run.spec.solver, to_text(run.spec)});
  }
  study.steps.resize(prepared.size() * ladder.size());
  if (settings.ks_search) study.stiffness.resize(prepared.size());
  // The ks searches first: each is a ladder of runs at the fixed step, the dearest tasks.
  const std::size_t ks_tasks = study.stiffness.size();
  parallel_tasks(ks_tasks + study.steps.size(), settings.threads, [&](std::size_t k) {
    if (k < ks_tasks) {
      study.stiffness[k] = max_stable_ks(scene, prepared[k].spec, fixed_dt, settings.search, k);
      return;
    }
    const std::size_t i = k - ks_tasks;
    const std::size_t run = i / ladder.size();
    study.steps[i] =
        max_stable_step(scene, prepared[run].spec, settings.search, ladder[i % ladder.size()], run);
  });
  return study;
}

std::string step_limit(const MaxStepPoint& point) {
  return limit_text(point.failure, point.search.unstable_dt, point.bound);
}

std::string ks_limit(const MaxKsPoint& point) {
  return limit_text(point.failure, point.unstable_ks, point.bound_ks);
}

std::string max_step_csv(const MaxStepStudy& study) {
  std::string csv =
      csv_row({"search", "label", "solver", "spec", "ks", "dt", "bound", "stable", "unstable",
               "stable_over_bound", "evaluations", "bracketed", "rule", "failure", "limit"});
  for (const MaxStepPoint& p : study.steps) {
    const MaxStepRun& run = study.runs[p.run];
    csv += csv_row({"step", run.label, run.solver, run.spec, csv_number(p.ks), "",
                    csv_number(p.bound), csv_number(p.search.stable_dt),
                    csv_number(p.search.unstable_dt), csv_number(over(p.search.stable_dt, p.bound)),
                    std::to_string(p.search.evaluations), p.search.bracketed ? "1" : "0",
                    p.failure.rule, failure_text(p.failure), step_limit(p)});
  }
  for (const MaxKsPoint& p : study.stiffness) {
    const MaxStepRun& run = study.runs[p.run];
    csv += csv_row({"ks", run.label, run.solver, run.spec, "", csv_number(p.dt),
                    csv_number(p.bound_ks), csv_number(p.stable_ks), csv_number(p.unstable_ks),
                    csv_number(over(p.stable_ks, p.bound_ks)), std::to_string(p.evaluations),
                    p.bracketed ? "1" : "0", p.failure.rule, failure_text(p.failure), ks_limit(p)});
  }
  return csv;
}

json max_step_json(const MaxStepStudy& study) {
  json runs = json::array();
  for (const MaxStepRun& run : study.runs) {
    runs.push_back({{"label", run.label}, {"solver", run.solver}, {"spec", run.spec}});
  }
  json steps = json::array();
  for (const MaxStepPoint& p : study.steps) {
    steps.push_back({{"label", study.runs[p.run].label},
                     {"ks", p.ks},
                     {"bound", json_number(p.bound)},
                     {"stable_dt", json_number(p.search.stable_dt)},
                     {"unstable_dt", json_number(p.search.unstable_dt)},
                     {"stable_over_bound", json_number(over(p.search.stable_dt, p.bound))},
                     {"evaluations", p.search.evaluations},
                     {"bracketed", p.search.bracketed},
                     {"failure", failure_json(p.failure)},
                     {"limit", step_limit(p)}});
  }
  json stiffness = json::array();
  for (const MaxKsPoint& p : study.stiffness) {
    stiffness.push_back({{"label", study.runs[p.run].label},
                         {"dt", p.dt},
                         {"bound_ks", json_number(p.bound_ks)},
                         {"stable_ks", json_number(p.stable_ks)},
                         {"unstable_ks", json_number(p.unstable_ks)},
                         {"stable_over_bound", json_number(over(p.stable_ks, p.bound_ks))},
                         {"evaluations", p.evaluations},
                         {"bracketed", p.bracketed},
                         {"failure", failure_json(p.failure)},
                         {"limit", ks_limit(p)}});
  }
  return {{"scene", study.scene_name},
          {"bound", kStepBoundScope},
          {"relative_tolerance", study.search.relative_tolerance},
          {"max_evaluations", study.search.max_evaluations},
          {"max_expansions", study.search.max_expansions},
          {"runs", runs},
          {"steps", steps},
          {"stiffness", stiffness}};
}

}  // namespace clothcmp
