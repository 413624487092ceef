#pragma once
// `clothcmp stability`: every hard case with every solver and integrator, run in parallel
// through simulate() and its rules (core/stability.h), and one verdict per run: stable,
// blew up (rule, time, vertex), tunnelled, over-stretched, not at rest. The table is
// written as CSV, JSON and an HTML page in the report's style.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/run/run.h"
#include "compare/run/solvers.h"
#include "core/scene.h"

namespace clothcmp {

// One scene of the suite, named by its file stem.
struct SuiteCase {
  std::string name;
  std::string path;
  SceneDef scene;
};
// Loads every scene (a directory stands for its *.json, in name order); throws SceneError
// for the first bad one and BadInput when there is none.
std::vector<SuiteCase> load_suite_cases(const std::vector<std::string>& paths);

// The suite's runs when none are given: each solver's stability_runs in registry order
// (SolverEntry): mycloth's four integrators at the scene's step and implicit_euler at one
// step per frame (1/90 s), then both Bullet paths.
std::vector<RunSpec> default_suite_runs();

struct SuiteRow {
  std::string case_name;
  std::string comment;  // the case's own, what it stresses
  std::string label;
  std::string solver;
  std::string spec;
  // blew up (a rule stopped it), solver failed, tunnelled, over-stretched (above the
  // report bound), not at rest, stable: the first that applies, in that order.
  std::string verdict;
  std::vector<std::string> flags;  // every one that applies after the first
  std::string detail;              // one line: the rule and where, or what was seen
  Failure failure;
  TunnellingSummary tunnelling;
  double peak_strain = 0.0;
  double overstretch_strain = 0.0;
  double simulated_seconds = 0.0;  // reached
  double duration = 0.0;           // the case's
  std::int64_t steps = 0;
  double wall_seconds = 0.0;  // the whole run (stepping, checks and measuring)
  std::vector<std::string> warnings;
  std::string forensics;  // run directory with forensics.bin, when written
};

struct SuiteResult {
  std::vector<SuiteRow> rows;  // by case, then by run, in the order given
  double wall_seconds = 0.0;   // the whole suite (each case's: the sum of its rows')
  int threads = 1;
};

struct SuiteOptions {
  int threads = 1;
  bool progress = false;
  // Where failed runs' lead-ups go (<dir>/runs/<case>/<label>/); empty: not written.
  std::filesystem::path output_dir;
};

// Builds every run first (a bad spec or step is refused before anything runs), then runs
// them on the threads, dearest first. The verdicts do not depend on the thread count.
SuiteResult run_suite(const std::vector<SuiteCase>& cases, const std::vector<RunSpec>& runs,
                      const SuiteOptions& options);

// The verdict of one finished run (pure).
SuiteRow suite_row(const SuiteCase& suite_case, const PreparedRun& run, const RunRecord& record);

std::string suite_table(const SuiteResult& result);  // for the terminal
std::string suite_csv(const SuiteResult& result);
nlohmann::json suite_json(const SuiteResult& result);
std::string suite_html(const SuiteResult& result);

}  // namespace clothcmp
