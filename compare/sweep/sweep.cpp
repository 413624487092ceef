#include "compare/sweep/sweep.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "compare/figures/figures.h"
#include "compare/verdict/matched.h"
#include "compare/run/parallel.h"
#include "compare/run/progress.h"
#include "compare/verdict/refinement.h"
#include "compare/draw/html.h"
#include "compare/run/run.h"
#include "compare/draw/work_precision_plot.h"
#include "core/metrics.h"
#include "core/run_files.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kConvergedFraction = 0.2;  // reference change <= this x smallest error shown

template <typename... Args>
std::string format(const char* pattern, Args... args) {
  const int n = std::snprintf(nullptr, 0, pattern, args...);
  if (n <= 0) return "";
  std::string out(static_cast<std::size_t>(n) + 1, '\0');
  std::snprintf(out.data(), out.size(), pattern, args...);
  out.resize(static_cast<std::size_t>(n));
  return out;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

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

std::vector<int> ladder_from_json(const nlohmann::json& value, const std::string& where) {
  std::vector<int> ladder;
  const auto one = [&](const nlohmann::json& v) {
    if (!v.is_number_integer() &&
        !(v.is_number_float() && v.get<double>() == std::floor(v.get<double>()))) {
      throw BadInput(where + ": expected whole steps per frame >= 1, got " + v.dump());
    }
    const double n = v.get<double>();
    if (n < 1 || n > 1e6)
      throw BadInput(where + ": expected steps per frame in [1, 1000000], got " + v.dump());
    ladder.push_back(static_cast<int>(n));
  };
  if (value.is_array()) {
    if (value.empty()) throw BadInput(where + ": expected a non-empty list of steps per frame");
    for (const nlohmann::json& v : value) one(v);
  } else {
    one(value);
  }
  std::sort(ladder.begin(), ladder.end());
  ladder.erase(std::unique(ladder.begin(), ladder.end()), ladder.end());
  return ladder;
}

double median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

ErrorFigures nan_figures() { return {}; }

}  // namespace

// ---- Scene and settings ----

SweepScene load_sweep_scene(const std::string& path) {
  SweepScene out;
  out.name = std::filesystem::path(path).stem().string();
  out.scene = load_scene(path);  // judges the file, with its own messages; accepts `sweep`
  out.text = out.scene.text;
  const nlohmann::json document = nlohmann::json::parse(out.text, nullptr, false);
  if (!document.is_discarded() && document.is_object() && document.contains("sweep")) {
    out.section = document["sweep"];
    out.section_origin = path + ": /sweep";
  }
  return out;
}

const char* measure_name(ErrorMeasure measure) {
  switch (measure) {
    case ErrorMeasure::rms_mean:
      return "rms_mean";
    case ErrorMeasure::rms_last:
      return "rms_last";
    case ErrorMeasure::chamfer_last:
      return "chamfer_last";
    case ErrorMeasure::centre_height:
      return "centre_height";
    case ErrorMeasure::drape_last:
      return "drape_last";
    case ErrorMeasure::rms_fall:
      return "rms_fall";
    case ErrorMeasure::rms_impact:
      return "rms_impact";
    case ErrorMeasure::rms_settling:
      return "rms_settling";
    case ErrorMeasure::rms_rest:
      return "rms_rest";
  }
  return "?";
}

const char* measure_description(ErrorMeasure measure) {
  switch (measure) {
    case ErrorMeasure::rms_mean:
      return "time-averaged RMS vertex distance";
    case ErrorMeasure::rms_last:
      return "RMS vertex distance at the last frame";
    case ErrorMeasure::chamfer_last:
      return "Chamfer distance at the last frame";
    case ErrorMeasure::centre_height:
      return "time-averaged centre-of-mass height difference";
    case ErrorMeasure::drape_last:
      return "drape coefficient difference at the last frame";
    case ErrorMeasure::rms_fall:
      return "RMS vertex distance at the end of the fall";
    case ErrorMeasure::rms_impact:
      return "RMS vertex distance at the end of the impact";
    case ErrorMeasure::rms_settling:
      return "RMS vertex distance at the end of the settling";
    case ErrorMeasure::rms_rest:
      return "RMS vertex distance at the end of the rest";
  }
  return "?";
}

bool fold_insensitive(ErrorMeasure measure) {
  return measure == ErrorMeasure::chamfer_last || measure == ErrorMeasure::centre_height ||
         measure == ErrorMeasure::drape_last;
}

const char* measure_unit(ErrorMeasure measure) {
  return measure == ErrorMeasure::drape_last ? "%" : "mm";
}

double measure_scale(ErrorMeasure measure) {
  return measure == ErrorMeasure::drape_last ? 100.0 : 1e3;
}

ErrorMeasure parse_measure(const std::string& name, const std::string& origin) {
  std::vector<std::string_view> names;
  for (ErrorMeasure m : kAllMeasures) {
    if (name == measure_name(m)) return m;
    names.push_back(measure_name(m));
  }
  throw BadInput(origin + ": expected one of " + join(names) + ", got \"" + name + "\"");
}

std::vector<std::string> default_sweep_families() {
  return {"mycloth:integrator=verlet",
          "mycloth:integrator=symplectic_euler",
          "mycloth:integrator=implicit_euler",
          "mycloth:integrator=xpbd",
          "bullet-classic:position_iterations=4",
          "bullet-classic:position_iterations=16",
          "bullet-deformable"};
}

std::vector<int> default_ladder(const std::string& solver) {
  if (solver == "mycloth") return {1, 2, 4, 8, 16, 32, 64};
  return {5, 10, 20, 40};
}

SweepSettings settings_from_section(const SweepScene& scene) {
  SweepSettings settings;
  if (scene.section.is_null()) return settings;
  const std::string& origin = scene.section_origin;
  if (!scene.section.is_object()) throw BadInput(origin + ": expected an object");
  static const std::vector<std::string_view> kKeys = {"runs",    "steps",    "reference_factor",
                                                      "repeats", "error_mm", "error_percent",
                                                      "measure", "matched"};
  std::string error_key;  // the threshold's key, checked against the measure's unit below
  for (const auto& [key, value] : scene.section.items()) {
    const std::string where = origin + "/" + key;
    if (std::find(kKeys.begin(), kKeys.end(), key) == kKeys.end()) {
      const std::string best = closest_name(key, kKeys);
      throw BadInput(where + ": unknown key; " +
                     (best.empty() ? "expected " + join(kKeys) : "did you mean \"" + best + "\"?"));
    }
    if (key == "runs") {
      if (!value.is_array()) throw BadInput(where + ": expected an array of run specifications");
      for (std::size_t i = 0; i < value.size(); ++i) {
        settings.families.push_back(run_spec_from_json(value[i], where + "/" + std::to_string(i)));
      }
    } else if (key == "steps") {
      if (!value.is_array()) throw BadInput(where + ": expected an array of steps per frame");
      settings.steps = ladder_from_json(value, where);
    } else if (key == "reference_factor" || key == "repeats") {
      if (!value.is_number_integer() || value.get<long long>() < (key == "repeats" ? 1 : 2) ||
          value.get<long long>() > 1000) {
        throw BadInput(where + ": expected an integer in [" + (key == "repeats" ? "1" : "2") +
                       ", 1000], got " + value.dump());
      }
      (key == "repeats" ? settings.repeats : settings.reference_factor) = value.get<int>();
    } else if (key == "error_mm" || key == "error_percent") {
      if (!value.is_number() || !(value.get<double>() > 0)) {
        throw BadInput(where + ": expected a number > 0 (" +
                       (key == "error_mm" ? "mm" : "percentage points") + "), got " + value.dump());
      }
      if (!error_key.empty()) {
        throw BadInput(where + ": give one of error_mm and error_percent, not both");
      }
      error_key = key;
      settings.error = value.get<double>();
    } else if (key == "matched") {
      if (!value.is_boolean())
        throw BadInput(where + ": expected true or false, got " + value.dump());
      settings.matched = value.get<bool>();
    } else if (key == "measure") {
      if (!value.is_string()) throw BadInput(where + ": expected a string, got " + value.dump());
      settings.measure = parse_measure(value.get<std::string>(), where);
      settings.measure_given = true;
    }
  }
  const bool percent = std::string(measure_unit(settings.measure)) == "%";
  if (!error_key.empty() && (error_key == "error_percent") != percent) {
    throw BadInput(origin + "/" + error_key + ": the measure " + measure_name(settings.measure) +
                   " is in " +
                   (percent ? "percentage points: give error_percent" : "mm: give error_mm"));
  }
  return settings;
}

// ---- Grid ----

int SweepGrid::find(int family, int steps) const {
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].family == family && runs[i].steps == steps) return static_cast<int>(i);
  }
  return -1;
}

