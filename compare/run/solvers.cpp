#include "compare/run/solvers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "compare/run/builtin_solvers.h"
#include "core/initial_contact.h"
#include "core/run_files.h"
#include "core/text.h"
#include "core/timing.h"
#include "mycloth/mycloth.h"

namespace clothcmp {
namespace {

using nlohmann::json;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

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

std::vector<const SolverEntry*> scene_key_reader_entries(const std::string& section,
                                                         const std::string& key) {
  std::vector<const SolverEntry*> readers;
  for (const SolverEntry& entry : solver_registry()) {
    if (reads_scene_key(entry, section, key)) readers.push_back(&entry);
  }
  return readers;
}

// A run's scene override that its solver never reads is refused rather than ignored: the
// run would be the same, bit for bit, under a label that says otherwise. The scene file's
// own values are shared by every run and only warned about (compare/comparison/warnings.h).
// Whole sections are checked before keys, each in registry order.
void reject_overrides_without_effect(const RunSpec& spec, const SolverEntry& entry,
                                     const std::string& where) {
  if (!spec.scene_patch.is_object()) return;
  for (const bool whole_sections : {true, false}) {
    for (const SolverEntry& reader : solver_registry()) {
      for (const SceneKey& k : reader.scene_keys) {
        if (k.key.empty() != whole_sections) continue;
        const auto section = spec.scene_patch.find(k.section);
        if (section == spec.scene_patch.end()) continue;
        const bool given = k.key.empty() || (section->is_object() && section->contains(k.key));
        if (!given || reads_scene_key(entry, k.section, k.key)) continue;
        const std::string path = "/" + k.section + (k.key.empty() ? "" : "/") + k.key;
        const bool several = scene_key_reader_entries(k.section, k.key).size() > 1;
        throw BadInput(where + ": scene override " + path + " has no effect on " + spec.solver +
                       " (only " + scene_key_readers(k.section, k.key) +
                       (several ? " read" : " reads") + " it)");
      }
    }
  }
}

std::deque<SolverEntry>& registry_storage() {
  static std::deque<SolverEntry> registry = [] {
    const std::vector<SolverEntry> builtin = builtin_solvers();
    return std::deque<SolverEntry>(builtin.begin(), builtin.end());
  }();
  return registry;
}

// The texts of one list of each entry's default runs, in registry order.
std::vector<std::string> run_texts(std::vector<std::string> SolverEntry::*runs) {
  std::vector<std::string> texts;
  for (const SolverEntry& entry : solver_registry()) {
    for (const std::string& options : entry.*runs) {
      texts.push_back(options.empty() ? entry.name : entry.name + ":" + options);
    }
  }
  return texts;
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

std::vector<OptionSpec> step_options(std::function<int(const SceneDef&)> default_steps,
                                     std::vector<std::string> aliases) {
  OptionSpec steps =
      integer(kStepsOption, 1, 1e7, "steps per output frame; the step is the frame interval / this",
              [default_steps](const SceneDef& s) { return default_steps(s); });
  steps.aliases = std::move(aliases);
  return {std::move(steps), number("dt", "s", 0.0, true, kInfinity,
                                   std::string("the step, instead of ") + kStepsOption +
                                       "; must divide the frame interval",
                                   [default_steps](const SceneDef& s) {
                                     return s.frame_interval() / default_steps(s);
                                   })};
}

const std::deque<SolverEntry>& solver_registry() { return registry_storage(); }

void register_solver(SolverEntry entry) {
  const std::string where = "solver \"" + entry.name + "\": expected ";
  if (entry.name.empty() || find_solver(entry.name) != nullptr) {
    throw BadInput(where + "a name no registered solver has");
  }
  if (!entry.make || !entry.expected_order || !entry.cost_hint || !entry.bytes_per_vertex) {
    throw BadInput(where + "make, expected_order, cost_hint and bytes_per_vertex");
  }
  if (find_option(entry, entry.steps_option) == nullptr || find_option(entry, "dt") == nullptr) {
    throw BadInput(where + "its step options (step_options) and its steps_option among them");
  }
  registry_storage().push_back(std::move(entry));
}

const SolverEntry* find_solver(std::string_view name) {
  for (const SolverEntry& entry : solver_registry()) {
    if (entry.name == name) return &entry;
  }
  return nullptr;
}

std::vector<std::string_view> solver_names() {
  std::vector<std::string_view> names;
  for (const SolverEntry& entry : solver_registry()) names.push_back(entry.name);
  return names;
}

std::vector<RunSpec> default_runs(const std::string& origin) {
  std::vector<RunSpec> specs;
  for (const SolverEntry& entry : solver_registry()) {
    if (entry.default_run) specs.push_back(parse_run_spec(entry.name, origin));
  }
  return specs;
}

std::vector<std::string> registry_sweep_families() {
  return run_texts(&SolverEntry::sweep_families);
}

std::vector<std::string> registry_stability_runs() {
  return run_texts(&SolverEntry::stability_runs);
}

const SolverEntry& solver_entry(std::string_view name, const std::string& origin) {
  if (const SolverEntry* entry = find_solver(name)) return *entry;
  const std::vector<std::string_view> names = solver_names();
  const std::string best = closest_name(name, names);
  throw BadInput(origin + ": unknown solver \"" + std::string(name) + "\"; " +
                 (best.empty() ? "" : "did you mean \"" + best + "\"? ") + "expected one of " +
                 join(names));
}

const OptionSpec* find_option(const SolverEntry& entry, std::string_view name) {
  for (const OptionSpec& o : entry.options) {
    if (o.name == name || std::find(o.aliases.begin(), o.aliases.end(), name) != o.aliases.end()) {
      return &o;
    }
  }
  return nullptr;
}

bool is_steps_option(const SolverEntry& entry, std::string_view key) {
  const OptionSpec* o = find_option(entry, key);
  return o != nullptr && o->name == entry.steps_option;
}

bool reads_scene_key(const SolverEntry& entry, const std::string& section, const std::string& key) {
  const auto lists = [&](const SolverEntry& e, const std::string& k) {
    return std::any_of(e.scene_keys.begin(), e.scene_keys.end(), [&](const SceneKey& listed) {
      return listed.section == section && listed.key == k;
    });
  };
  if (!lists(entry, "")) return false;
  if (key.empty() || lists(entry, key)) return true;
  // A key of a section it reads: unless another solver claims it.
  return std::none_of(solver_registry().begin(), solver_registry().end(),
                      [&](const SolverEntry& other) { return lists(other, key); });
}

std::string scene_key_readers(const std::string& section, const std::string& key) {
  const std::vector<const SolverEntry*> readers = scene_key_reader_entries(section, key);
  std::vector<std::string> names;
  for (const SolverEntry* reader : readers) {
    for (const SceneKey& listed : reader->scene_keys) {
      const bool phrase =
          listed.section == section && listed.key.empty() && !listed.readers.empty();
      if (phrase && readers.size() > 1) return listed.readers;
    }
    names.push_back(reader->name);
  }
  return join(names, " and ");
}

json PreparedRun::options_json() const {
  json j = json::object();
  for (const auto& [name, value] : options) j[name] = value;
  return j;
}

PreparedRun prepare_run(const RunSpec& spec, const SceneDef& scene) {
  PreparedRun run;
  run.spec = spec;
  run.entry = &solver_entry(spec.solver, spec.origin);
  // An alias is the option under its one name, in the spec (so that the automatic label,
  // the summary's spec and its refinements read the same whichever name was given) and
  // in the options; messages name what was typed.
  for (auto& option : run.spec.options) {
    if (const OptionSpec* found = find_option(*run.entry, option.first)) option.first = found->name;
  }
  if (run.spec.label.empty()) run.spec.label = automatic_label(run.spec);
  const std::string where = spec.origin + ": " + run.spec.label;

  std::vector<std::string_view> option_names;
  for (const OptionSpec& o : run.entry->options) option_names.push_back(o.name);
  for (const auto& [name, value] : spec.options) {
    const OptionSpec* found = find_option(*run.entry, name);
    if (found == nullptr) {
      const std::string best = closest_name(name, option_names);
      throw BadInput(where + ": unknown option \"" + name + "\" of " + spec.solver + "; " +
                     (best.empty() ? "" : "did you mean \"" + best + "\"? ") + "expected one of " +
                     join(option_names));
    }
    if (std::find(run.given.begin(), run.given.end(), found->name) != run.given.end()) {
      throw BadInput(where + ": option \"" + found->name + "\" given twice" +
                     (name == found->name ? "" : " (\"" + name + "\" is another name for it)"));
    }
    run.options[found->name] = checked_value(*found, value, where);
    run.given.push_back(found->name);
  }
  reject_overrides_without_effect(run.spec, *run.entry, where);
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
  check_initial_contact(
      run.scene, *run.model,
      run.scene.source + (spec.scene_patch.empty() ? "" : " (run " + run.spec.label + ")"));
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
  // A plane holds a point at rest in contact on every step, at every step (mycloth.h).
  if (run.options.contains("plane_contact")) set("plane_contact", "resting");
  return spec;
}

std::optional<bool> step_consistent_plane_contact(const PreparedRun& run) {
  if (!run.entry->step_consistent_planes) return std::nullopt;
  return run.entry->step_consistent_planes(run);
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
      text += "      " + o.description +
              (o.aliases.empty() ? "" : " (also accepted as " + join(o.aliases, ", ") + ")") + "\n";
    }
    text += "\n";
  }
  text +=
      "A run: SOLVER[:KEY=VALUE]... with label=NAME to name it and /PATH=VALUE to override a "
      "scene value, e.g.\n  mycloth:integrator=implicit_euler:steps_per_frame=3\n"
      "  bullet-deformable:steps_per_frame=120\n  mycloth:/cloth/ks=50000:label=stiff\n";
  return text;
}

}  // namespace clothcmp
