#include "compare/sweep/grid.h"

#include <memory>
#include <set>
#include <string_view>

#include "compare/run/run.h"
#include "compare/verdict/matched.h"
#include "core/text.h"

namespace clothcmp {

// The solvers' facts (role, default families and ladders, the damping and friction laws
// they take) come from the registry (compare/run/solvers.h); the matched model's counterpart
// of bullet-deformable is add_matched_families'.

std::vector<std::string> default_sweep_families() { return registry_sweep_families(); }

std::vector<int> default_ladder(const std::string& solver) {
  return solver_entry(solver, "sweep").sweep_ladder;
}

int SweepGrid::find(int family, int steps) const {
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].family == family && runs[i].steps == steps) return static_cast<int>(i);
  }
  return -1;
}

int SweepGrid::reference_run(int family) const {
  const int owner = families[family].twin >= 0 ? families[family].twin : family;
  return find(owner, families[owner].reference_steps);
}

bool SweepGrid::is_reference_run(std::size_t run) const {
  return static_cast<int>(run) == reference_run(runs[run].family);
}

std::pair<int, int> SweepGrid::twin_runs(int bullet_family) const {
  const SweepFamily& b = families[bullet_family];
  if (b.twin < 0) return {-1, -1};
  return {find(bullet_family, b.reference_steps), find(b.twin, b.reference_steps)};
}

bool SweepGrid::keeps_frames(std::size_t run) const {
  if (is_reference_run(run)) return true;
  const SweepFamily& family = families[runs[run].family];
  const int bullet = family.twin_of >= 0 ? family.twin_of : runs[run].family;
  const auto [own, twin] = twin_runs(bullet);
  return static_cast<int>(run) == own || static_cast<int>(run) == twin;
}

namespace {

const SolverEntry& entry_of(const RunSpec& spec) {
  for (const SolverEntry& entry : solver_registry()) {
    if (entry.name == spec.solver) return entry;
  }
  std::vector<std::string_view> names = solver_names();
  throw BadInput(spec.origin + ": unknown solver \"" + spec.solver + "\"; expected " + join(names));
}

// A label's characters: A-Z a-z 0-9 . _ - + =; anything else becomes '_'.
std::string label_text(const std::string& text) {
  std::string out;
  for (char c : text) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-' || c == '+' || c == '=';
    out += ok ? c : '_';
  }
  return out;
}

std::string value_text(const nlohmann::json& value) {
  return value.is_string() ? value.get<std::string>() : value.dump();
}

// After each bullet-deformable family, mycloth with its model over its ladder (unless
// --no-matched); asked for with --matched, there must be one.
void add_matched_families(std::vector<RunSpec>& specs, const SweepSettings& settings) {
  std::vector<RunSpec> out;
  int count = 0;
  for (const RunSpec& given : specs) {
    out.push_back(given);
    if (given.solver != "bullet-deformable") continue;
    RunSpec matched = matched_specs(0).front();
    matched.origin = "--matched";
    matched.label = count++ == 0 ? "mycloth-matched" : "mycloth-matched-" + std::to_string(count);
    nlohmann::json ladder = nlohmann::json::array();
    for (int steps : settings.steps.empty() ? default_ladder(given.solver) : settings.steps) {
      ladder.push_back(steps);
    }
    for (const auto& [key, value] : given.options) {
      if (is_steps_option(entry_of(given), key)) {
        ladder = value;
      } else if (key == "sdf_voxel") {
        matched.options.emplace_back("contact_sdf_voxel", value);
      } else {
        throw BadInput("--matched: " + to_text(given) + ": option \"" + key +
                       "\" has no counterpart in the matched model; set it in the scene's "
                       "bullet section instead");
      }
    }
    matched.options.emplace_back("steps_per_frame", ladder);
    out.push_back(std::move(matched));
  }
  if (count == 0 && settings.matched.value_or(false))
    throw BadInput("--matched: expected a bullet-deformable family to match");
  specs = std::move(out);
}