namespace {

// --matched: after each bullet-deformable family, mycloth with its model over its ladder.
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
      if (key == "substeps_per_frame") {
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
  if (count == 0) throw BadInput("--matched: expected a bullet-deformable family to match");
  specs = std::move(out);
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
  if (settings.matched) add_matched_families(specs, settings);
  SweepGrid grid;
  std::set<std::string> names;
  for (const RunSpec& given : specs) {
    const SolverEntry& entry = entry_of(given);
    SweepFamily family;
    family.steps_option = entry.steps_option;
    family.bullet = given.solver != "mycloth";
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
      if (key == entry.steps_option) {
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
    if (given.solver == "mycloth") {
      if (!damping_given) family.base.options.emplace_back("damping_model", "per_second");
      if (!friction_given) family.base.options.emplace_back("friction_model", "per_second");
    }
    if (!given.scene_patch.empty())
      name += "-" + automatic_label(given).substr(given.solver.size() + 1);
    family.name = given.label.empty() || given.label == automatic_label(given) ? label_text(name)
                                                                               : given.label;
    if (family.ladder.empty()) {
      family.ladder = settings.steps.empty() ? default_ladder(given.solver) : settings.steps;
    }
    if (!names.insert(family.name).second) {
      throw BadInput(given.origin + ": the family " + family.name + " is asked for twice");
    }
    family.reference_steps = settings.reference_factor * family.ladder.back();
    family.check_steps = family.reference_steps % 2 == 0 ? family.reference_steps / 2 : 0;
    const int f = static_cast<int>(grid.families.size());
    grid.families.push_back(family);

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
        throw BadInput(given.origin + ": " + run.spec.label +
                       ": not usable as a run's name (1 to 120 of A-Z a-z 0-9 . _ - + =)");
      }
      grid.runs.push_back(std::move(run));
    };
    for (int steps : family.ladder) add(steps, SweepRole::ladder);
    if (family.check_steps > 0) add(family.check_steps, SweepRole::check);
    add(family.reference_steps, SweepRole::reference);
  }
  std::vector<RunSpec> all;
  for (const SweepRun& run : grid.runs) all.push_back(run.spec);
  grid.prepared = prepare_runs(all, scene);
  check_comparable(grid.prepared);
  for (const SweepRun& run : grid.runs) {
    if (run.steps == grid.families[run.family].reference_steps) {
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

// ---- Errors ----

double ErrorFigures::value(ErrorMeasure measure) const {
  return const_cast<ErrorFigures&>(*this).at(measure);
}

double& ErrorFigures::at(ErrorMeasure measure) {
  switch (measure) {
    case ErrorMeasure::rms_mean:
      return rms_mean;
    case ErrorMeasure::rms_last:
      return rms_last;
    case ErrorMeasure::chamfer_last:
      return chamfer_last;
    case ErrorMeasure::centre_height:
      return centre_height;
    case ErrorMeasure::drape_last:
      return drape_last;
    case ErrorMeasure::rms_fall:
      return rms_fall;
    case ErrorMeasure::rms_impact:
      return rms_impact;
    case ErrorMeasure::rms_settling:
      return rms_settling;
    case ErrorMeasure::rms_rest:
      break;
  }
  return rms_rest;
}

ErrorAccumulator::ErrorAccumulator(const Model& model, const FrameStore* reference)
    : model_(model), reference_(reference) {}

void ErrorAccumulator::add(std::int64_t frame, std::span<const Vec3> positions) {
  if (frame == 0) start_.assign(positions.begin(), positions.end());
  for (std::size_t i = 0; i < positions.size() && i < start_.size(); ++i) {
    const double d = (positions[i] - start_[i]).norm();
    if (!(d <= max_displacement_)) {
      max_displacement_ = std::isfinite(d) ? d : std::numeric_limits<double>::infinity();
    }
  }
  last_.assign(positions.begin(), positions.end());
  ++frames_;
  if (!reference_ || frame >= static_cast<std::int64_t>(reference_->size())) {
    reference_short_ = true;
    rms_series_.push_back(kNaN);
    return;
  }
  const std::span<const Vec3> ref = (*reference_)[frame];
  const double rms = vertex_distance(ref, positions).rms;
  rms_series_.push_back(rms);
  if (frame > 0) {
    rms_sum_ += rms;
    centre_sum_ +=
        std::abs(centre_of_mass_height(model_, positions) - centre_of_mass_height(model_, ref));
  }
  rms_last_ = rms;
}

ErrorFigures ErrorAccumulator::finish() const {
  const std::int64_t n = model_.frame_count;
  if (reference_short_ || frames_ != n + 1) return nan_figures();
  ErrorFigures out;
  out.rms_mean = n > 0 ? rms_sum_ / static_cast<double>(n) : rms_last_;
  out.rms_last = rms_last_;
  out.centre_height = n > 0 ? centre_sum_ / static_cast<double>(n) : 0.0;
  const auto finite = [](std::span<const Vec3> x) {
    return std::all_of(x.begin(), x.end(), [](const Vec3& p) { return p.allFinite(); });
  };
  const std::span<const Vec3> ref = (*reference_)[n];
  const bool comparable = finite(ref) && finite(last_);
  out.chamfer_last = comparable ? surface_distance(model_, ref, last_).chamfer : kNaN;
  out.drape_last = comparable ? std::abs(drape_figures(model_, last_).coefficient -
                                         drape_figures(model_, ref).coefficient)
                              : kNaN;
  return out;
}

RunPhases sweep_phases(const Model& model, std::span<const double> times,
                       std::span<const double> kinetic, const FrameStore& frames) {
  const std::size_t n = std::min({times.size(), kinetic.size(), frames.size()});
  std::vector<double> contact(n);
  for (std::size_t k = 0; k < n; ++k) contact[k] = contact_areas(model, frames[k]).any_area;
  return run_phases(times.first(n), kinetic.first(n), contact);
}

void set_phase_errors(ErrorFigures& figures, std::span<const double> rms_series,
                      const RunPhases& phases) {
  const std::pair<ErrorMeasure, FrameRange> named[] = {
      {ErrorMeasure::rms_fall, phases.fall},
      {ErrorMeasure::rms_impact, phases.impact},
      {ErrorMeasure::rms_settling, phases.settling},
      {ErrorMeasure::rms_rest, phases.rest}};
  for (const auto& [measure, range] : named) {
    const bool known = std::isfinite(figures.rms_mean) && !range.empty() &&
                       static_cast<std::size_t>(range.end - 1) < rms_series.size();
    figures.at(measure) = known ? rms_series[range.end - 1] : kNaN;
  }
}

// ---- Pareto front and verdict ----

std::vector<bool> pareto_front(std::span<const double> cost, std::span<const double> error) {
  const std::size_t n = std::min(cost.size(), error.size());
  const auto usable = [&](std::size_t i) {
    return std::isfinite(cost[i]) && std::isfinite(error[i]) && cost[i] > 0 && error[i] > 0;
  };
  std::vector<bool> front(cost.size(), false);
  for (std::size_t i = 0; i < n; ++i) {
    if (!usable(i)) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < n && !dominated; ++j) {
      if (j == i || !usable(j)) continue;
      dominated =
          cost[j] <= cost[i] && error[j] <= error[i] && (cost[j] < cost[i] || error[j] < error[i]);
    }
    front[i] = !dominated;
  }
  return front;
}

namespace {

// The smallest of 1, 2, 5 x 10^k at or above `value`.
double round_up_125(double value) {
  if (!(value > 0) || !std::isfinite(value)) return value;
  const double decade = std::pow(10.0, std::floor(std::log10(value)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade >= value * (1 - 1e-12)) return m * decade;
  }
  return 10 * decade;
}

std::string step_text(const SweepResult& result, int steps) {
  return format("dt 1/%g s (%d steps per frame)", result.frames_per_second * steps, steps);
}

// A value of `measure` with its unit: "3.2 mm", "0.41 %".
std::string with_unit(ErrorMeasure measure, double value) {
  return format("%.3g %s", value * measure_scale(measure), measure_unit(measure));
}

std::string order_text(double order) {
  return std::isfinite(order) ? format("%.2f", order) : std::string("none");
}

}  // namespace

MeasureOrder observed_order(std::span<const int> steps, std::span<const double> errors,
                            int expected) {
  MeasureOrder out;
  std::vector<double> x, y;  // ln dt (up to a constant: -ln steps), ln error
  std::vector<int> n;
  for (std::size_t i = 0; i < std::min(steps.size(), errors.size()); ++i) {
    if (!(std::isfinite(errors[i]) && errors[i] > 0) || steps[i] <= 0) continue;
    x.push_back(-std::log(static_cast<double>(steps[i])));
    y.push_back(std::log(errors[i]));
    n.push_back(steps[i]);
  }
  out.rungs = static_cast<int>(x.size());
  if (out.rungs < 2) {
    out.why = format("%d rung%s with a finite positive error: no order", out.rungs,
                     out.rungs == 1 ? "" : "s");
    return out;
  }
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(y.size());
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  out.order = sxx > 0 ? sxy / sxx : kNaN;
  for (std::size_t i = 1; i < x.size(); ++i) {
    const double q = (y[i - 1] - y[i]) / (x[i - 1] - x[i]);
    if (!(out.lowest <= q)) out.lowest = q;
    if (!(out.highest >= q)) out.highest = q;
  }
  const double p = out.order;
  if (std::abs(p - expected) <= kOrderTolerance) {
    out.converges = true;
    out.why = format("order %.2f within %g of the expected %d", p, kOrderTolerance, expected);
  } else if (out.rungs >= kConsistentRungs && p >= kPositiveOrder && out.lowest > 0) {
    out.converges = true;
    out.why = format(
        "order %.2f, not the expected %d, but >= %g and the error falls at every "
        "rung (rung orders %.2f to %.2f)",
        p, expected, kPositiveOrder, out.lowest, out.highest);
  } else {
    out.why = format(
        "order %.2f (rung orders %.2f to %.2f over %d rungs): not within %g of the "
        "expected %d, nor >= %g with the error falling at each of >= %d rungs",
        p, out.lowest, out.highest, out.rungs, kOrderTolerance, expected, kPositiveOrder,
        kConsistentRungs);
  }
  return out;
}

std::vector<FamilyOrders> family_orders(const SweepResult& result) {
  std::vector<FamilyOrders> orders;
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    FamilyOrders fo;
    fo.family = static_cast<int>(f);
    fo.expected_order = result.families[f].expected_order;
    std::vector<const SweepPoint*> rungs;
    for (const SweepPoint& p : result.points) {
      if (p.family == fo.family) rungs.push_back(&p);
    }
    std::sort(rungs.begin(), rungs.end(),
              [](const SweepPoint* a, const SweepPoint* b) { return a->steps < b->steps; });
    std::vector<int> steps;
    for (const SweepPoint* p : rungs) steps.push_back(p->steps);
    for (ErrorMeasure m : kAllMeasures) {
      std::vector<double> errors;
      for (const SweepPoint* p : rungs) errors.push_back(p->failed ? kNaN : p->errors.value(m));
      fo.measures[static_cast<std::size_t>(m)] = observed_order(steps, errors, fo.expected_order);
    }
    orders.push_back(std::move(fo));
  }
  return orders;
}

namespace {
// The phase a phase measure reads when the reference run does not have it, else null.
const char* missing_phase(const SweepReference& ref, ErrorMeasure measure) {
  switch (measure) {
    case ErrorMeasure::rms_fall:
      return ref.phases.fall.empty() ? "fall" : nullptr;
    case ErrorMeasure::rms_impact:
      return ref.phases.impact.empty() ? "impact" : nullptr;
    case ErrorMeasure::rms_settling:
      return ref.phases.settling.empty() ? "settling" : nullptr;
    case ErrorMeasure::rms_rest:
      return ref.phases.rest.empty() ? "rest" : nullptr;
    default:
      return nullptr;
  }
}

const SweepReference* reference_of(const SweepResult& result, int family) {
  for (const SweepReference& r : result.references) {
    if (r.family == family) return &r;
  }
  return nullptr;
}
}  // namespace

std::string left_out_reason(const SweepResult& result, const std::vector<FamilyOrders>& orders,
                            int family, ErrorMeasure measure) {
  const SweepReference* ref = reference_of(result, family);
  if (!ref) return "it has no reference";
  if (ref->failed) return "its reference failed (" + ref->failure + ")";
  if (const char* phase = missing_phase(*ref, measure)) {
    return std::string("its reference run has no ") + phase + " phase";
  }
  if (!ref->converged(measure)) {
    const double c = ref->change.value(measure);
    if (!std::isfinite(c)) {
      return std::string("its reference did not converge: no ") + measure_name(measure) +
             " change from its check run";
    }
    return format(
        "its reference did not converge on the %s (halving its step moves it %s, more "
        "than %g x the family's smallest error %s)",
        measure_name(measure), with_unit(measure, c).c_str(), kConvergedFraction,
        with_unit(measure, ref->smallest.value(measure)).c_str());
  }
  for (const FamilyOrders& fo : orders) {
    if (fo.family != family) continue;
    const MeasureOrder& o = fo.of(measure);
    if (!o.converges) {
      return std::string("its ") + measure_name(measure) +
             " does not converge along its ladder: " + o.why;
    }
    return "";
  }
  return "it has no observed order";
}

namespace {
// The verdict's note of each same-model pair: equal error by construction, so their cost
// ratio holds whatever converged.
std::string same_model_brief(const SweepResult& result) {
  std::string text;
  for (const SameModel& same : result.same) {
    const auto [low, high] = std::minmax_element(same.ratio.begin(), same.ratio.end());
    text += format(
        "; at every step of its ladder %s costs %.3gx to %.3gx %s, which follows "
        "its discrete motion (same error; \"same model\" above)",
        result.families[same.bullet].name.c_str(), *low, *high,
        result.families[same.mycloth].name.c_str());
  }
  return text;
}
}  // namespace

SweepVerdict sweep_verdict(const SweepResult& result) {
  SweepVerdict verdict;
  const std::vector<FamilyOrders> orders = family_orders(result);
  const auto qualifying = [&](ErrorMeasure m) {
    std::vector<int> used;
    for (std::size_t f = 0; f < result.families.size(); ++f) {
      if (left_out_reason(result, orders, static_cast<int>(f), m).empty())
        used.push_back(static_cast<int>(f));
    }
    return used;
  };
  const auto has_mycloth = [&](const std::vector<int>& families) {
    return std::any_of(families.begin(), families.end(),
                       [&](int f) { return !result.families[f].bullet; });
  };
  const bool any_mycloth = std::any_of(result.families.begin(), result.families.end(),
                                       [](const SweepFamily& f) { return !f.bullet; });
  const auto has_bullet = [&](const std::vector<int>& families) {
    return std::any_of(families.begin(), families.end(),
                       [&](int f) { return result.families[f].bullet; });
  };
  const bool any_bullet = std::any_of(result.families.begin(), result.families.end(),
                                      [](const SweepFamily& f) { return f.bullet; });
  ErrorMeasure measure = result.settings.measure;
  std::vector<int> used = qualifying(measure);
  std::string switched;
  // The verdict compares mycloth with Bullet, so without --measure it prefers a measure
  // that qualifies both; failing that, one that qualifies mycloth at all. A threshold
  // given in one unit keeps the measures of that unit.
  const auto switch_to = [&](ErrorMeasure m, std::vector<int> families, const char* why) {
    switched = format(
        "measure chosen automatically: the %s %s, the fold-insensitive %s does "
        "(--measure keeps one)",
        measure_name(measure), why, measure_name(m));
    measure = m;
    used = std::move(families);
    verdict.measure_automatic = true;
  };
  const auto allowed = [&](ErrorMeasure m) {
    return m != measure && (!result.settings.error ||
                            std::string(measure_unit(m)) == measure_unit(result.settings.measure));
  };
  if (!result.settings.measure_given && any_mycloth && any_bullet &&
      !(has_mycloth(used) && has_bullet(used))) {
    for (ErrorMeasure m : kFallbackMeasures) {
      if (!allowed(m)) continue;
      std::vector<int> other = qualifying(m);
      if (has_mycloth(other) && has_bullet(other)) {
        switch_to(m, std::move(other), "qualifies no mycloth and Bullet family together");
        break;
      }
    }
  }
  if (!result.settings.measure_given && any_mycloth && !has_mycloth(used)) {
    for (ErrorMeasure m : kFallbackMeasures) {
      if (!allowed(m)) continue;
      std::vector<int> other = qualifying(m);
      if (!has_mycloth(other)) continue;
      switch_to(m, std::move(other), "converges for no mycloth family");
      break;
    }
  }
  verdict.measure = measure;
  verdict.families_used = used;
  std::vector<std::string> left_names;
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    const std::string why = left_out_reason(result, orders, static_cast<int>(f), measure);
    if (why.empty()) continue;
    verdict.left_out.push_back(result.families[f].name + " left out: " + why);
    left_names.push_back(result.families[f].name);
  }
  const auto in_use = [&](int family) {
    return std::find(used.begin(), used.end(), family) != used.end();
  };
  const auto usable = [&](const SweepPoint& p) {
    const double e = p.errors.value(measure);
    return in_use(p.family) && !p.failed && std::isfinite(e) && std::isfinite(p.cost) && p.cost > 0;
  };
  // Short reasons for the line; the full ones are the notes.
  std::string left_text;
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    if (in_use(static_cast<int>(f))) continue;
    const SweepReference* ref = reference_of(result, static_cast<int>(f));
    const std::string brief =
        !ref || ref->failed ? "its reference failed"
        : missing_phase(*ref, measure)
            ? std::string("its reference run has no ") + missing_phase(*ref, measure) + " phase"
        : !ref->converged(measure)
            ? "its reference did not converge"
            : format("its %s does not converge (observed order %s, expected %d)",
                     measure_name(measure), order_text(orders[f].of(measure).order).c_str(),
                     orders[f].expected_order);
    left_text += "; " + result.families[f].name + " left out: " + brief;
  }
  if (!switched.empty()) left_text += "; " + switched;
  verdict.notes = verdict.left_out;

  double best_mine = kNaN, best_bullet = kNaN;
  for (const SweepPoint& p : result.points) {
    if (!usable(p)) continue;
    double& best = result.families[p.family].bullet ? best_bullet : best_mine;
    const double e = p.errors.value(measure);
    if (!(best <= e)) best = e;
  }
  if (result.settings.error) {
    verdict.threshold = *result.settings.error / measure_scale(measure);
    verdict.threshold_given = true;
  } else {
    // The smallest round threshold that both mycloth and Bullet reach, else the one that
    // whichever has points reaches.
    double needed = std::isfinite(best_mine) && std::isfinite(best_bullet)
                        ? std::max(best_mine, best_bullet)
                    : std::isfinite(best_mine) ? best_mine
                                               : best_bullet;
    verdict.threshold = round_up_125(needed);
  }
  const double threshold = verdict.threshold;
  if (used.empty()) {
    verdict.text = format(
                       "no family qualifies for a verdict on %s (its reference and its %s "
                       "must converge), so no configuration is named",
                       result.scene_name.c_str(), measure_name(measure)) +
                   left_text + same_model_brief(result);
    return verdict;
  }
  if (!std::isfinite(threshold)) {
    verdict.text =
        "no configuration finished with a measurable error on " + result.scene_name + left_text;
    return verdict;
  }
  const auto fastest_of = [&](int kind) {  // -1 any, 0 mycloth, 1 Bullet
    int best = -1;
    for (std::size_t i = 0; i < result.points.size(); ++i) {
      const SweepPoint& p = result.points[i];
      if (!usable(p) || p.errors.value(measure) > threshold) continue;
      if (kind >= 0 && result.families[p.family].bullet != (kind == 1)) continue;
      if (best < 0 || p.cost < result.points[best].cost) best = static_cast<int>(i);
    }
    return best;
  };
  verdict.fastest = fastest_of(-1);
  std::string text = format("for %s <= %s on %s ", measure_description(measure),
                            with_unit(measure, threshold).c_str(), result.scene_name.c_str());
  if (verdict.fastest < 0) {
    verdict.text =
        text + "no configuration qualifies (smallest error: " +
        with_unit(measure,
                  std::isfinite(best_mine)
                      ? std::min(best_mine, std::isfinite(best_bullet) ? best_bullet : best_mine)
                      : best_bullet) +
        ")" + left_text;
    return verdict;
  }
  const SweepPoint& fast = result.points[verdict.fastest];
  const bool fast_bullet = result.families[fast.family].bullet;
  text += format("the fastest is %s at %s: %.3g s per simulated second",
                 result.families[fast.family].name.c_str(), step_text(result, fast.steps).c_str(),
                 fast.cost);
  verdict.fastest_other = fastest_of(fast_bullet ? 0 : 1);
  const char* other = fast_bullet ? "mycloth" : "Bullet";
  if (verdict.fastest_other >= 0) {
    const SweepPoint& slow = result.points[verdict.fastest_other];
    verdict.ratio = slow.cost / fast.cost;
    text += format(
        ", %.3gx faster than the fastest %s run at that error (%s at %s: %.3g s per "
        "simulated second)",
        verdict.ratio, other, result.families[slow.family].name.c_str(),
        step_text(result, slow.steps).c_str(), slow.cost);
  } else {
    const double best_other = fast_bullet ? best_mine : best_bullet;
    text += format("; no qualifying %s run reaches that error", other);
    if (std::isfinite(best_other))
      text += " (its smallest: " + with_unit(measure, best_other) + ")";
  }
  verdict.text = text + left_text + same_model_brief(result);
  return verdict;
}

