#pragma once
// The solver registry: one entry per solver, holding every fact the commands need about
// it: its options (types, defaults, ranges, units), its factory, its role, its cost and
// memory, the runs it joins by default in each command and the parts of the scene it
// reads. Every command turns RunSpecs into PreparedRuns here, so a solver is added in one
// place: its entry (docs/extending.md).
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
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
  // Older names a spec may still use for it (Bullet's substeps_per_frame); a run reads
  // and records the option under `name`.
  std::vector<std::string> aliases;
};

// Every option of one solver, resolved: the given value or the scene's default.
using OptionValues = std::map<std::string, nlohmann::json>;

// The step option's one name on every solver (Bullet's older "substeps_per_frame" is an
// alias of it).
inline constexpr const char* kStepsOption = "steps_per_frame";

// The options every solver has to set its step: kStepsOption (steps per output frame, by
// default `default_steps` of the scene, also read under `aliases`) or "dt" dividing the
// frame interval; prepare_run resolves them once, so both hold the run's step.
std::vector<OptionSpec> step_options(std::function<int(const SceneDef&)> default_steps,
                                     std::vector<std::string> aliases = {});

// Ours: the solver whose accuracy is in question. A reference: what it is measured
// against (the sweep's verdict compares the fastest of each kind).
enum class SolverRole { ours, reference };

// A part of the scene that only some solvers read: a whole section (key "", "mycloth") or
// one key of a section ("bullet", "contact_hardness"). Every solver reads the shared
// sections (cloth, simulation, colliders). A solver that reads a section reads each of its
// keys that no solver claims; a claimed key only its claimers read.
struct SceneKey {
  std::string section;
  std::string key;
  // What messages call the section's solvers when several read it ("the Bullet paths").
  std::string readers;
  // A claimed key set away from its default in the scene file is warned about in a
  // comparison of a solver that reads the section but not the key. The value as the
  // warning shows it ("" shows none), nullopt at the default; none: never warned (give
  // it on one claimer of a key only).
  std::function<std::optional<std::string>(const SceneDef&)> set_value;
  std::string unread_note;  // the warning's reason, in parentheses; "" for none
  std::string sets;         // what the warning says it sets; "": the solvers reading it
};

struct PreparedRun;

struct SolverEntry {
  std::string name;
  std::string description;
  SolverRole role = SolverRole::ours;
  std::vector<OptionSpec> options;
  // The option counting steps per output frame (step_options).
  std::string steps_option;
  // Builds the solver for a prepared run (its model must outlive the solver). Throws
  // BadInput when the combination of options cannot be run.
  std::function<std::unique_ptr<Solver>(const PreparedRun&)> make;
  // The order in the step at which a run's positions converge on a smooth motion (no
  // contact, no cap): what step refinement expects to observe (compare/verdict/refinement.h).
  std::function<int(const OptionValues&)> expected_order;
  // Whether refining the step of a run keeps its plane contacts' physics (friction per
  // second of contact, and a point resting on a plane in contact on every step), so that
  // its refinement on a plane scene measures step error only; nullptr: not known.
  std::function<bool(const PreparedRun&)> step_consistent_planes;
  // Rough cost in ns per vertex per step on one core, to hand the dearest runs out first
  // when runs share threads. Scheduling only: no result depends on it.
  std::function<double(const OptionValues&)> cost_hint;
  // Peak resident bytes per vertex of a run while it steps, its model included: what a
  // command's memory estimate counts (compare/run/resources.h). It sees the options as
  // known before the run is prepared: the scene's defaults, over them each given value of
  // the option's JSON type (its range unchecked).
  std::function<std::uint64_t(const OptionValues&)> bytes_per_vertex;
  // compare and regress run it, once with its defaults, when they are given no runs.
  bool default_run = false;
  // Runs it joins in sweep and stability when they are given none, each written as the
  // options after "NAME:" ("" for its defaults); empty: none.
  std::vector<std::string> sweep_families;
  std::vector<std::string> stability_runs;
  std::vector<int> sweep_ladder;     // steps per frame of its sweep families that give none
  std::vector<SceneKey> scene_keys;  // the solver-specific parts of the scene it reads
  // What a reader of a comparison running it must know (compare/comparison/warnings.h);
  // "" for nothing.
  std::string comparison_note;
};

// Every entry in registry order: mycloth, bullet-classic, bullet-deformable, then those
// registered. Entries never move, so a PreparedRun may point at one.
const std::deque<SolverEntry>& solver_registry();
// Adds a solver after those there (tests, plugins). Not thread-safe: register before any
// run is prepared. Throws BadInput for an empty or taken name, a missing make,
// expected_order, cost_hint or bytes_per_vertex, or no steps_option and "dt" among its
// options.
void register_solver(SolverEntry entry);
// The entry named `name`; nullptr when there is none.
const SolverEntry* find_solver(std::string_view name);
// The names in registry order.
std::vector<std::string_view> solver_names();
// The runs of a comparison or baseline whose scene and command name none: every entry
// with default_run, once, in registry order, with its defaults; `origin` is where a
// message would say they came from.
std::vector<RunSpec> default_runs(const std::string& origin);
// The entries' sweep_families and stability_runs as run texts ("NAME" or "NAME:OPTIONS"),
// in registry order.
std::vector<std::string> registry_sweep_families();
std::vector<std::string> registry_stability_runs();
// The entry named `name` (its sweep_ladder, role...). Throws BadInput for an unknown
// name: "ORIGIN: unknown solver ...", naming the closest and every registered name.
const SolverEntry& solver_entry(std::string_view name, const std::string& origin);
// The option of `entry` named `name`, or having it as an alias; nullptr when it has none.
const OptionSpec* find_option(const SolverEntry& entry, std::string_view name);
// Whether `key` names `entry`'s steps_option (by its name or an alias).
bool is_steps_option(const SolverEntry& entry, std::string_view key);

// Whether `entry` reads that part of the scene (SceneKey), and the solvers that read it as
// messages name them: one name, else the section's readers phrase ("the Bullet paths").
bool reads_scene_key(const SolverEntry& entry, const std::string& section, const std::string& key);
std::string scene_key_readers(const std::string& section, const std::string& key);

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
// at its own step, and its resting plane contacts), labelled "<label>-x<factor>", for
// step refinement.
RunSpec refined_spec(const PreparedRun& run, int factor);

// SolverEntry::step_consistent_planes of the run's solver: true when refining its step
// changes no plane contact physics (mycloth with per_second friction and resting plane
// contacts, as its refined runs have), false for CS184's own rule (per_step friction,
// crossing), nullopt when the solver does not say (the Bullet paths).
std::optional<bool> step_consistent_plane_contact(const PreparedRun& run);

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
