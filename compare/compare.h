#pragma once
// `clothcmp compare`: several solvers on one scene, sampled at the same frame times,
// every figure of ../shared/notes/comparison-method.md per frame and pair, written as
// metrics.csv and summary.json.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/run.h"
#include "core/metrics.h"
#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {

// One solver's run kept in memory: the record and the state at every output frame.
struct SampledRun {
  RunRecord record;
  std::vector<std::vector<Vec3>> positions;   // [frame][vertex], m
  std::vector<std::vector<Vec3>> velocities;  // [frame][vertex], m/s
};

struct PreparedRun;

// Throws BadInput unless every run simulates the same mesh at the same frame times as
// the first (scene overrides may change stiffness, colliders..., not the grid).
void check_comparable(const std::vector<PreparedRun>& runs);

// Runs every prepared run, in parallel on up to `threads` threads (each run is
// single-threaded and deterministic, so the result does not depend on `threads`).
// Throws BadInput before anything runs for a run that cannot be built or whose step does
// not divide the frame interval.
std::vector<SampledRun> run_solvers(const std::vector<PreparedRun>& runs, int threads,
                                    bool progress);

// A run saved by `clothcmp run` (all frames, velocities present), read back. Throws
// BadInput for a directory that is not a complete run of this model.
SampledRun load_run(const std::filesystem::path& run_dir, const Model& model);

// Figures of run `b` against run `a` at every frame both reached.
struct PairSeries {
  std::string a, b;                   // run labels
  std::vector<std::int64_t> frames;   // frame indices
  std::vector<double> times;          // s
  std::vector<PairMetrics> metrics;   // one per frame
};
// runs[0] against every other run, frames spread over up to `threads` threads. Each
// frame indexes runs[0]'s surface once for all pairs. The result does not depend on
// `threads`: every figure is a pure function of its frame's states.
std::vector<PairSeries> compare_runs(const Model& model, const std::vector<SampledRun>& runs,
                                     int threads);

// metrics.csv: one row per frame and pair.
std::string metrics_csv(const std::vector<PairSeries>& pairs);

// summary.json: per pair the last frame's figures and each figure's maximum over time
// with its frame; per run its solver, settings, wall time and status.
nlohmann::json compare_summary(const SceneDef& scene, const Model& model,
                               const std::vector<SampledRun>& runs,
                               const std::vector<PairSeries>& pairs);

// The short table printed at the end of `clothcmp compare`.
std::string summary_table(const std::vector<SampledRun>& runs,
                          const std::vector<PairSeries>& pairs);

}  // namespace clothcmp