std::vector<SameModel> same_models(const SweepResult& result) {
  std::vector<SameModel> out;
  for (const SweepDiscrepancy& d : result.discrepancies) {
    const bool a_bullet = result.families[d.a].bullet, b_bullet = result.families[d.b].bullet;
    if (a_bullet == b_bullet) continue;
    SameModel same;
    same.mycloth = a_bullet ? d.b : d.a;
    same.bullet = a_bullet ? d.a : d.b;
    same.discrepancy = d.figures.rms_mean;
    const SweepReference* mine = reference_of(result, same.mycloth);
    const SweepReference* theirs = reference_of(result, same.bullet);
    if (!mine || !theirs) continue;
    const double smaller = std::min(mine->smallest.rms_mean, theirs->smallest.rms_mean);
    same.fraction = same.discrepancy / smaller;
    if (!(same.fraction <= kSameModelFraction)) continue;
    for (const SweepPoint& p : result.points) {
      if (p.family != same.mycloth || p.failed) continue;
      for (const SweepPoint& q : result.points) {
        if (q.family != same.bullet || q.failed || q.steps != p.steps) continue;
        same.steps.push_back(p.steps);
        same.ratio.push_back(q.cost / p.cost);
        same.error_gap.push_back(std::abs(q.errors.rms_mean - p.errors.rms_mean));
      }
    }
    if (!same.steps.empty()) out.push_back(std::move(same));
  }
  return out;
}

