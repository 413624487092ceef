#include "compare/run/run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "compare/figures/figures.h"
#include "compare/run/output_dir.h"
#include "compare/run/progress.h"
#include "compare/run/run_dir.h"
#include "compare/run/solvers.h"
#include "core/file_set.h"
#include "core/run_files.h"
#include "core/timing.h"

namespace clothcmp {

int steps_per_output_frame(const SceneDef& scene, const Model& model, const Solver& solver) {
  const int steps = steps_in_interval(model.frame_interval, solver.dt());
  if (steps == 0) {
    throw SceneError(scene.source + ": " + solver.name() + " step " + format_double(solver.dt()) +
                     " s: expected a step that divides the frame "
                     "interval " +
                     format_double(model.frame_interval) + " s");
  }
  return steps;
}

namespace {

// A solver's own failure, named by rule like the monitor's.
Failure solver_failure(const Solver& solver, std::int64_t steps) {
  Failure failure = solver.failure();
  if (failure.rule.empty()) {
    failure.rule = failure.reason.find("non-finite") != std::string::npos ? "non_finite" : "solver";
  }
  if (failure.step < 0) failure.step = steps;
  return failure;
}

// The obj/frame_NNNN.obj files in `obj_dir` (an older run's --obj-sequence).
std::vector<std::filesystem::path> sequence_objs(const std::filesystem::path& obj_dir) {
  std::vector<std::filesystem::path> objs;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(obj_dir, error)) {
    const std::string name = entry.path().filename().string();
    const std::size_t digits = name.size() - std::min(name.size(), sizeof "frame_.obj" - 1);
    const bool numbered = digits > 0 && name.starts_with("frame_") && name.ends_with(".obj") &&
                          name.find_first_not_of("0123456789", 6) == 6 + digits;
    if (numbered) objs.push_back(entry.path());
  }
  return objs;
}

}  // namespace

RunRecord simulate(const SceneDef& scene, const Model& model, Solver& solver,
                   const SimulateOptions& options) {
  const int steps_per_frame = steps_per_output_frame(scene, model, solver);
  RunRecord run;
  run.label = options.label.empty() ? solver.name() : options.label;
  run.solver = solver.name();
  run.settings = solver.settings();
  run.warnings = solver.warnings();
  run.samples.reserve(model.frame_count + 1);
  std::vector<Vec3> velocities(model.vertex_count());
  StabilityMonitor monitor(model, scene.stability);
  StateRing ring(scene.stability.forensic_states);
  const int check_every = scene.stability.check_every_steps;

  const auto stop = [&](const Failure& failure) {
    run.failure = failure;
    const std::span<const Vec3> positions = solver.positions();
    solver.velocities(velocities);
    const bool again = !ring.states().empty() && ring.states().back().frame == run.steps;
    if (!again) ring.push(run.steps, solver.time(), positions, velocities);
  };
  // Checks the current state; false when it broke a rule (the run stops there).
  const auto check = [&](const Energies* frame_energies) {
    const std::span<const Vec3> positions = solver.positions();
    if (frame_energies == nullptr) solver.velocities(velocities);
    ring.push(run.steps, solver.time(), positions, velocities);
    const Failure failure =
        monitor.check(solver.time(), run.steps, positions, velocities, frame_energies);
    if (failure.failed) run.failure = failure;
    return !failure.failed;
  };
  // Records the current state as an output frame; velocities are already the state's.
  const auto record = [&](std::int64_t frame, const Energies& frame_energies) {
    const std::span<const Vec3> positions = solver.positions();
    run.samples.push_back({frame, solver.time(), frame_energies, state_figures(model, positions)});
    if (options.observer) options.observer(frame, solver.time(), positions, velocities);
  };

  ProgressBar bar(run.label, model.frame_count, options.progress);
  solver.velocities(velocities);
  record(0, energies(model, solver.positions(), velocities));
  monitor.start(solver.positions(), velocities);
  ring.push(0, solver.time(), solver.positions(), velocities);
  double stepping = 0.0;
  for (std::int64_t frame = 1; frame <= model.frame_count && !run.failure.failed; ++frame) {
    auto start = std::chrono::steady_clock::now();
    for (int s = 0; s < steps_per_frame; ++s) {
      solver.step();
      ++run.steps;
      if (solver.failure().failed) {
        stop(solver_failure(solver, run.steps));
        break;
      }
      // Checks between frames are not timed as stepping either.
      if (check_every > 0 && run.steps % check_every == 0 && s + 1 < steps_per_frame) {
        stepping += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const bool ok = check(nullptr);
        start = std::chrono::steady_clock::now();
        if (!ok) break;
      }
    }
    stepping += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (run.failure.failed) break;
    const std::span<const Vec3> positions = solver.positions();
    solver.velocities(velocities);
    const Energies frame_energies = energies(model, positions, velocities);
    if (!check(&frame_energies)) break;
    record(frame, frame_energies);
    bar.update(frame);
  }
  bar.finish();
  run.wall_seconds = stepping;
  run.counters = solver.counters();
  run.bounds = monitor.bounds();
  run.tunnelling = monitor.tunnelling();
  run.peak_strain = monitor.peak_strain();
  run.peak_strain_time = monitor.peak_strain_time();
  if (run.failure.failed) run.forensics.assign(ring.states().begin(), ring.states().end());
  return run;
}

