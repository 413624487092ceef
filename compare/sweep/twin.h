#pragma once
// A Bullet family's reference through its twin (docs/sweep.md, "Bullet's reference through
// its twin"): mycloth-matched runs bullet-deformable's discrete model about 18x cheaper, so
// its reference can go reference_factor times finer than Bullet's. It stands for Bullet's
// when, at Bullet's finest step, the twin's run is within kTwinFraction
// (compare/verdict/refinement.h, compare's twin rule) of the twin's own error there.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/sweep/errors.h"
#include "compare/sweep/grid.h"
#include "compare/sweep/outcome.h"
#include "core/model.h"

namespace clothcmp {

struct SweepTwin {
  int bullet = -1, mycloth = -1;             // families
  int steps = 0;                             // the Bullet family's finest (its reference_steps)
  ErrorFigures gap;                          // the Bullet run against the twin's, both at `steps`
  ErrorFigures self_difference;              // the twin's run at `steps` against its reference
  double fraction = ErrorFigures::kUnknown;  // gap / self_difference, rms_mean
  // fraction <= kTwinFraction: the twin's reference is the Bullet family's.
  bool follows = false;
};

// One per Bullet family with a twin (SweepFamily::twin), from the grid's twin-check runs.
std::vector<SweepTwin> sweep_twins(const SweepGrid& grid, const std::vector<RunOutcome>& outcomes,
                                   const Model& model);

struct SweepResult;
// One line: whether the twin follows, by how much, and whose reference the Bullet family
// takes.
std::string twin_summary(const SweepResult& result, const SweepTwin& twin);
nlohmann::json twins_json(const SweepResult& result);  // sweep.json's "twins"

}  // namespace clothcmp