std::string same_model_text(const SweepResult& result, const SameModel& same) {
  const auto lowest = std::min_element(same.ratio.begin(), same.ratio.end()) - same.ratio.begin();
  const auto highest = std::max_element(same.ratio.begin(), same.ratio.end()) - same.ratio.begin();
  const double worst_gap = *std::max_element(same.error_gap.begin(), same.error_gap.end());
  return format(
      "%s follows %s's discrete motion (their references %s apart, time-averaged RMS: %.2g "
      "of the smaller ladder error, at most %g): at the same step, so at the same error on "
      "every measure (their rms_mean errors differ by at most %s), %s costs %.3gx (%d steps "
      "per frame) to %.3gx (%d) what %s costs",
      result.families[same.mycloth].name.c_str(), result.families[same.bullet].name.c_str(),
      with_unit(ErrorMeasure::rms_mean, same.discrepancy).c_str(), same.fraction,
      kSameModelFraction, with_unit(ErrorMeasure::rms_mean, worst_gap).c_str(),
      result.families[same.bullet].name.c_str(), same.ratio[lowest], same.steps[lowest],
      same.ratio[highest], same.steps[highest], result.families[same.mycloth].name.c_str());
}

bool SweepReference::converged(ErrorMeasure measure) const {
  const double c = change.value(measure), s = smallest.value(measure);
  return !failed && std::isfinite(c) && (!std::isfinite(s) || c <= kConvergedFraction * s);
}

// ---- Assembling the result ----