// The family of one given spec: its name, options without the step, ladder and reference.
// Throws BadInput for an unknown solver, dt, a ladder that is not one, or per-step laws.
SweepFamily family_of(const RunSpec& given, const SweepSettings& settings) {
  const SolverEntry& entry = entry_of(given);
  SweepFamily family;
  family.steps_option = entry.steps_option;
  family.bullet = entry.role == SolverRole::reference;
  family.base = given;
  family.base.label.clear();
  family.base.options.clear();
  std::string name = given.solver;
  bool damping_given = false, friction_given = false;
  for (const auto& [key, value] : given.options) {
    const std::string where = given.origin + ": " + to_text(given);
    if (key == "dt") {
      throw BadInput(where + ": give the ladder as " + entry.steps_option +
                     "=[N,...] (steps per frame), not dt");
    }
    if (is_steps_option(entry, key)) {
      family.ladder = ladder_from_json(value, where + ": " + key);
      continue;
    }
    if (key == "damping_model" || key == "friction_model") {
      if (value != "per_second") {
        throw BadInput(where + ": option \"" + key +
                       "\": a sweep refines the step, so it needs the step-independent law "
                       "per_second, got " +
                       value.dump());
      }
      (key == "damping_model" ? damping_given : friction_given) = true;
    }
    family.base.options.emplace_back(key, value);
    if (key == "damping_model" || key == "friction_model") continue;
    name += "-" + (key == "integrator" ? value_text(value) : key + "=" + value_text(value));
  }
  // A solver with a choice of laws runs the step-independent ones.
  if (!damping_given && find_option(entry, "damping_model") != nullptr) {
    family.base.options.emplace_back("damping_model", "per_second");
  }
  if (!friction_given && find_option(entry, "friction_model") != nullptr) {
    family.base.options.emplace_back("friction_model", "per_second");
  }
  if (!given.scene_patch.empty())
    name += "-" + automatic_label(given).substr(given.solver.size() + 1);
  family.name =
      given.label.empty() || given.label == automatic_label(given) ? label_text(name) : given.label;
  if (family.ladder.empty()) {
    family.ladder = settings.steps.empty() ? default_ladder(given.solver) : settings.steps;
  }
  family.reference_steps = settings.reference_factor * family.ladder.back();
  family.check_steps = family.reference_steps % 2 == 0 ? family.reference_steps / 2 : 0;
  return family;
}

// The runs of family `f` (its ladder, check and reference), each step once. Throws BadInput
// for a label that cannot name a run.
void add_family_runs(SweepGrid& grid, int f, const std::string& origin) {
  const SweepFamily& family = grid.families[f];
  const auto add = [&](int steps, SweepRole role) {
    if (grid.find(f, steps) >= 0) return;
    SweepRun run;
    run.family = f;
    run.steps = steps;
    run.role = role;
    run.spec = family.base;
    run.spec.options.emplace_back(family.steps_option, steps);
    run.spec.label = family.name + "-s" + std::to_string(steps);
    if (!valid_label(run.spec.label)) {
      throw BadInput(origin + ": " + run.spec.label +
                     ": not usable as a run's name (1 to 120 of A-Z a-z 0-9 . _ - + =)");
    }
    grid.runs.push_back(std::move(run));
  };
  for (int steps : family.ladder) add(steps, SweepRole::ladder);
  if (family.check_steps > 0) add(family.check_steps, SweepRole::check);
  if (family.twin_of >= 0) add(grid.families[family.twin_of].reference_steps, SweepRole::twin);
  add(family.reference_steps, family.twin >= 0 ? SweepRole::twin : SweepRole::reference);
}

// Pairs each bullet-deformable family with the matched family after it (--matched): the
// twin's reference goes reference_factor times finer than the Bullet family's, whose own
// check run it replaces.
void pair_twins(std::vector<SweepFamily>& families, int reference_factor) {
  for (std::size_t f = 0; f + 1 < families.size(); ++f) {
    SweepFamily& bullet = families[f];
    SweepFamily& twin = families[f + 1];
    if (bullet.base.solver != "bullet-deformable" || twin.base.origin != "--matched") continue;
    bullet.twin = static_cast<int>(f + 1);
    bullet.check_steps = 0;
    twin.twin_of = static_cast<int>(f);
    twin.reference_steps = reference_factor * bullet.reference_steps;
    twin.check_steps = twin.reference_steps / 2;
  }
}

}  // namespace

SweepGrid make_grid(const SceneDef& scene, const SweepSettings& settings) {
  if (settings.reference_factor < 2) throw BadInput("--reference-factor: expected at least 2");
  if (settings.repeats < 1) throw BadInput("--repeats: expected at least 1");
  std::vector<RunSpec> specs = settings.families;
  if (specs.empty()) {
    for (const std::string& text : default_sweep_families()) {
      specs.push_back(parse_run_spec(text, "default sweep"));
    }
  }
  if (settings.matched.value_or(true)) add_matched_families(specs, settings);
  SweepGrid grid;
  std::set<std::string> names;
  for (const RunSpec& given : specs) {
    SweepFamily family = family_of(given, settings);
    if (!names.insert(family.name).second) {
      throw BadInput(given.origin + ": the family " + family.name + " is asked for twice");
    }
    grid.families.push_back(std::move(family));
  }
  pair_twins(grid.families, settings.reference_factor);
  for (std::size_t f = 0; f < grid.families.size(); ++f)
    add_family_runs(grid, static_cast<int>(f), specs[f].origin);
  std::vector<RunSpec> all;
  for (const SweepRun& run : grid.runs) all.push_back(run.spec);
  grid.prepared = prepare_runs(all, scene);
  check_comparable(grid.prepared);
  for (const SweepRun& run : grid.runs) {
    if (run.steps == grid.families[run.family].reference_steps) {  // its own finest
      grid.families[run.family].expected_order =
          expected_order(grid.prepared[&run - &grid.runs[0]]);
    }
  }
  for (const PreparedRun& run : grid.prepared) {
    const std::unique_ptr<Solver> solver = make_solver(run);
    steps_per_output_frame(run.scene, *run.model, *solver);
  }
  return grid;
}

}  // namespace clothcmp
