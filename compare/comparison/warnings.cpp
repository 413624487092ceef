#include "compare/comparison/warnings.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <type_traits>

#include "compare/draw/html.h"
#include "compare/run/solvers.h"
#include "core/model.h"
#include "core/shape_figures.h"
#include "core/step_bound.h"

namespace clothcmp {
namespace {

// A field of a run's settings or counters, which may have been read back from an untrusted
// summary.json: the fallback unless it is there with the expected type.
template <class T>
T field_or(const nlohmann::json& j, const char* key, T fallback) {
  if (!j.is_object()) return fallback;
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  if constexpr (std::is_same_v<T, bool>) {
    return it->is_boolean() ? it->get<bool>() : fallback;
  } else if constexpr (std::is_same_v<T, std::string>) {
    return it->is_string() ? it->get<std::string>() : fallback;
  } else if constexpr (std::is_integral_v<T>) {
    return it->is_number_integer() ? it->get<T>() : fallback;
  } else {
    return it->is_number() ? it->get<T>() : fallback;
  }
}

bool runs_solver(const std::vector<SampledRun>& runs, const std::string& solver) {
  return std::any_of(runs.begin(), runs.end(),
                     [&solver](const SampledRun& run) { return run.record.solver == solver; });
}

void not_at_rest(const SampledRun& run, std::vector<std::string>& out) {
  const RunRecord& r = run.record;
  if (r.failure.failed || r.samples.size() < 2) return;
  std::vector<double> times, kinetic;
  for (const FrameSample& s : r.samples) {
    times.push_back(s.time);
    kinetic.push_back(s.energies.kinetic);
  }
  const RunPhases phases = run_phases(times, kinetic);
  if (!phases.rest.empty() || phases.peak_kinetic <= 0.0) return;
  out.push_back(format_text(
      "%s is not at rest at the end: kinetic energy %.3g J at t = %.3f s, "
      "%.2g %% of its peak (at rest: below %.2g %%); its last frame is not a "
      "final shape",
      r.label.c_str(), kinetic.back(), times.back(), 100.0 * kinetic.back() / phases.peak_kinetic,
      100.0 * PhaseOptions{}.rest_fraction));
}

void deformation_cap(const SampledRun& run, std::vector<std::string>& out) {
  const RunRecord& r = run.record;
  if (!field_or(r.settings, "deformation_cap", false)) return;
  const double ratio = field_or(r.settings, "deformation_cap_ratio", 1.1);
  const std::int64_t corrections = field_or<std::int64_t>(r.counters, "cap_corrections", 0);
  const std::int64_t cap_steps = field_or<std::int64_t>(r.counters, "cap_steps", 0);
  if (corrections > 0 && r.steps > 0 && cap_steps == 0) {  // a run saved before cap_steps
    out.push_back(format_text(
        "%s: CS184's deformation cap shortened %lld springs over %lld steps; "
        "Bullet has no cap, so this term is part of the gap (compare "
        "--matched measures it)",
        r.label.c_str(), static_cast<long long>(corrections), static_cast<long long>(r.steps)));
  } else if (corrections > 0 && r.steps > 0) {
    out.push_back(format_text(
        "%s: CS184's deformation cap acted in %lld of %lld steps (%.1f %%), shortening %.0f "
        "springs per step where it acted; Bullet has no cap, so this term is part of the gap "
        "(compare --matched measures it)",
        r.label.c_str(), static_cast<long long>(cap_steps), static_cast<long long>(r.steps),
        100.0 * static_cast<double>(cap_steps) / static_cast<double>(r.steps),
        cap_steps > 0 ? static_cast<double>(corrections) / static_cast<double>(cap_steps) : 0.0));
  }
  double max_strain = 0.0;
  double at = 0.0;
  for (const FrameSample& s : r.samples) {
    if (s.figures.max_strain > max_strain) {
      max_strain = s.figures.max_strain;
      at = s.time;
    }
  }
  if (max_strain > ratio - 1.0 + 1e-6) {
    out.push_back(
        format_text("%s: strain reached %.2f %% at t = %.3f s with the %.3g %% cap: the cap "
                    "runs once per step, so springs stretch past it between corrections",
                    r.label.c_str(), 100.0 * max_strain, at, 100.0 * (ratio - 1.0)));
  }
}

// A run of an explicit integrator (mycloth's verlet or symplectic_euler, Bullet's explicit
// deformable path: the runs whose solver warns above the bound) read from its settings.
bool explicit_run(const RunRecord& r) {
  const std::string integrator = field_or(r.settings, "integrator", std::string());
  const bool explicit_deformable =
      field_or(r.settings, "path", std::string()) == "bullet-deformable" &&
      !field_or(r.settings, "implicit", true);
  return integrator == "verlet" || integrator == "symplectic_euler" || explicit_deformable;
}

// A run that broke a rule at a step under the explicit bound: the bound is the linear spring
// system's, and the silence of the warning above it is no promise of a stable step.
void failed_under_step_bound(const RunRecord& r, const Model& model,
                             std::vector<std::string>& out) {
  const double dt = field_or(r.settings, "dt", 0.0);
  if (!r.failure.failed || !explicit_run(r) || !(dt > 0.0)) return;
  const double bound = explicit_step_bound(model);
  if (!(dt <= bound)) return;
  out.push_back(format_text(
      "%s broke the %s rule at a step of %.4g s, under %.4g s, the explicit bound of the linear "
      "spring system: contact, CS184's deformation cap and large strain are not in that bound, "
      "so a step under it is not proven stable (clothcmp stability --max-step finds the limit)",
      r.label.c_str(), r.failure.rule.empty() ? "a" : r.failure.rule.c_str(), dt, bound));
}

// A scene file's value of a key only some solvers read (SceneKey), set away from its
// default while a solver that reads the key's section but not the key runs: that run is
// the same, bit for bit, as without it.
void scene_keys_not_read(const SceneDef& scene, const std::vector<SampledRun>& runs,
                         std::vector<std::string>& out) {
  for (const SolverEntry& reader : solver_registry()) {
    for (const SceneKey& k : reader.scene_keys) {
      if (k.key.empty() || !k.set_value) continue;
      const std::optional<std::string> value = k.set_value(scene);
      if (!value) continue;
      for (const SolverEntry& other : solver_registry()) {
        if (!runs_solver(runs, other.name) || !reads_scene_key(other, k.section, "") ||
            reads_scene_key(other, k.section, k.key)) {
          continue;
        }
        out.push_back(scene.source + ": " + k.section + "." + k.key +
                      (value->empty() ? "" : " = " + *value) + " has no effect on " + other.name +
                      (k.unread_note.empty() ? "" : " (" + k.unread_note + ")") + "; it sets " +
                      (k.sets.empty() ? scene_key_readers(k.section, k.key) : k.sets) + " only");
      }
    }
  }
}

}  // namespace

std::vector<std::string> comparison_warnings(const SceneDef& scene,
                                             const std::vector<SampledRun>& runs) {
  std::vector<std::string> out;
  std::optional<Model> scene_model;  // built only for a failed run that needs its bound
  for (const SampledRun& run : runs) {
    not_at_rest(run, out);
    deformation_cap(run, out);
    if (run.record.failure.failed) {
      if (!run.model && !scene_model) scene_model = build_model(scene);
      failed_under_step_bound(run.record, run.model ? *run.model : *scene_model, out);
    }
    const RunRecord& r = run.record;
    for (const std::string& line : notice_lines(r)) out.push_back(line);
    if (r.peak_strain > r.bounds.overstretch_strain && r.bounds.overstretch_strain > 0.0) {
      out.push_back(format_text(
          "%s is over-stretched: strain %.3g at t = %.3f s, above the scene's "
          "stability.overstretch_strain %.3g",
          r.label.c_str(), r.peak_strain, r.peak_strain_time, r.bounds.overstretch_strain));
    }
  }
  scene_keys_not_read(scene, runs, out);
  for (const SolverEntry& entry : solver_registry()) {
    if (!entry.comparison_note.empty() && runs_solver(runs, entry.name)) {
      out.push_back(entry.comparison_note);
    }
  }
  return out;
}

std::string warnings_html(const std::vector<std::string>& warnings) {
  if (warnings.empty()) return {};
  std::string html = "<section id=\"warnings\"><h2>Warnings</h2>\n<ul>\n";
  for (const std::string& w : warnings) html += "<li>" + html_escape(w) + "</li>\n";
  return html + "</ul>\n</section>\n";
}

}  // namespace clothcmp
