#pragma once
// The solver registry: one row per solver, with its options (types, defaults, ranges,
// units) and its factory. Every command turns RunSpecs into PreparedRuns here, so a
// solver, an option or a run variant is added in one place.
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "core/solver.h"

namespace clothcmp {

enum class OptionType { boolean, integer, number, choice };

struct OptionSpec {
  std::string name;
  OptionType type = OptionType::number;
  std::string unit;  // "" when unitless
  std::string description;
  double min = 0.0;  // integer and number options: the allowed range
  double max = 0.0;
  bool min_open = false;                                      // min itself not allowed
  std::vector<std::string_view> choices;                      // choice options
  std::function<nlohmann::json(const SceneDef&)> default_of;  // from the scene
  // The option has an effect only when another option has this value ({"integrator",
  // "implicit_euler"}); giving it otherwise is bad input. Empty: always.
  std::string applies_with_option;
  std::string applies_with_value;
};

// Every option of one solver, resolved: the given value or the scene's default.
using OptionValues = std::map<std::string, nlohmann::json>;

struct PreparedRun;

struct SolverEntry {
  std::string name;
  std::string description;
  std::vector<OptionSpec> options;
  // The option counting steps per output frame; with "dt" it is resolved once in
  // prepare_run, so both hold the run's step.
  std::string steps_option;
  // Builds the solver for a prepared run (its model must outlive the solver). Throws
  // BadInput when the combination of options cannot be run.
  std::function<std::unique_ptr<Solver>(const PreparedRun&)> make;
  // The order in the step at which a run's positions converge on a smooth motion (no
  // contact, no cap): what step refinement expects to observe (compare/refinement.h).
  std::function<int(const OptionValues&)> expected_order;
  // Rough cost in ns per vertex per step on one core, to hand the dearest runs out first
  // when runs share threads. Scheduling only: no result depends on it.
  std::function<double(const OptionValues&)> cost_hint;
};

const std::vector<SolverEntry>& solver_registry();
// The names in registry order: "mycloth", "bullet-classic", "bullet-deformable".
std::vector<std::string_view> solver_names();
// The runs of a comparison or baseline whose scene and command name none: every solver
// once, in registry order, with its defaults; `origin` is where a message would say they
// came from.
std::vector<RunSpec> default_runs(const std::string& origin);

// A RunSpec checked against the registry: label given or automatic, the scene with the
// spec's overrides applied, its own model, and every option's value.
struct PreparedRun {
  RunSpec spec;  // label filled in
  const SolverEntry* entry = nullptr;
  SceneDef scene;
  std::shared_ptr<const Model> model;
  OptionValues options;
  std::vector<std::string> given;  // options the spec set, in its order

  const std::string& label() const { return spec.label; }
  // The resolved options as JSON, for summaries.
  nlohmann::json options_json() const;
};

// Throws BadInput: an unknown solver or option (naming the closest known name and the
// allowed values), a bad value, a scene override the loader rejects.
PreparedRun prepare_run(const RunSpec& spec, const SceneDef& scene);
// Several at once; labels must be unique.
std::vector<PreparedRun> prepare_runs(const std::vector<RunSpec>& specs, const SceneDef& scene);

// Parses the command-line form of a comma-separated list already split by the caller.
std::vector<RunSpec> parse_run_specs(const std::vector<std::string>& texts,
                                     const std::string& origin);

std::unique_ptr<Solver> make_solver(const PreparedRun& run);

// The spec of `run` with its step divided by `factor` and laws that mean the same at every
// step (mycloth's per_second damping and friction, with the rate equal to the run's own
// at its own step), labelled "<label>-x<factor>", for step refinement.
RunSpec refined_spec(const PreparedRun& run, int factor);

// A run's expected convergence order and its rough cost of one simulated step of the
// whole cloth, in ns (SolverEntry::expected_order, cost_hint).
int expected_order(const PreparedRun& run);
double step_cost_hint(const PreparedRun& run);

// The scene with a spec's overrides (its JSON merge patch) applied and validated again;
// the scene itself when there are none. Throws BadInput naming `label`.
SceneDef scene_with_overrides(const SceneDef& scene, const RunSpec& spec, const std::string& label);

// `clothcmp solvers`: every solver and its options with defaults (for `scene`), ranges
// and units, as text.
std::string describe_solvers(const SceneDef& scene);

}  // namespace clothcmp
