#pragma once
// `clothcmp compare`: several solvers on one scene, sampled at the same frame times,
// every figure of docs/metrics.md per frame and pair, written as
// metrics.csv and summary.json.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "compare/figures/figures.h"
#include "compare/run/run.h"
#include "core/frame_store.h"
#include "core/metrics.h"
#include "core/model.h"
#include "core/scene.h"
#include "core/shape_figures.h"

namespace clothcmp {

// One solver's run: the record in memory and the state at every output frame in
// scratch files (core/frame_store.h), read back a frame at a time.
struct SampledRun {
  RunRecord record;
  // The run's own model when its scene overrides differ from the reference's (its
  // energies and strains are measured with its own springs); null: the reference model.
  std::shared_ptr<const Model> model;
  FrameStore positions;   // [frame][vertex], m
  FrameStore velocities;  // [frame][vertex], m/s
};

struct PreparedRun;
struct RunSummary;

// Throws BadInput unless every run simulates the same mesh at the same frame times as
// the first (scene overrides may change stiffness, colliders..., not the grid).
void check_comparable(const std::vector<PreparedRun>& runs);

// Runs every prepared run, in parallel on up to `threads` threads (each run is
// single-threaded and deterministic, so the result does not depend on `threads`).
// Throws BadInput before anything runs for a run that cannot be built or whose step does
// not divide the frame interval.
// `factory` builds each run's solver (empty: make_solver of compare/run/solvers.h); tests
// change a solver's physics through it without any product code knowing.
using SolverFactory = std::function<std::unique_ptr<Solver>(const PreparedRun&)>;
std::vector<SampledRun> run_solvers(const std::vector<PreparedRun>& runs, int threads,
                                    bool progress, const SolverFactory& factory = {});

// A run saved by `clothcmp run` (all frames, velocities present), read back. Throws
// BadInput for a directory that is not a complete run of this model.
SampledRun load_run(const std::filesystem::path& run_dir, const Model& model);
// The same with its summary already read (read_run_summary of compare/run/run_dir.h),
// which must hold the solver and the status.
SampledRun load_run(const std::filesystem::path& run_dir, const RunSummary& summary,
                    const Model& model);

// A run's phases (fall, impact, settling, rest: run_phases of core/shape_figures.h on its
// kinetic energy and its contact with every collider), those it has, in that order.
// `state(k)` is the run's comparison state at frame k of `times`.
struct NamedPhase {
  const char* name;
  FrameRange range;  // frame indices of `times`
};
std::vector<NamedPhase> state_phases(std::span<const double> times,
                                     const std::function<const StateMetrics&(std::size_t)>& state);

// Figures of run `b` against run `a` at every frame both reached.
struct PairSeries {
  std::string a, b;                  // run labels
  std::vector<std::int64_t> frames;  // frame indices
  std::vector<double> times;         // s
  std::vector<PairMetrics> metrics;  // one per frame
};
// runs[0] against every other run, frames spread over up to `threads` threads. Each
// frame indexes runs[0]'s surface once for all pairs. The result does not depend on
// `threads`: every figure is a pure function of its frame's states.
std::vector<PairSeries> compare_runs(const Model& model, const std::vector<SampledRun>& runs,
                                     int threads);

// Frame index k of a pair as the metrics columns read it (with both runs' initial total
// energy, for the relative differences).
PairFrame pair_frame(const PairSeries& series, std::size_t k);

// The metrics.csv columns of these pairs (compare/figures/figures.h), laid out for the colliders
// and spring kinds their states were measured with; empty when no pair has a frame.
std::vector<MetricsColumn> metrics_columns(const std::vector<PairSeries>& pairs);

// metrics.csv: one row per frame and pair, frame, time, a and b then metrics_columns().
// Fields holding a comma, a quote or a line break are quoted (RFC 4180).
std::string metrics_csv(const std::vector<PairSeries>& pairs);

// One figure of a pair over its frames: the last frame's value and the maximum over time
// (the first frame of the maximum; NaN frames are skipped unless every frame is NaN).
struct FigureExtent {
  double last = 0.0;
  double max = 0.0;
  std::int64_t max_frame = 0;
};
// One extent per column, in the columns' order; summary.json and the report's tables.
std::vector<FigureExtent> figure_extents(const PairSeries& series,
                                         const std::vector<MetricsColumn>& columns);

// summary.json: per pair the last frame's figures and each figure's maximum over time
// with its frame and unit (every metrics column but the indices); per run its solver,
// settings, wall time and status.
nlohmann::json compare_summary(const SceneDef& scene, const Model& model,
                               const std::vector<SampledRun>& runs,
                               const std::vector<PairSeries>& pairs);

// The short table printed at the end of `clothcmp compare`: each run's headline figures
// at its last frame, each pair's shown figures at its last frame (compare/figures/figures.h).
std::string summary_table(const std::vector<SampledRun>& runs,
                          const std::vector<PairSeries>& pairs);

}  // namespace clothcmp
