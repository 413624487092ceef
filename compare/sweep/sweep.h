#pragma once
// `clothcmp sweep`: speed against error (docs/sweep.md; the error figures in docs/metrics.md,
// "Error against a converged run"). A grid of runs, one family per solver and fixed options
// over a ladder of steps per frame; each family's converged reference is the same run at a
// step several times finer than its finest. Per configuration: its cost, its error against
// its own family's reference, its stability; between families: the discrepancy of their
// references. The Pareto front of cost against error and a one-line verdict come from
// these, as pure functions.
//
// What a caller needs, in the order a sweep uses it:
//   settings.h    the scene's `sweep` section and the settings
//   grid.h        families, ladders and the runs of the grid
//   execute.h     running the grid, or collecting a plan's run directories
//   assemble.h    the result (result.h) from the runs' outcomes
//   outputs.h     sweep.csv, sweep.json, sweep.html, sweep.png and the printed tables
// and the parts of the result: measure.h, errors.h, orders.h, same_model.h, verdict.h,
// pareto.h. `--plan`'s shell lines are plan.h, for the callers that write plans.
#include "compare/sweep/assemble.h"
#include "compare/sweep/errors.h"
#include "compare/sweep/execute.h"
#include "compare/sweep/grid.h"
#include "compare/sweep/measure.h"
#include "compare/sweep/orders.h"
#include "compare/sweep/outcome.h"
#include "compare/sweep/outputs.h"
#include "compare/sweep/pareto.h"
#include "compare/sweep/result.h"
#include "compare/sweep/same_model.h"
#include "compare/sweep/settings.h"
#include "compare/sweep/twin.h"
#include "compare/sweep/verdict.h"
