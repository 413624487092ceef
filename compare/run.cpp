#include "compare/run.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "compare/figures.h"
#include "compare/progress.h"
#include "compare/solvers.h"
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

int first_non_finite(std::span<const Vec3> positions) {
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!positions[i].allFinite()) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

RunRecord simulate(const SceneDef& scene, const Model& model, Solver& solver,
                   const SimulateOptions& options) {
  const int steps_per_frame = steps_per_output_frame(scene, model, solver);
  RunRecord run;
  run.label = options.label.empty() ? solver.name() : options.label;
  run.solver = solver.name();
  run.settings = solver.settings();
  run.samples.reserve(model.frame_count + 1);
  std::vector<Vec3> velocities(model.vertex_count());

  const auto record = [&](std::int64_t frame) {
    const std::span<const Vec3> positions = solver.positions();
    solver.velocities(velocities);
    run.samples.push_back({frame, solver.time(), energies(model, positions, velocities),
                           state_figures(model, positions)});
    if (options.observer) options.observer(frame, solver.time(), positions, velocities);
  };

  ProgressBar bar(run.label, model.frame_count, options.progress);
  record(0);
  double stepping = 0.0;
  for (std::int64_t frame = 1; frame <= model.frame_count; ++frame) {
    const auto start = std::chrono::steady_clock::now();
    for (int s = 0; s < steps_per_frame && !solver.failure().failed; ++s) {
      solver.step();
      ++run.steps;
    }
    stepping += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (solver.failure().failed) {
      run.failure = solver.failure();
      break;
    }
    if (const int bad = first_non_finite(solver.positions()); bad >= 0) {
      run.failure = {true, solver.time(), bad, "non-finite position"};
      break;
    }
    record(frame);
    bar.update(frame);
  }
  bar.finish();
  run.wall_seconds = stepping;
  run.counters = solver.counters();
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

namespace {

nlohmann::json failure_json(const Failure& failure) {
  if (!failure.failed) return nullptr;
  return {{"time", failure.time}, {"vertex", failure.vertex}, {"reason", failure.reason}};
}

}  // namespace

RunRecord run_command(const PreparedRun& prepared, Solver& solver,
                      const RunCommandOptions& options) {
  namespace fs = std::filesystem;
  const SceneDef& scene = prepared.scene;
  const Model& model = *prepared.model;
  const fs::path& dir = options.output_dir;
  fs::create_directories(dir);
  if (options.obj_sequence) fs::create_directories(dir / "obj");

  StatesWriter states(dir / "states.bin", model.vertex_count(), true);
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
      write_file_atomically(dir / "obj" / name, mesh_obj(model, x));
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

  write_file_atomically(dir / "frames.csv", frames_csv(run));
  write_file_atomically(dir / "final.obj", mesh_obj(model, last_positions));
  states.commit();

  const FrameSample& final_sample = run.samples.back();
  nlohmann::json summary = {
      {"scene", scene.source},
      {"label", run.label},
      {"solver", run.solver},
      {"spec", run.spec},
      {"scene_overrides", prepared.spec.scene_patch},
      {"options", prepared.options_json()},
      {"settings", run.settings},
      {"counters", run.counters},
      {"vertices", model.vertex_count()},
      {"springs", model.springs.size()},
      {"triangles", model.triangles.size()},
      {"frames_per_second", 1.0 / model.frame_interval},
      {"frames", last_frame},
      {"frames_stored", stored},
      {"steps", run.steps},
      {"simulated_seconds", final_sample.time},
      {"status", run.failure.failed ? "failed" : "ok"},
      {"failure", failure_json(run.failure)},
      {"final",
       {{"kinetic", final_sample.energies.kinetic},
        {"gravitational", final_sample.energies.gravitational},
        {"elastic", final_sample.energies.elastic},
        {"total", final_sample.energies.total()},
        {"min_height", final_sample.figures.min_height},
        {"max_strain", final_sample.figures.max_strain},
        {"max_penetration", final_sample.figures.max_penetration}}},
      {"wall_seconds", run.wall_seconds},
      {"microseconds_per_step", run.steps > 0 ? 1e6 * run.wall_seconds / run.steps : 0.0},
      {"files", {{"states", "states.bin"}, {"frames", "frames.csv"}, {"final_mesh", "final.obj"}}},
  };
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  return run;
}

}  // namespace clothcmp