SweepResult assemble_sweep(const SweepScene& scene, const SweepGrid& grid,
                           const SweepSettings& settings, std::vector<RunOutcome>& outcomes,
                           const Model& model, bool collected) {
  SweepResult result;
  result.scene_name = scene.name;
  result.settings = settings;
  result.families = grid.families;
  result.collected = collected;
  result.vertices = model.vertex_count();
  result.frames_per_second = scene.scene.simulation.frames_per_second;
  // The phases of each family's reference, where the rms_<phase> figures are read.
  std::vector<RunPhases> phases(grid.families.size());
  for (std::size_t f = 0; f < grid.families.size(); ++f) {
    const RunOutcome& ref =
        outcomes[grid.find(static_cast<int>(f), grid.families[f].reference_steps)];
    if (!ref.failed) phases[f] = sweep_phases(model, ref.times, ref.kinetic, ref.frames);
  }
  const auto errors_of = [&](const RunOutcome& o, int family) {
    ErrorFigures e = o.failed ? nan_figures() : o.errors;
    set_phase_errors(e, o.rms_series, phases[family]);
    return e;
  };

  const auto cost_of = [&](const RunOutcome& o) {
    std::vector<double> per_second;
    for (double w : o.wall_seconds)
      per_second.push_back(o.simulated_seconds > 0 ? w / o.simulated_seconds : kNaN);
    return median(per_second);
  };
  for (std::size_t r = 0; r < grid.runs.size(); ++r) {
    const SweepRun& run = grid.runs[r];
    if (std::find(grid.families[run.family].ladder.begin(), grid.families[run.family].ladder.end(),
                  run.steps) == grid.families[run.family].ladder.end()) {
      continue;
    }
    const RunOutcome& o = outcomes[r];
    SweepPoint p;
    p.run = static_cast<int>(r);
    p.family = run.family;
    p.steps = run.steps;
    p.label = run.spec.label;
    p.failed = o.failed;
    p.failure = o.failure;
    p.errors = errors_of(o, run.family);
    p.order = nan_figures();
    p.cost = cost_of(o);
    const double wall = median(o.wall_seconds);
    p.us_per_step = o.steps > 0 ? 1e6 * wall / static_cast<double>(o.steps) : kNaN;
    p.ns_per_vertex_step = p.us_per_step * 1e3 / model.vertex_count();
    p.repeats = static_cast<int>(o.wall_seconds.size());
    result.points.push_back(p);
  }
  // Observed order from the previous rung of the same family: log(e1/e2) / log(n2/n1).
  for (std::size_t i = 1; i < result.points.size(); ++i) {
    SweepPoint& p = result.points[i];
    const SweepPoint& q = result.points[i - 1];
    if (q.family != p.family) continue;
    const double h = std::log(static_cast<double>(p.steps) / q.steps);
    for (ErrorMeasure m : kAllMeasures)
      p.order.at(m) = std::log(q.errors.value(m) / p.errors.value(m)) / h;
  }

  for (std::size_t f = 0; f < grid.families.size(); ++f) {
    const SweepFamily& family = grid.families[f];
    SweepReference ref;
    ref.family = static_cast<int>(f);
    ref.steps = family.reference_steps;
    const int r = grid.find(ref.family, ref.steps);
    ref.label = grid.runs[r].spec.label;
    ref.failed = outcomes[r].failed;
    ref.failure = outcomes[r].failure;
    ref.cost = cost_of(outcomes[r]);
    ref.check_steps = family.check_steps;
    const int c = family.check_steps > 0 ? grid.find(ref.family, family.check_steps) : -1;
    ref.change = c >= 0 && !outcomes[c].failed && !ref.failed ? errors_of(outcomes[c], ref.family)
                                                              : nan_figures();
    ref.phases = phases[f];
    ref.smallest = nan_figures();
    for (const SweepPoint& p : result.points) {
      if (p.family != ref.family || p.failed) continue;
      for (ErrorMeasure m : kAllMeasures) {
        double& s = ref.smallest.at(m);
        const double e = p.errors.value(m);
        if (std::isfinite(e) && !(s <= e)) s = e;
      }
    }
    result.references.push_back(ref);
  }
  for (std::size_t a = 0; a < grid.families.size(); ++a) {
    for (std::size_t b = a + 1; b < grid.families.size(); ++b) {
      SweepDiscrepancy d;
      d.a = static_cast<int>(a);
      d.b = static_cast<int>(b);
      const RunOutcome& ra = outcomes[grid.find(d.a, grid.families[a].reference_steps)];
      const RunOutcome& rb = outcomes[grid.find(d.b, grid.families[b].reference_steps)];
      if (ra.failed || rb.failed) {
        d.figures = nan_figures();
      } else {
        ErrorAccumulator acc(model, &ra.frames);
        for (std::size_t k = 0; k < rb.frames.size(); ++k)
          acc.add(static_cast<std::int64_t>(k), rb.frames[k]);
        d.figures = acc.finish();
        set_phase_errors(d.figures, acc.rms_series(), phases[a]);
      }
      result.discrepancies.push_back(d);
    }
  }
  result.orders = family_orders(result);
  result.same = same_models(result);
  result.verdict = sweep_verdict(result);
  // The front on the verdict's measure (the default, or the one it chose).
  std::vector<double> cost, error;
  for (const SweepPoint& p : result.points) {
    cost.push_back(p.cost);
    error.push_back(p.failed ? kNaN : p.errors.value(result.verdict.measure));
  }
  const std::vector<bool> front = pareto_front(cost, error);
  for (std::size_t i = 0; i < result.points.size(); ++i) result.points[i].pareto = front[i];
  return result;
}

// ---- Running ----

namespace {

// One run in process. `keep`: keep every frame's positions; `reference`: accumulate errors
// against it (null for references).
RunOutcome simulate_outcome(const PreparedRun& run, bool keep, const FrameStore* reference,
                            std::atomic<std::int64_t>& frames_done) {
  RunOutcome outcome;
  const std::unique_ptr<Solver> solver = make_solver(run);
  ErrorAccumulator acc(*run.model, reference);
  SimulateOptions options;
  options.label = run.label();
  options.observer = [&](std::int64_t frame, double, std::span<const Vec3> x,
                         std::span<const Vec3>) {
    acc.add(frame, x);
    if (keep) outcome.frames.push_back(x);
    frames_done.fetch_add(1, std::memory_order_relaxed);
  };
  const RunRecord record = simulate(run.scene, *run.model, *solver, options);
  outcome.failed = record.failure.failed;
  if (outcome.failed) {
    outcome.failure =
        format("stopped by rule %s at t = %.6f s: vertex %d: %s", record.failure.rule.c_str(),
               record.failure.time, record.failure.vertex, record.failure.reason.c_str());
  }
  outcome.wall_seconds.push_back(record.wall_seconds);
  outcome.steps = record.steps;
  outcome.simulated_seconds = record.samples.empty() ? 0.0 : record.samples.back().time;
  for (const FrameSample& s : record.samples) {
    if (!(s.figures.max_strain <= outcome.max_strain)) outcome.max_strain = s.figures.max_strain;
    outcome.times.push_back(s.time);
    outcome.kinetic.push_back(s.energies.kinetic);
  }
  outcome.max_displacement = acc.max_displacement();
  outcome.errors = reference ? acc.finish() : nan_figures();
  if (reference) outcome.rms_series = acc.rms_series();
  return outcome;
}

}  // namespace

std::vector<RunOutcome> run_sweep(const SceneDef&, const SweepGrid& grid, int repeats, int threads,
                                  bool progress) {
  const std::size_t n = grid.runs.size();
  std::vector<RunOutcome> outcomes(n);
  std::vector<std::size_t> first, second;  // references and checks; then the ladder
  for (std::size_t r = 0; r < n; ++r) {
    const SweepFamily& family = grid.families[grid.runs[r].family];
    (grid.runs[r].steps == family.reference_steps ? first : second).push_back(r);
  }
  std::int64_t total = 0;
  for (std::size_t r = 0; r < n; ++r) {
    const bool is_reference =
        grid.runs[r].steps == grid.families[grid.runs[r].family].reference_steps;
    total += (grid.prepared[r].model->frame_count + 1) * (is_reference ? 1 : repeats);
  }
  {
    ProgressThread bar("sweep", total, progress);
    std::atomic<std::int64_t>& frames_done = bar.done();
    // References first (every frame kept), then every other run against its reference.
    parallel_tasks(first.size(), threads, [&](std::size_t k) {
      const std::size_t r = first[k];
      outcomes[r] = simulate_outcome(grid.prepared[r], true, nullptr, frames_done);
    });
    std::vector<std::pair<std::size_t, int>> tasks;  // run, repeat
    for (int rep = 0; rep < repeats; ++rep) {
      for (std::size_t r : second) tasks.emplace_back(r, rep);
    }
    std::vector<RunOutcome> timed(tasks.size());
    parallel_tasks(tasks.size(), threads, [&](std::size_t k) {
      const auto [r, rep] = tasks[k];
      const SweepRun& run = grid.runs[r];
      const int ref = grid.find(run.family, grid.families[run.family].reference_steps);
      timed[k] = simulate_outcome(grid.prepared[r], false, &outcomes[ref].frames, frames_done);
    });
    // Repeat 0 gives the figures (every repeat is the same run, bit for bit); all give times.
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      const auto [r, rep] = tasks[k];
      if (rep == 0) {
        outcomes[r] = std::move(timed[k]);
      } else {
        outcomes[r].wall_seconds.push_back(timed[k].wall_seconds.front());
      }
    }
  }
  return outcomes;
}

// ---- Collecting run directories ----

