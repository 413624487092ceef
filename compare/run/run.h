#pragma once
// Running one solver on one scene: stepping to every output frame time, measuring each
// frame with the shared energy functions, and writing a run directory.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "compare/run/run_dir.h"
#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"
#include "core/solver.h"
#include "core/stability.h"

namespace clothcmp {

class FileSet;

// Figures of one output frame.
struct FrameSample {
  std::int64_t frame = 0;
  double time = 0.0;  // s
  Energies energies;
  StateFigures figures;
};

struct RunRecord {
  std::string label;   // the run's name (RunSpec label): every table, CSV row and legend
  std::string solver;  // registry name
  std::string spec;    // the RunSpec in command-line form
  nlohmann::json settings;
  nlohmann::json counters;             // the solver's work counters at the end
  std::vector<FrameSample> samples;    // frame 0 (initial state) first
  Failure failure;                     // failed = the run stopped early (by which rule)
  StabilityBounds bounds;              // what the stability rules held the run to
  TunnellingSummary tunnelling;        // the cloth went through a collider (run goes on)
  double peak_strain = 0.0;            // over every stability check
  double peak_strain_time = 0.0;       // s
  std::vector<StoredFrame> forensics;  // on failure: the last checked states, frame = step
  std::vector<std::string> warnings;   // the solver's own, said once
  double wall_seconds = 0.0;           // stepping only, not measuring or writing
  std::int64_t steps = 0;
};

// Steps of `solver` per output frame; throws SceneError (naming the scene file) when
// its step does not divide the frame interval.
int steps_per_output_frame(const SceneDef& scene, const Model& model, const Solver& solver);

struct PreparedRun;

// Called at each output frame (frame 0 included) with the positions and velocities.
using FrameObserver =
    std::function<void(std::int64_t frame, double time, std::span<const Vec3> positions,
                       std::span<const Vec3> velocities)>;

struct SimulateOptions {
  std::string label;      // the run's name, for the record and the progress bar
  bool progress = false;  // draw a progress bar on standard error
  FrameObserver observer;
};

// Runs `solver` to the scene's last frame, or until it reports a failure or breaks a
// stability rule of core/stability.h, checked every scene.stability.check_every_steps
// steps and at every output frame.
RunRecord simulate(const SceneDef& scene, const Model& model, Solver& solver,
                   const SimulateOptions& options);

// Which frames `clothcmp run` stores in states.bin.
struct FrameSelection {
  bool all = true;
  bool last = false;
  std::vector<std::int64_t> frames;  // explicit frame indices
  bool contains(std::int64_t frame, std::int64_t last_frame) const;
};
// Parses --frames values ("all", "last" or frame numbers); throws BadInput.
FrameSelection parse_frame_selection(const std::vector<std::string>& values,
                                     std::int64_t last_frame);

struct RunCommandOptions {
  std::filesystem::path output_dir;
  FrameSelection frames;
  bool obj_sequence = false;
  bool progress = false;
};

// `clothcmp run`: simulates and writes states.bin, frames.csv, final.obj (and
// obj/frame_NNNN.obj), forensics.bin if the run failed and summary.json into output_dir,
// together: all under temporary names, renamed into place (summary.json last) once all
// are written, an older run's obj/ frames and forensics.bin that this run does not write
// removed. A failed write throws std::runtime_error naming the file and why, and leaves
// the older files as they were.
RunRecord run_command(const PreparedRun& run, Solver& solver, const RunCommandOptions& options);

// The summary keys every run directory shares, from the record: label, solver, spec,
// scene overrides, settings, status and failure. Writers add their own keys.
RunSummary record_summary(const RunRecord& record, const RunSpec& spec);

// summary.json's "failure" (null when the run did not fail) and "stability" objects.
nlohmann::json failure_json(const Failure& failure);
nlohmann::json tunnelling_json(const TunnellingSummary& tunnelling);
nlohmann::json stability_json(const RunRecord& run);

// Adds forensics.bin in `dir` (states.bin format, frame = step), a failed run's lead-up, to
// `files`; when the run did not fail, an older one is removed at the commit instead.
void add_forensics(FileSet& files, const std::filesystem::path& dir, const Model& model,
                   const RunRecord& run);

// "LABEL stopped at t = T s (step N), rule RULE: REASON", the line a failed run reports.
std::string failure_line(const RunRecord& run);
// One line per collider the run went through, and one per solver warning; empty if none.
std::vector<std::string> notice_lines(const RunRecord& run);

// The frames.csv text of a run: frame, time, then the run figures of a run's record
// (run_columns(RunView::record) of compare/figures/figures.h).
std::string frames_csv(const RunRecord& run);

}  // namespace clothcmp
