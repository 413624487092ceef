#pragma once
// Running a sweep's grid in process, or reading back the run directories of its plan
// (docs/sweep.md, "Runs in parallel" and "Beyond one machine").
#include <filesystem>
#include <vector>

#include "compare/sweep/grid.h"
#include "compare/sweep/outcome.h"
#include "core/scene.h"

namespace clothcmp {

// Runs the grid in process: references first, then every ladder configuration `repeats`
// times and every check and twin run once, on up to `threads` threads, one run per thread.
// Errors do not depend on `threads`, costs do.
std::vector<RunOutcome> run_sweep(const SceneDef& scene, const SweepGrid& grid, int repeats,
                                  int threads, bool progress);

// Reads back the run directories of a plan (each DIR a run directory or a directory of
// them): one outcome per grid run, matched by label; costs from each summary's
// microseconds_per_step. Throws BadInput (one line naming the file) for a missing,
// duplicated or mismatched run, or a malformed file.
std::vector<RunOutcome> collect_sweep(const SceneDef& scene, const SweepGrid& grid,
                                      const std::vector<std::filesystem::path>& dirs);

}  // namespace clothcmp
