#pragma once
// `clothcmp compare` in one call: a scene's runs simulated (with their step refinements and
// --matched's runs) or read back from run directories, compared with the first, and written
// as metrics.csv, refinement.csv, summary.json, report.html and the pictures.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/comparison/pictures.h"
#include "compare/run/resources.h"
#include "compare/verdict/matched.h"
#include "compare/verdict/refinement.h"
#include "compare/verdict/tolerance.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"

namespace clothcmp {

struct CompareRequest {
  SceneDef scene;
  std::vector<RunSpec> runs;  // to simulate, the first the one the others are compared with
  std::vector<std::filesystem::path> saved_runs;  // or, when given: run directories to read
  std::filesystem::path output_dir;
  int threads = 1;         // runs at once
  int refine = -1;         // levels of a run without refine=N; -1: the scene's compare.refine
  bool no_refine = false;  // no refinement, whatever the runs ask for
  // The matched model's runs (compare/verdict/matched.h) go with every simulated
  // comparison that has a bullet-deformable run, unless no_matched; `matched` asks for
  // them explicitly (bad input without a bullet-deformable run).
  bool matched = false;
  bool no_matched = false;
  // With the matched runs, bullet-deformable's error bar comes from its twin, the matched
  // run refined in its place (RunRefinement::twin), unless no_twin: then Bullet refines.
  bool no_twin = false;
  bool pictures = true;
  PictureOptions picture_options;  // frames empty: the scene's compare.frames
  bool progress = false;
  ResourceLimits limits;
};

struct CompareOutcome {
  std::shared_ptr<const Model> model;     // the first run's
  std::vector<SampledRun> runs;           // the runs compared, the first the reference
  std::vector<PairSeries> pairs;          // runs[0] against each other run
  std::vector<RunRefinement> refinement;  // empty when nothing was refined
  MatchedReport matched;                  // empty without the matched runs
  FigureTolerances tolerances;            // what an informative agreement needs, per figure
  std::vector<std::string> warnings;
  // failure_line of every run that failed: compared runs first, then refinements and
  // matched runs (a failure at a smaller step is trouble the error bars cannot hide).
  std::vector<std::string> failures;
  // What the terminal shows: the conclusion per pair, the summary table, the verdict,
  // warnings and notes, and "wrote DIR".
  std::string text;
};

// Holds the output directory's lock (compare/run/output_dir.h) from the moment the input
// has been checked until the outputs are written. Throws BadInput before anything runs or
// is written for bad input: fewer than two runs,
// runs that cannot be compared, --matched without a bullet-deformable run, picture frames
// out of range, a comparison larger than the limits.
CompareOutcome compare_scene(const CompareRequest& request);

}  // namespace clothcmp
