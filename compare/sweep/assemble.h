#pragma once
// The sweep's result from the outcomes of its grid's runs: tables, observed orders,
// same-model pairs, verdict and Pareto front.
#include <vector>

#include "compare/sweep/grid.h"
#include "compare/sweep/outcome.h"
#include "compare/sweep/result.h"
#include "compare/sweep/settings.h"
#include "core/model.h"

namespace clothcmp {

// Tables, front and verdict from the outcomes (one per grid run). Pure apart from the
// surface distances of the discrepancies.
SweepResult assemble_sweep(const SweepScene& scene, const SweepGrid& grid,
                           const SweepSettings& settings, std::vector<RunOutcome>& outcomes,
                           const Model& model, bool collected);

}  // namespace clothcmp