std::vector<RunOutcome> collect_sweep(const SceneDef& scene, const SweepGrid& grid,
                                      const std::vector<std::filesystem::path>& dirs) {
  namespace fs = std::filesystem;
  std::map<std::string, fs::path> found;  // label -> run directory
  const auto add = [&](const fs::path& dir) {
    const fs::path summary_path = dir / "summary.json";
    const nlohmann::json summary = nlohmann::json::parse(read_text(summary_path), nullptr, false);
    if (summary.is_discarded() || !summary.is_object() || !summary.contains("label") ||
        !summary["label"].is_string()) {
      throw BadInput(summary_path.string() + ": expected a clothcmp run summary with a label");
    }
    const std::string label = summary["label"].get<std::string>();
    const auto [at, inserted] = found.emplace(label, dir);
    if (!inserted) {
      throw BadInput(summary_path.string() + ": run " + label + " also found in " +
                     at->second.string());
    }
  };
  for (const fs::path& dir : dirs) {
    std::error_code error;
    if (!fs::is_directory(dir, error)) throw BadInput(dir.string() + ": expected a run directory");
    if (fs::exists(dir / "summary.json", error)) {
      add(dir);
      continue;
    }
    std::vector<fs::path> children;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, error)) {
      if (e.is_directory() && fs::exists(e.path() / "summary.json")) children.push_back(e.path());
    }
    std::sort(children.begin(), children.end());
    if (children.empty())
      throw BadInput(dir.string() + ": expected run directories (with summary.json)");
    for (const fs::path& child : children) add(child);
  }
  for (const SweepRun& run : grid.runs) {
    if (!found.count(run.spec.label)) {
      throw BadInput("--collect: no run directory for " + run.spec.label + " (the plan's runs/" +
                     run.spec.label + "; were all its lines run?)");
    }
  }

  const Model model = build_model(scene);
  std::vector<RunOutcome> outcomes(grid.runs.size());
  const auto read_one = [&](std::size_t r, bool keep, const FrameStore* reference) {
    const fs::path dir = found.at(grid.runs[r].spec.label);
    const fs::path summary_path = dir / "summary.json";
    const nlohmann::json summary = nlohmann::json::parse(read_text(summary_path), nullptr, false);
    RunOutcome& o = outcomes[r];
    try {
      const std::string spec = summary.at("spec").get<std::string>();
      const std::string expected = to_text(grid.runs[r].spec);
      if (spec != expected) {
        throw BadInput(summary_path.string() + ": expected the run " + expected + ", got " + spec);
      }
      const std::string status = summary.at("status").get<std::string>();
      if (status != "ok" && status != "failed") {
        throw BadInput(summary_path.string() + ": /status: expected \"ok\" or \"failed\", got \"" +
                       status + "\"");
      }
      o.failed = status == "failed";
      if (o.failed) {
        const nlohmann::json& f = summary.at("failure");
        o.failure = format("stopped by rule %s at t = %.6f s: vertex %d: %s",
                           f.value("rule", std::string("?")).c_str(), f.value("time", 0.0),
                           f.value("vertex", -1), f.value("reason", std::string("?")).c_str());
      }
      o.steps = summary.at("steps").get<std::int64_t>();
      o.simulated_seconds = summary.at("simulated_seconds").get<double>();
      const double us = summary.at("microseconds_per_step").get<double>();
      if (!(us >= 0) || !std::isfinite(us) || o.steps < 0 || !(o.simulated_seconds >= 0)) {
        throw BadInput(summary_path.string() + ": expected non-negative steps, time and cost");
      }
      o.wall_seconds.push_back(us * 1e-6 * static_cast<double>(o.steps));
    } catch (const nlohmann::json::exception& error) {
      throw BadInput(summary_path.string() + ": expected a clothcmp run summary: " + error.what());
    }
    SampledRun loaded;
    try {
      loaded = load_run(dir, model);
    } catch (const BadInput&) {
      throw;
    } catch (const std::exception& error) {
      throw BadInput(error.what());
    }
    if (loaded.positions.empty())
      throw BadInput((dir / "states.bin").string() + ": expected frames");
    ErrorAccumulator acc(model, reference);
    for (std::size_t k = 0; k < loaded.positions.size(); ++k) {
      acc.add(static_cast<std::int64_t>(k), loaded.positions[k]);
    }
    for (const FrameSample& s : loaded.record.samples) {
      if (!(s.figures.max_strain <= o.max_strain)) o.max_strain = s.figures.max_strain;
      o.times.push_back(s.time);
      o.kinetic.push_back(s.energies.kinetic);
    }
    o.max_displacement = acc.max_displacement();
    o.errors = reference ? acc.finish() : nan_figures();
    if (reference) o.rms_series = acc.rms_series();
    if (!o.failed && static_cast<int>(loaded.positions.size()) != model.frame_count + 1) {
      throw BadInput((dir / "states.bin").string() + ": expected " +
                     std::to_string(model.frame_count + 1) + " frames of a finished run");
    }
    if (keep) o.frames = std::move(loaded.positions);
  };
  for (std::size_t r = 0; r < grid.runs.size(); ++r) {
    if (grid.runs[r].steps == grid.families[grid.runs[r].family].reference_steps)
      read_one(r, true, nullptr);
  }
  for (std::size_t r = 0; r < grid.runs.size(); ++r) {
    const SweepRun& run = grid.runs[r];
    const SweepFamily& family = grid.families[run.family];
    if (run.steps == family.reference_steps) continue;
    read_one(r, false, &outcomes[grid.find(run.family, family.reference_steps)].frames);
  }
  return outcomes;
}

// ---- Plans ----

std::string shell_quote(const std::string& word) {
  const bool safe = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
           std::string_view("_-./=+,@%").find(c) != std::string_view::npos;
  });
  if (safe) return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::vector<std::string> shell_split(const std::string& line) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && line[i] == ' ') ++i;
    if (i >= line.size()) break;
    std::string word;
    while (i < line.size() && line[i] != ' ') {
      const char c = line[i];
      if (c == '\'') {
        const std::size_t end = line.find('\'', i + 1);
        if (end == std::string::npos) throw BadInput("plan line: unterminated quote: " + line);
        word += line.substr(i + 1, end - i - 1);
        i = end + 1;
      } else if (c == '\\' && i + 1 < line.size() && line[i + 1] == '\'') {
        word += '\'';
        i += 2;
      } else if (std::string_view("\"$`\\!*?[]{}();&|<>~#\t\n").find(c) != std::string_view::npos) {
        throw BadInput(std::string("plan line: unexpected '") + c + "': " + line);
      } else {
        word += c;
        ++i;
      }
    }
    words.push_back(word);
  }
  return words;
}

std::string plan_text(const std::string& binary, const std::filesystem::path& scene_file,
                      const SweepGrid& grid, const std::filesystem::path& runs_dir) {
  std::string text;
  for (const SweepRun& run : grid.runs) {
    const std::vector<std::string> words = {binary,
                                            "run",
                                            scene_file.string(),
                                            "--solver",
                                            to_text(run.spec),
                                            "-o",
                                            (runs_dir / run.spec.label).string(),
                                            "-q"};
    for (std::size_t k = 0; k < words.size(); ++k) text += (k ? " " : "") + shell_quote(words[k]);
    text += "\n";
  }
  return text;
}

// ---- Outputs ----

namespace {

nlohmann::json json_number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json figures_json(const ErrorFigures& f) {
  nlohmann::json out = nlohmann::json::object();
  for (ErrorMeasure m : kAllMeasures) out[measure_name(m)] = json_number(f.value(m));
  return out;
}

// A value of `measure` in its unit, without the unit (tables).
std::string shown(ErrorMeasure measure, double value) {
  return std::isfinite(value) ? format("%.4g", value * measure_scale(measure)) : "-";
}

// A table heading: "rms_mean (mm)", "drape_last (%)".
std::string heading(ErrorMeasure measure, const char* suffix = "") {
  return std::string(measure_name(measure)) + suffix + " (" + measure_unit(measure) + ")";
}

// The discrepancy columns of the printed table (the HTML page shows every measure).
constexpr ErrorMeasure kDiscrepancyColumns[] = {
    ErrorMeasure::rms_mean, ErrorMeasure::rms_last, ErrorMeasure::chamfer_last,
    ErrorMeasure::centre_height, ErrorMeasure::drape_last};

std::string shown_order(double order) { return std::isfinite(order) ? format("%.2f", order) : "-"; }

const char* kOrderMethod =
    "least-squares slope of ln(error) against ln(dt) over the ladder's rungs with a finite "
    "positive error; rung-to-rung orders ln(e_i/e_i+1)/ln(n_i+1/n_i) give its range";

std::string order_rule_text() {
  std::vector<std::string_view> fallback;
  for (ErrorMeasure m : kFallbackMeasures) fallback.push_back(measure_name(m));
  return format(
      "A family enters the verdict on a measure only when (1) its reference converged on it "
      "(halving the reference's step moves it by at most %g x the family's smallest error) and "
      "(2) the measure converges along its ladder: the observed order p (%s) is within %g of "
      "the integrator's expected order, or, over at least %d rungs, p >= %g and the error falls "
      "at every rung (positive and consistent). Families that fail either are left out, and "
      "the verdict line says which and why. Without --measure, when the default measure does "
      "not qualify both a mycloth and a Bullet family, the verdict takes the first "
      "fold-insensitive measure (%s) that does, or, when the default qualifies no mycloth "
      "family, the first that qualifies one; it says so. A threshold given with --error keeps "
      "the measures of its unit.",
      kConvergedFraction, kOrderMethod, kOrderTolerance, kConsistentRungs, kPositiveOrder,
      join(fallback).c_str());
}

std::string phase_text(const RunPhases& ph, double fps) {
  const std::pair<const char*, FrameRange> named[] = {
      {"fall", ph.fall}, {"impact", ph.impact}, {"settling", ph.settling}, {"rest", ph.rest}};
  std::string text;
  for (const auto& [name, range] : named) {
    if (!text.empty()) text += ", ";
    text += range.empty() ? std::string(name) + " none"
                          : format("%s to %.3f s", name, (range.end - 1) / fps);
  }
  return text;
}

WorkPrecisionPlot plot_of(const SweepResult& result) {
  const ErrorMeasure measure = result.verdict.measure;
  WorkPrecisionPlot plot;
  plot.title = "Work-precision on " + result.scene_name + ": " + measure_description(measure) +
               " to the own converged run";
  plot.x_label = "cost: wall seconds per simulated second (one thread)";
  plot.y_label = std::string("error (") + measure_unit(measure) + ")";
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    WorkPrecisionCurve curve;
    curve.name = result.families[f].name;
    curve.dashed = result.families[f].bullet;
    for (const SweepPoint& p : result.points) {
      if (p.family != static_cast<int>(f)) continue;
      curve.points.push_back(
          {p.cost, p.errors.value(measure), p.failed, p.pareto,
           p.label + format(": %.3g s/s, ", p.cost) + with_unit(measure, p.errors.value(measure))});
    }
    plot.curves.push_back(std::move(curve));
  }
  return plot;
}

}  // namespace

