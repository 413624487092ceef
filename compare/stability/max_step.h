#pragma once
// Max stable step: for each run (a solver or integrator, a RunSpec) the largest
// step at which a scene runs to its end without a failure rule firing, found by bisection on
// the step, beside the explicit bound dt < 2 / omega_max of core/step_bound.h (the linear spring
// system's: contact, the cap or large strain can set a lower limit); the same over a
// ladder of ks; and the largest stable ks at a fixed step. A run is unstable when simulate()
// (compare/run/run.h) reports a failure: non-finite, energy growth, strain, escape, penetration.
// Bisection against an explicit failure rule is what Trixi.jl does; MOOSE
// starts from an estimate of the critical step, as the brackets here start from the bound.
// Stability is assumed monotone in the searched value: the bisection finds one edge.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "compare/run/solvers.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "core/solver.h"

namespace clothcmp {

// The result of a bisection on a value (a step in s; a ks in N/m) below which runs are
// stable and above which they are not.
struct StepBisection {
  double stable_dt = 0.0;  // the largest value found stable; 0 when none was
  double unstable_dt = std::numeric_limits<double>::infinity();  // smallest found unstable
  int evaluations = 0;                                           // calls of the predicate
  bool bracketed = false;  // a stable value and a larger unstable one were both found
};

// Generic geometric bisection: `stable(dt)` is evaluated first at dt_unstable (capped at
// `largest`), then, when that is unstable, at dt_stable. A bracket that does not hold is
// expanded by factors of 2 (upward while dt_unstable proves stable, never above `largest`;
// downward while dt_stable proves unstable), at most `max_expansions` times; then the bracket is
// halved in log dt (the geometric mean) until unstable_dt / stable_dt <= 1 + relative_tolerance. At
// most `max_evaluations` calls in all. Not bracketed: stable_dt and unstable_dt hold what was
// found. Throws std::invalid_argument unless 0 < dt_stable < dt_unstable.
StepBisection find_max_stable_step(const std::function<bool(double dt)>& stable, double dt_stable,
                                   double dt_unstable, double relative_tolerance,
                                   int max_evaluations, int max_expansions = 8,
                                   double largest = std::numeric_limits<double>::infinity());

// Steps per output frame for a step of dt: ceil(frame_interval / dt), at least 1 (a step that
// divides the interval to within 1e-9 counts as dividing it).
int steps_per_frame_for(double frame_interval, double dt);

// The scene with every solver's step exactly dt: n = steps_per_frame_for(frame interval, dt)
// steps per frame and frames_per_second = 1 / (n dt) (unchanged when dt already divides the
// frame interval), the duration kept; simulation.dt and the bullet section's dt and
// substeps_per_frame removed; with `ks`, cloth.ks = ks. A scene read from text is patched as
// text (so a run's own scene overrides still apply on top) and validated again.
// Per-step laws stay per step at dt: CS184's percent damping (its model), Bullet's mapping of
// it, and the reference step of mycloth's per_second friction. Throws BadInput.
SceneDef scene_at_step(const SceneDef& scene, double dt, std::optional<double> ks = std::nullopt);

// `run` (prepared on the original scene) with its step options (its solver's steps option
// and dt) replaced by `steps_per_frame`. A per_second damping rate the spec left to its
// default is pinned to the run's own, so the drag per second does not change with the step.
RunSpec spec_at_step(const PreparedRun& run, int steps_per_frame);

// Refuses (BadInput naming the spec) scene overrides the study itself sets: the step
// (/simulation/frames_per_second, steps_per_frame, dt; /bullet/dt, substeps_per_frame) and,
// when `sets_ks`, /cloth/ks.
void check_study_spec(const RunSpec& spec, bool sets_ks);

// One run of `spec` on the scene at step dt (and ks), through simulate() and its rules.
// Throws BadInput (check_study_spec, prepare_run, scene_at_step).
struct StepTrial {
  bool stable = false;
  double dt = 0.0;         // s, the run's step
  std::int64_t steps = 0;  // taken
  Failure failure;         // failed = unstable
};
StepTrial run_at_step(const SceneDef& scene, const RunSpec& spec, double dt,
                      std::optional<double> ks = std::nullopt);

// How hard each bisection works.
struct MaxStepSearch {
  double relative_tolerance = 0.01;  // stop when unstable / stable <= 1 + this
  int max_evaluations = 24;          // runs per bisection, at most
  int max_expansions = 8;            // doublings or halvings of a bracket that does not hold
};

// The largest stable step of one run at one ks.
struct MaxStepPoint {
  std::size_t run = 0;   // index into MaxStepStudy::runs
  double ks = 0.0;       // N/m
  double bound = 0.0;    // s, explicit_step_bound of the run's model at ks (+inf: no springs)
  StepBisection search;  // on the step, s
  Failure failure;       // of the run at search.unstable_dt (failed = false when none failed)
};

// The largest stable ks of one run at a fixed step.
struct MaxKsPoint {
  std::size_t run = 0;
  double dt = 0.0;         // s
  double bound_ks = 0.0;   // N/m, the ks at which explicit_step_bound is dt (+inf: no springs)
  double stable_ks = 0.0;  // N/m, the largest found stable (0: none)
  double unstable_ks = std::numeric_limits<double>::infinity();  // smallest found unstable
  int evaluations = 0;
  bool bracketed = false;
  Failure failure;  // of the run at unstable_ks
};

// Bisection on the step of `spec` on `scene` (at `ks` when given, else the scene's), starting
// from [bound / 2, 2 bound] (the scene's step and twice it without springs), the step at most
// the scene's duration. `run` is stored in the point. Throws BadInput.
MaxStepPoint max_stable_step(const SceneDef& scene, const RunSpec& spec,
                             const MaxStepSearch& search, std::optional<double> ks = std::nullopt,
                             std::size_t run = 0);
// Bisection on ks at step dt, starting from [k / 2, 2 k] with k the bound_ks.
MaxKsPoint max_stable_ks(const SceneDef& scene, const RunSpec& spec, double dt,
                         const MaxStepSearch& search, std::size_t run = 0);

struct MaxStepSettings {
  std::vector<RunSpec> runs;       // one curve each (labels unique)
  std::vector<double> ks;          // N/m, the ladder; empty: the scene's ks alone
  bool ks_search = true;           // also the largest stable ks of each run at fixed_dt
  std::optional<double> fixed_dt;  // s, the step of the ks search; none: the scene's step
  MaxStepSearch search;
  int threads = 1;  // bisections run in parallel, one per thread; results do not depend on it
};

struct MaxStepRun {
  std::string label;
  std::string solver;
  std::string spec;  // command-line form
};

struct MaxStepStudy {
  std::string scene_name;
  MaxStepSearch search;
  std::vector<MaxStepRun> runs;
  std::vector<MaxStepPoint> steps;    // by run, then by ks in the settings' order
  std::vector<MaxKsPoint> stiffness;  // one per run with ks_search, else empty
};

// The whole study: every run at every ks of the ladder, and each run's ks search. Throws
// BadInput before anything runs for a bad spec (check_study_spec, prepare_runs).
MaxStepStudy max_step_study(const SceneDef& scene, const std::string& scene_name,
                            const MaxStepSettings& settings);

// What set a bisection's limit, in words: the rule broken at the smallest unstable value and
// where that value lies against the explicit bound of the linear spring system (a step row: the
// step against 2 / omega_max; a ks row: the ks against bound_ks). Below the bound the rule's
// cause is named ("strain rule below the linear spring bound (0.296 x): large strain sets the
// limit, not the springs' linear stability"): the bound is no promise of a stable step. ""
// when nothing failed.
std::string step_limit(const MaxStepPoint& point);
std::string ks_limit(const MaxKsPoint& point);

// One row per bisection: search ("step" or "ks"), label, solver, spec, ks (N/m; step rows),
// dt (s; ks rows), bound (2 / omega_max in s for a step row; the ks whose bound is dt for a ks
// row), stable, unstable (largest stable, smallest unstable, in the searched unit),
// stable_over_bound, evaluations, bracketed, then the rule and the reason (with its time) of
// the failure at `unstable`, and the limit (step_limit, ks_limit). Empty field: not known or
// infinite.
std::string max_step_csv(const MaxStepStudy& study);
nlohmann::json max_step_json(const MaxStepStudy& study);

}  // namespace clothcmp