bool FrameSelection::contains(std::int64_t frame, std::int64_t last_frame) const {
  if (all) return true;
  if (last && frame == last_frame) return true;
  for (std::int64_t f : frames) {
    if (f == frame) return true;
  }
  return false;
}

FrameSelection parse_frame_selection(const std::vector<std::string>& values,
                                     std::int64_t last_frame) {
  FrameSelection selection;
  if (values.empty()) return selection;
  selection.all = false;
  for (const std::string& value : values) {
    if (value == "all") {
      selection.all = true;
    } else if (value == "last") {
      selection.last = true;
    } else {
      std::size_t used = 0;
      long long frame = -1;
      try {
        frame = std::stoll(value, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != value.size() || frame < 0 || frame > last_frame) {
        throw BadInput("--frames: expected all, last or a frame number in [0, " +
                       std::to_string(last_frame) + "], got \"" + value + "\"");
      }
      selection.frames.push_back(frame);
    }
  }
  return selection;
}

std::string frames_csv(const RunRecord& run) {
  const std::vector<RunColumn> columns = run_columns(RunView::record);
  std::vector<std::string> fields = {"frame", "time"};
  for (const RunColumn& column : columns) fields.push_back(column.name);
  std::string text = csv_row(fields);
  const double initial_total = run.samples.empty() ? 0.0 : run.samples.front().energies.total();
  for (const FrameSample& s : run.samples) {
    const RunFrame frame{s.energies, initial_total, &s.figures, nullptr};
    fields = {std::to_string(s.frame), format_double(s.time)};
    for (const RunColumn& column : columns) {
      fields.push_back(format_value(column.row->text, column.value(frame)));
    }
    text += csv_row(fields);
  }
  return text;
}

RunSummary record_summary(const RunRecord& record, const RunSpec& spec) {
  RunSummary summary;
  summary.add({SummaryKey::label, SummaryKey::solver, SummaryKey::spec, SummaryKey::scene_overrides,
               SummaryKey::settings, SummaryKey::status});
  summary.label = record.label;
  summary.solver = record.solver;
  summary.spec = record.spec;
  summary.scene_overrides = spec.scene_patch;
  summary.settings = record.settings;
  summary.failure = record.failure;
  return summary;
}

nlohmann::json failure_json(const Failure& failure) {
  if (!failure.failed) return nullptr;
  return {{"time", failure.time},  {"step", failure.step},     {"vertex", failure.vertex},
          {"rule", failure.rule},  {"reason", failure.reason}, {"value", failure.value},
          {"bound", failure.bound}};
}

nlohmann::json tunnelling_json(const TunnellingSummary& tunnelling) {
  nlohmann::json first = nlohmann::json::array();
  for (const TunnelEvent& e : tunnelling.first) {
    first.push_back({{"collider", e.collider},
                     {"time", e.time},
                     {"step", e.step},
                     {"triangle", e.triangle},
                     {"vertex", e.vertex},
                     {"how", e.how}});
  }
  return {{"tunnelled", tunnelling.events > 0}, {"events", tunnelling.events}, {"first", first}};
}

void add_forensics(FileSet& files, const std::filesystem::path& dir, const Model& model,
                   const RunRecord& run) {
  const std::filesystem::path path = dir / "forensics.bin";
  if (!run.failure.failed || run.forensics.empty()) {
    files.remove_on_commit(path);  // an older run's, not this one's
    return;
  }
  StatesWriter lead_up(files.add(path), model.vertex_count(), true);
  for (const StoredFrame& s : run.forensics)
    lead_up.append(s.frame, s.time, s.positions, s.velocities);
  lead_up.finish();
}

std::string failure_line(const RunRecord& run) {
  const Failure& f = run.failure;
  std::string where = f.vertex >= 0 ? ", vertex " + std::to_string(f.vertex) : "";
  return format_text("%s stopped at t = %.6f s (step %lld), rule %s%s: %s", run.label.c_str(),
                     f.time, static_cast<long long>(f.step), f.rule.c_str(), where.c_str(),
                     f.reason.c_str());
}

std::vector<std::string> notice_lines(const RunRecord& run) {
  std::vector<std::string> lines;
  for (const std::string& warning : run.warnings) lines.push_back(run.label + ": " + warning);
  for (const TunnelEvent& e : run.tunnelling.first) {
    lines.push_back(format_text("%s: tunnelled through %s first at t = %.6f s (step %lld): %s",
                                run.label.c_str(), e.collider.c_str(), e.time,
                                static_cast<long long>(e.step), e.how.c_str()));
  }
  return lines;
}

nlohmann::json stability_json(const RunRecord& run) {
  const StabilityBounds& b = run.bounds;
  return {{"bounds",
           {{"energy_tolerance_J", b.energy_tolerance},
            {"energy_scale_J", b.energy_scale},
            {"max_strain", b.max_strain},
            {"overstretch_strain", b.overstretch_strain},
            {"max_penetration_m", b.max_penetration},
            {"escape_margin_m", b.escape_margin},
            {"scene_size_m", b.scene_size}}},
          {"peak_strain", run.peak_strain},
          {"peak_strain_time", run.peak_strain_time},
          {"over_stretched", run.peak_strain > b.overstretch_strain},
          {"tunnelling", tunnelling_json(run.tunnelling)},
          {"solver_warnings", run.warnings}};
}

namespace {

// What a run directory holds besides the run itself: its last frame, the frames stored
// in states.bin, whether forensics.bin was written, and what identifies states.bin.
struct StoredRun {
  std::int64_t last_frame = 0;
  std::int64_t frames_stored = 0;
  bool forensics = false;
  StatesIdentity states;
};

// summary.json of a run directory (docs/run-files.md).
std::string run_summary(const PreparedRun& prepared, const RunRecord& run,
                        const std::filesystem::path& dir, const StoredRun& stored) {
  namespace fs = std::filesystem;
  const SceneDef& scene = prepared.scene;
  const Model& model = *prepared.model;
  const FrameSample& final_sample = run.samples.back();
  // The scene as seen from the run directory, so that `render RUN` finds it from anywhere.
  std::error_code error;
  const fs::path scene_from_run =
      scene.source.empty()
          ? fs::path()
          : fs::relative(fs::absolute(scene.source, error), fs::absolute(dir, error), error);
  RunSummary summary = record_summary(run, prepared.spec);
  summary.keys.set();  // a run's summary holds every key
  summary.scene = scene_from_run.empty() ? scene.source : scene_from_run.string();
  summary.counters = run.counters;
  summary.vertices = model.vertex_count();
  summary.frames_stored = stored.frames_stored;
  summary.states_file = stored.states;  // pairs the summary with this states.bin
  summary.steps = run.steps;
  summary.simulated_seconds = final_sample.time;
  summary.wall_seconds = run.wall_seconds;
  summary.microseconds_per_step = run.steps > 0 ? 1e6 * run.wall_seconds / run.steps : 0.0;
  if (stored.forensics) {
    summary.forensics =
        SavedForensics{"forensics.bin", static_cast<std::int64_t>(run.forensics.size())};
  }
  // What people and scripts read; no command reads it back.
  const nlohmann::json unread = {
      {"options", prepared.options_json()},
      {"springs", model.springs.size()},
      {"triangles", model.triangles.size()},
      {"frames_per_second", 1.0 / model.frame_interval},
      {"frames", stored.last_frame},
      {"stability", stability_json(run)},
      {"final",
       {{"kinetic", final_sample.energies.kinetic},
        {"gravitational", final_sample.energies.gravitational},
        {"elastic", final_sample.energies.elastic},
        {"total", final_sample.energies.total()},
        {"min_height", final_sample.figures.min_height},
        {"max_strain", final_sample.figures.max_strain},
        {"max_penetration", final_sample.figures.max_penetration}}},
      {"files", {{"states", "states.bin"}, {"frames", "frames.csv"}, {"final_mesh", "final.obj"}}},
  };
  return summary_text(summary, unread);
}

}  // namespace

RunRecord run_command(const PreparedRun& prepared, Solver& solver,
                      const RunCommandOptions& options) {
  namespace fs = std::filesystem;
  const SceneDef& scene = prepared.scene;
  const Model& model = *prepared.model;
  const fs::path& dir = options.output_dir;
  fs::create_directories(dir);
  if (options.obj_sequence) output_subdirectory(dir, "obj");

  // Every file is written under a temporary name and all are renamed into place together,
  // summary.json last, when all are written; a failed write throws, naming the file, and
  // leaves the older run's files as they were. An older run's files this one does not
  // write (obj/ frames, forensics.bin) go with the commit.
  FileSet files;
  for (const fs::path& old : sequence_objs(dir / "obj")) files.remove_on_commit(old);
  StatesWriter states(files.add(dir / "states.bin"), model.vertex_count(), true);
  std::int64_t stored = 0;
  std::vector<Vec3> last_positions = model.initial_positions;
  std::vector<Vec3> last_velocities(model.vertex_count(), Vec3::Zero());
  SimulateOptions simulate_options;
  simulate_options.label = prepared.label();
  simulate_options.progress = options.progress;
  simulate_options.observer = [&](std::int64_t frame, double time, std::span<const Vec3> x,
                                  std::span<const Vec3> v) {
    if (options.frames.contains(frame, model.frame_count)) {
      states.append(frame, time, x, v);
      ++stored;
    }
    if (options.obj_sequence) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04lld.obj", static_cast<long long>(frame));
      files.add(dir / "obj" / name, mesh_obj(model, x));
    }
    last_positions.assign(x.begin(), x.end());
    last_velocities.assign(v.begin(), v.end());
  };
  RunRecord run = simulate(scene, model, solver, simulate_options);
  run.spec = to_text(prepared.spec);
  const std::int64_t last_frame = run.samples.empty() ? 0 : run.samples.back().frame;
  // `last` means the last frame reached, also when the run stopped early.
  if (run.failure.failed && options.frames.last && !options.frames.contains(last_frame, -1)) {
    states.append(last_frame, run.samples.back().time, last_positions, last_velocities);
    ++stored;
  }

  states.finish();
  const bool forensics = run.failure.failed && !run.forensics.empty();
  add_forensics(files, dir, model, run);
  files.add(dir / "frames.csv", frames_csv(run));
  files.add(dir / "final.obj", mesh_obj(model, last_positions));

  files.add(dir / "summary.json",
            run_summary(prepared, run, dir, {last_frame, stored, forensics, states.identity()}));
  files.commit();
  if (!options.obj_sequence && fs::is_directory(dir / "obj")) {
    std::error_code not_empty;  // holds files of someone else's: kept
    fs::remove(dir / "obj", not_empty);
  }
  return run;
}

}  // namespace clothcmp