std::string sweep_csv(const SweepResult& result) {
  std::vector<std::string> header = {"family",          "solver", "label",  "spec",
                                     "steps_per_frame", "dt",     "status", "failure"};
  for (ErrorMeasure m : kAllMeasures) header.push_back(measure_name(m));
  for (ErrorMeasure m : kAllMeasures) header.push_back(std::string("order_") + measure_name(m));
  for (const char* name : {"repeats", "cost", "us_per_step", "ns_per_vertex_step", "pareto"})
    header.push_back(name);
  std::string csv = csv_row(header);
  for (const SweepPoint& p : result.points) {
    const SweepFamily& family = result.families[p.family];
    RunSpec spec = family.base;
    spec.options.emplace_back(family.steps_option, p.steps);
    spec.label = p.label;
    std::vector<std::string> row = {family.name,
                                    family.base.solver,
                                    p.label,
                                    to_text(spec),
                                    std::to_string(p.steps),
                                    format_double(1.0 / (result.frames_per_second * p.steps)),
                                    p.failed ? "failed" : "ok",
                                    p.failure};
    for (ErrorMeasure m : kAllMeasures) row.push_back(csv_number(p.errors.value(m)));
    for (ErrorMeasure m : kAllMeasures) row.push_back(csv_number(p.order.value(m)));
    for (const std::string& v :
         {std::to_string(p.repeats), csv_number(p.cost), csv_number(p.us_per_step),
          csv_number(p.ns_per_vertex_step), std::string(p.pareto ? "1" : "0")})
      row.push_back(v);
    csv += csv_row(row);
  }
  return csv;
}

nlohmann::json sweep_json(const SweepResult& result) {
  nlohmann::json families = nlohmann::json::array();
  for (const SweepFamily& f : result.families) {
    families.push_back({{"name", f.name},
                        {"solver", f.base.solver},
                        {"spec", to_text(f.base)},
                        {"steps_option", f.steps_option},
                        {"ladder", f.ladder},
                        {"reference_steps", f.reference_steps},
                        {"check_steps", f.check_steps},
                        {"expected_order", f.expected_order},
                        {"bullet", f.bullet}});
  }
  nlohmann::json points = nlohmann::json::array();
  for (const SweepPoint& p : result.points) {
    points.push_back({{"family", result.families[p.family].name},
                      {"label", p.label},
                      {"steps_per_frame", p.steps},
                      {"status", p.failed ? "failed" : "ok"},
                      {"failure", p.failure},
                      {"error", figures_json(p.errors)},
                      {"observed_order", figures_json(p.order)},
                      {"repeats", p.repeats},
                      {"cost_seconds_per_simulated_second", json_number(p.cost)},
                      {"microseconds_per_step", json_number(p.us_per_step)},
                      {"nanoseconds_per_vertex_step", json_number(p.ns_per_vertex_step)},
                      {"pareto", p.pareto}});
  }
  const auto range_json = [&](const FrameRange& r) {
    if (r.empty()) return nlohmann::json(nullptr);
    return nlohmann::json{{"first_frame", r.begin},
                          {"last_frame", r.end - 1},
                          {"end_time", (r.end - 1) / result.frames_per_second}};
  };
  nlohmann::json references = nlohmann::json::array();
  for (const SweepReference& r : result.references) {
    nlohmann::json converged;
    for (ErrorMeasure m : kAllMeasures) converged[measure_name(m)] = r.converged(m);
    references.push_back({{"family", result.families[r.family].name},
                          {"label", r.label},
                          {"steps_per_frame", r.steps},
                          {"status", r.failed ? "failed" : "ok"},
                          {"failure", r.failure},
                          {"check_steps_per_frame", r.check_steps},
                          {"change_from_check", figures_json(r.change)},
                          {"smallest_error_of_ladder", figures_json(r.smallest)},
                          {"converged", converged},
                          {"phases",
                           {{"fall", range_json(r.phases.fall)},
                            {"impact", range_json(r.phases.impact)},
                            {"settling", range_json(r.phases.settling)},
                            {"rest", range_json(r.phases.rest)}}},
                          {"cost_seconds_per_simulated_second", json_number(r.cost)}});
  }
  nlohmann::json orders = nlohmann::json::array();
  for (const FamilyOrders& fo : result.orders) {
    nlohmann::json measures = nlohmann::json::object();
    for (ErrorMeasure m : kAllMeasures) {
      const MeasureOrder& o = fo.of(m);
      measures[measure_name(m)] = {{"order", json_number(o.order)},
                                   {"lowest_rung_order", json_number(o.lowest)},
                                   {"highest_rung_order", json_number(o.highest)},
                                   {"rungs", o.rungs},
                                   {"converges", o.converges},
                                   {"why", o.why}};
    }
    orders.push_back({{"family", result.families[fo.family].name},
                      {"expected_order", fo.expected_order},
                      {"measures", measures}});
  }
  nlohmann::json discrepancies = nlohmann::json::array();
  for (const SweepDiscrepancy& d : result.discrepancies) {
    discrepancies.push_back({{"a", result.families[d.a].name},
                             {"b", result.families[d.b].name},
                             {"figures", figures_json(d.figures)}});
  }
  nlohmann::json used = nlohmann::json::array();
  for (int f : result.verdict.families_used) used.push_back(result.families[f].name);
  nlohmann::json same = nlohmann::json::array();
  for (const SameModel& s : result.same) {
    nlohmann::json ratios = nlohmann::json::array();
    for (std::size_t i = 0; i < s.steps.size(); ++i) {
      ratios.push_back({{"steps_per_frame", s.steps[i]},
                        {"bullet_cost_over_mycloth_cost", json_number(s.ratio[i])},
                        {"rms_mean_difference", json_number(s.error_gap[i])}});
    }
    same.push_back({{"mycloth", result.families[s.mycloth].name},
                    {"bullet", result.families[s.bullet].name},
                    {"reference_discrepancy_rms_mean", json_number(s.discrepancy)},
                    {"fraction_of_smaller_error", json_number(s.fraction)},
                    {"rule_fraction", kSameModelFraction},
                    {"rungs", ratios},
                    {"text", same_model_text(result, s)}});
  }
  return {
      {"scene", result.scene_name},
      {"collected", result.collected},
      {"vertices", result.vertices},
      {"frames_per_second", result.frames_per_second},
      {"measure", measure_name(result.settings.measure)},
      {"measure_given", result.settings.measure_given},
      {"reference_factor", result.settings.reference_factor},
      {"repeats", result.settings.repeats},
      {"converged_fraction", kConvergedFraction},
      {"order_method", kOrderMethod},
      {"verdict_rule", order_rule_text()},
      {"stability_rule",
       "failed when a run breaks a stability rule of docs/stability.md (non-finite, energy, "
       "strain, escape, penetration; the scene's stability section) or its solver stops"},
      {"families", families},
      {"points", points},
      {"references", references},
      {"observed_orders", orders},
      {"discrepancies", discrepancies},
      {"same_model", same},
      {"verdict",
       {{"text", result.verdict.text},
        {"measure", measure_name(result.verdict.measure)},
        {"measure_automatic", result.verdict.measure_automatic},
        {"threshold", json_number(result.verdict.threshold)},
        {"threshold_shown",
         json_number(result.verdict.threshold * measure_scale(result.verdict.measure))},
        {"unit_shown", measure_unit(result.verdict.measure)},
        {"threshold_given", result.verdict.threshold_given},
        {"families_used", used},
        {"left_out", result.verdict.left_out},
        {"fastest", result.verdict.fastest >= 0
                        ? nlohmann::json(result.points[result.verdict.fastest].label)
                        : nlohmann::json(nullptr)},
        {"fastest_other", result.verdict.fastest_other >= 0
                              ? nlohmann::json(result.points[result.verdict.fastest_other].label)
                              : nlohmann::json(nullptr)},
        {"ratio", json_number(result.verdict.ratio)},
        {"notes", result.verdict.notes}}}};
}

