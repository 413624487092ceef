#pragma once
// What a sweep found: per configuration its cost, its error against its own family's
// reference and its stability; per family its reference and observed orders; between
// families the discrepancy of their references; the verdict (docs/sweep.md).
#include <string>
#include <vector>

#include "compare/sweep/errors.h"
#include "compare/sweep/grid.h"
#include "compare/sweep/orders.h"
#include "compare/sweep/same_model.h"
#include "compare/sweep/settings.h"
#include "compare/sweep/twin.h"
#include "compare/sweep/verdict.h"
#include "core/shape_figures.h"

namespace clothcmp {

// One configuration of a ladder, as the tables show it.
struct SweepPoint {
  int run = 0;  // index into the grid's runs
  int family = 0;
  int steps = 0;
  std::string label;
  bool failed = false;
  std::string failure;
  ErrorFigures errors;              // NaN when failed
  ErrorFigures order;               // observed order from the previous rung (NaN for the first)
  double cost = 0.0;                // wall s per simulated s, median over repeats
  double us_per_step = 0.0;         // median
  double ns_per_vertex_step = 0.0;  // median
  int repeats = 0;
  bool pareto = false;
};

// A reference converged enough for the errors shown: halving its step moves it by at most
// this fraction of the family's smallest error.
inline constexpr double kConvergedFraction = 0.2;

// A family's converged run and how much it moved from the check run (step doubled).
struct SweepReference {
  int family = 0;
  int steps = 0;
  std::string label;
  bool failed = false;
  std::string failure;
  int check_steps = 0;
  ErrorFigures change;    // check run against the reference: an upper estimate of its error
  ErrorFigures smallest;  // the smallest error of the family's ladder, per measure
  double cost = 0.0;      // wall s per simulated s (one run)
  RunPhases phases;       // of the reference run: where the rms_<phase> figures are taken
  // The family whose reference run this is: its twin's (compare/sweep/twin.h), or -1 for
  // its own.
  int twin = -1;
  // change <= kConvergedFraction x smallest for the measure.
  bool converged(ErrorMeasure measure) const;
};

// Two families' references against each other: the model discrepancy (a floor under any
// cross-solver difference at finite steps).
struct SweepDiscrepancy {
  int a = 0, b = 0;  // families
  ErrorFigures figures;
};

struct SweepResult {
  std::string scene_name;
  SweepSettings settings;
  std::vector<SweepFamily> families;
  std::vector<SweepPoint> points;
  std::vector<SweepReference> references;
  std::vector<FamilyOrders> orders;  // one per family (family_orders)
  std::vector<SweepDiscrepancy> discrepancies;
  std::vector<SameModel> same;   // same_models(): pairs that follow one discrete motion
  std::vector<SweepTwin> twins;  // Bullet families whose reference is their twin's
  SweepVerdict verdict;
  bool collected = false;  // from run directories (costs from one run each)
  int vertices = 0;
  double frames_per_second = 90.0;
};

// The reference of `family`, or null.
const SweepReference* reference_of(const SweepResult& result, int family);
// The twin check of Bullet family `family`, or null when it has no twin.
const SweepTwin* twin_of(const SweepResult& result, int family);

}  // namespace clothcmp