std::string sweep_table(const SweepResult& result) {
  const ErrorMeasure vm = result.verdict.measure;
  std::string text = format("%-36s %5s", "configuration", "steps");
  for (ErrorMeasure m : kAllMeasures) text += format(" %9.9s", measure_name(m));
  text += format(" %6s %9s\n", "order", "s/sim s");
  for (const SweepPoint& p : result.points) {
    text += format("%-36s %5d", p.label.c_str(), p.steps);
    for (ErrorMeasure m : kAllMeasures) text += format(" %9s", shown(m, p.errors.value(m)).c_str());
    text += format(" %6s %9.4g %s%s\n", shown_order(p.order.value(vm)).c_str(), p.cost,
                   p.pareto ? "front" : "", p.failed ? ("FAILED: " + p.failure).c_str() : "");
  }
  text += std::string(
              "errors in mm (drape_last in percentage points) against each family's own "
              "reference; order: from the "
              "previous rung, on the ") +
          measure_name(vm) + "\n";
  text += std::string("observed order per family (") + kOrderMethod +
          "; * converges along the ladder):\n";
  text += format("  %-34s %3s", "family", "exp");
  for (ErrorMeasure m : kAllMeasures) text += format(" %9.9s", measure_name(m));
  text += "\n";
  for (const FamilyOrders& fo : result.orders) {
    text += format("  %-34s %3d", result.families[fo.family].name.c_str(), fo.expected_order);
    for (ErrorMeasure m : kAllMeasures) {
      const MeasureOrder& o = fo.of(m);
      text += format(" %9s", (shown_order(o.order) + (o.converges ? "*" : " ")).c_str());
    }
    text += "\n";
  }
  text += "references (change when the step is doubled) and the phases of their runs:\n";
  for (const SweepReference& r : result.references) {
    text += format("  %-34s %5d", r.label.c_str(), r.steps);
    for (ErrorMeasure m : kAllMeasures) text += format(" %9s", shown(m, r.change.value(m)).c_str());
    text += format(" %s\n", r.failed          ? ("FAILED: " + r.failure).c_str()
                            : r.converged(vm) ? "converged"
                                              : "NOT converged");
    if (!r.failed) text += "    phases: " + phase_text(r.phases, result.frames_per_second) + "\n";
  }
  text += "model discrepancy between references (a floor under any cross-solver gap):\n";
  text += format("  %-30s %-30s", "a", "b");
  for (ErrorMeasure m : kDiscrepancyColumns) text += format(" %10s", heading(m).c_str());
  text += "\n";
  for (const SweepDiscrepancy& d : result.discrepancies) {
    text += format("  %-30s %-30s", result.families[d.a].name.c_str(),
                   result.families[d.b].name.c_str());
    for (ErrorMeasure m : kDiscrepancyColumns)
      text += format(" %10s", shown(m, d.figures.value(m)).c_str());
    text += "\n";
  }
  for (const std::string& note : result.verdict.notes) text += "note: " + note + "\n";
  for (const SameModel& same : result.same)
    text += "same model: " + same_model_text(result, same) + "\n";
  text += result.verdict.text + "\n";
  return text;
}

std::string sweep_html(const SweepResult& result) {
  const ErrorMeasure vm = result.verdict.measure;
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>clothcmp sweep: " +
      html_escape(result.scene_name) +
      "</title><style>body{font-family:sans-serif;margin:2em;max-width:1200px}"
      "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;"
      "text-align:right}th{background:#eee}td.l{text-align:left}.failed{color:#c00}"
      ".front{font-weight:bold}td.conv{background:#dfd}</style></head><body>\n";
  html += "<h1>Speed against error on " + html_escape(result.scene_name) + "</h1>\n";
  html += "<p><b>" + html_escape(result.verdict.text) + "</b></p>\n";
  for (const std::string& note : result.verdict.notes)
    html += "<p>Note: " + html_escape(note) + "</p>\n";
  for (const SameModel& same : result.same)
    html += "<p><b>Same model:</b> " + html_escape(same_model_text(result, same)) + "</p>\n";
  html += "<p>Verdict rule: " + html_escape(order_rule_text()) + "</p>\n";
  html +=
      "<p>Error: distance of each run to its own family's converged reference (the same run "
      "at " +
      std::to_string(result.settings.reference_factor) +
      "x its finest ladder step count per frame). Measures: rms_mean (RMS vertex distance "
      "averaged over frames), rms_last (at the last frame), chamfer_last (Chamfer distance at "
      "the last frame, fold-insensitive), centre_height (|centre-of-mass height difference| "
      "averaged over frames, fold-insensitive), drape_last (|drape coefficient difference| at "
      "the last frame, in percentage points, fold-insensitive), rms_fall, rms_impact, "
      "rms_settling, rms_rest "
      "(RMS vertex distance at the last frame of each phase of the reference run, from its "
      "kinetic energy and contact; - where the phase does not exist). The plot and the front "
      "use the verdict's measure, " +
      std::string(measure_name(vm)) + ". Cost: wall seconds per simulated second, one thread, " +
      (result.collected ? std::string("from each run's summary (one run each)")
                        : "median of " + std::to_string(result.settings.repeats) + " runs") +
      ". The Pareto front is ringed; failed runs are red crosses along the top edge. " +
      "Stability: a run is failed when it breaks a stability rule of docs/stability.md "
      "(non-finite, energy, strain, escape, penetration) or its solver stops." +
      "</p>\n";
  html += work_precision_svg(plot_of(result));
  html += "<h2>Configurations</h2>\n<table><tr><th>configuration</th><th>steps/frame</th>";
  for (ErrorMeasure m : kAllMeasures) html += "<th>" + heading(m) + "</th>";
  html += std::string("<th>order (") + measure_name(vm) +
          ", from the previous rung)</th><th>s per sim s</th><th>ns/vertex/step</th>"
          "<th>status</th></tr>\n";
  for (const SweepPoint& p : result.points) {
    html += std::string("<tr") + (p.pareto ? " class=\"front\"" : "") + "><td class=\"l\">" +
            html_escape(p.label) + "</td><td>" + std::to_string(p.steps) + "</td>";
    for (ErrorMeasure m : kAllMeasures) html += "<td>" + shown(m, p.errors.value(m)) + "</td>";
    html += "<td>" + shown_order(p.order.value(vm)) + "</td><td>" + format("%.4g", p.cost) +
            "</td><td>" + format("%.4g", p.ns_per_vertex_step) + "</td><td class=\"l" +
            (p.failed ? " failed" : "") + "\">" +
            (p.failed   ? "failed: " + html_escape(p.failure)
             : p.pareto ? "Pareto front"
                        : "ok") +
            "</td></tr>\n";
  }
  html += "</table>\n<h2>Observed order of convergence</h2>\n<p>Per family and measure: " +
          html_escape(kOrderMethod) +
          ". Shaded: the measure converges along the ladder by the rule above (hover for "
          "why).</p>\n<table><tr><th>family</th><th>expected order</th>";
  for (ErrorMeasure m : kAllMeasures) html += std::string("<th>") + measure_name(m) + "</th>";
  html += "</tr>\n";
  for (const FamilyOrders& fo : result.orders) {
    html += "<tr><td class=\"l\">" + html_escape(result.families[fo.family].name) + "</td><td>" +
            std::to_string(fo.expected_order) + "</td>";
    for (ErrorMeasure m : kAllMeasures) {
      const MeasureOrder& o = fo.of(m);
      html += std::string("<td") + (o.converges ? " class=\"conv\"" : "") + " title=\"" +
              html_escape(o.why) + "\">" + shown_order(o.order) +
              (std::isfinite(o.lowest) && o.rungs > 2
                   ? " (" + shown_order(o.lowest) + " to " + shown_order(o.highest) + ")"
                   : "") +
              "</td>";
    }
    html += "</tr>\n";
  }
  html +=
      "</table>\n<h2>References</h2>\n<p>Each reference against the same run at twice its "
      "step (the check run): for a first-order method this is about the reference's own "
      "error. Converged: the change is at most " +
      format("%g", kConvergedFraction) +
      " x the family's smallest error shown. Phases: of the reference run, from its kinetic "
      "energy and contact.</p>\n<table><tr><th>reference</th><th>steps/frame</th><th>check "
      "steps</th>";
  for (ErrorMeasure m : kAllMeasures) html += "<th>" + heading(m, " change") + "</th>";
  html += std::string("<th>converged (") + measure_name(vm) + ")</th><th>phases</th></tr>\n";
  for (const SweepReference& r : result.references) {
    html += "<tr><td class=\"l\">" + html_escape(r.label) + "</td><td>" + std::to_string(r.steps) +
            "</td><td>" + std::to_string(r.check_steps) + "</td>";
    for (ErrorMeasure m : kAllMeasures) html += "<td>" + shown(m, r.change.value(m)) + "</td>";
    html += std::string("<td class=\"l\">") +
            (r.failed          ? "failed: " + html_escape(r.failure)
             : r.converged(vm) ? "yes"
                               : "no") +
            "</td><td class=\"l\">" +
            (r.failed ? "" : html_escape(phase_text(r.phases, result.frames_per_second))) +
            "</td></tr>\n";
  }
  html +=
      "</table>\n<h2>Model discrepancy</h2>\n<p>Distance between the families' converged "
      "references: the model difference, a floor under the cross-solver difference at any "
      "step.</p>\n<table><tr><th>a</th><th>b</th>";
  for (ErrorMeasure m : kAllMeasures) html += "<th>" + heading(m) + "</th>";
  html += "</tr>\n";
  for (const SweepDiscrepancy& d : result.discrepancies) {
    html += "<tr><td class=\"l\">" + html_escape(result.families[d.a].name) +
            "</td><td class=\"l\">" + html_escape(result.families[d.b].name) + "</td>";
    for (ErrorMeasure m : kAllMeasures) html += "<td>" + shown(m, d.figures.value(m)) + "</td>";
    html += "</tr>\n";
  }
  html += "</table>\n</body></html>\n";
  return html;
}

render::Image sweep_image(const SweepResult& result) {
  return work_precision_image(plot_of(result));
}

}  // namespace clothcmp
