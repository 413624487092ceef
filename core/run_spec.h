#pragma once
// A run is a named specification: which solver, with which options, on which variant of
// the scene. Every command takes RunSpecs; the label names the run in its directory, its
// summary and every table, plot legend and CSV row.
//
// Command-line form (one per run, runs separated by commas):
//   SOLVER[:KEY=VALUE]...   (a VALUE may hold ":" inside a JSON string, array or object)
//   mycloth:integrator=implicit_euler:steps_per_frame=3
//   bullet-deformable:substeps_per_frame=120:label=deformable-fine
//   mycloth:/cloth/ks=50000          a KEY starting with / overrides that scene value
//   mycloth:refine=2                 compare's step refinement levels for this run
// VALUE is read as JSON when it parses (3, 0.5, true, "text", [1, 2, 3]), else as text.
// Scene form: "compare": {"runs": [ "mycloth:integrator=xpbd", {"solver": "mycloth",
//   "label": "stiff", "options": {"integrator": "implicit_euler"},
//   "scene": {"cloth": {"ks": 50000}}} ]}   ("scene" is a JSON merge patch, RFC 7386).
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace clothcmp {

struct RunSpec {
  std::string label;   // empty until resolved: then the given label or the automatic one
  std::string solver;  // registry name, e.g. "mycloth"
  std::vector<std::pair<std::string, nlohmann::json>> options;  // in the order given
  nlohmann::json scene_patch = nlohmann::json::object();        // merge patch on the scene
  std::string origin;  // where it was written, for messages: "--solvers" or "FILE: /compare/runs/1"
  // How many times `compare` reruns this run with its step halved for its error bars
  // (compare/verdict/refinement.h); -1: the command's default (--refine or the scene's).
  int refine = -1;
};

// The most refinement levels a run may ask for: each level doubles its cost.
inline constexpr int kMaxRefineLevels = 6;
// A refinement level count read from user text or JSON; throws BadInput naming `where`
// unless it is an integer from 0 to kMaxRefineLevels.
int refine_levels(const nlohmann::json& value, const std::string& where);

// Splits at each `separator` outside JSON strings, arrays and objects (runs at ',', a run's
// parts at ':').
std::vector<std::string> split_outside_json(const std::string& text, char separator);

// Parses one command-line form. Throws BadInput naming `origin`.
RunSpec parse_run_spec(const std::string& text, const std::string& origin);

// Parses one entry of a scene's compare.runs (a string in command-line form or an object).
// Throws BadInput naming `origin`.
RunSpec run_spec_from_json(const nlohmann::json& entry, const std::string& origin);

// The label a spec gets when none is given: the solver, then its options and scene
// overrides as KEY=VALUE joined by ':' (a scene path's '/' written as '.').
std::string automatic_label(const RunSpec& spec);

// The spec in command-line form (reads back to the same spec); label= only when the label
// is not the automatic one.
std::string to_text(const RunSpec& spec);

// True when `label` is usable as a run's name and directory: 1 to 120 characters of
// A-Z a-z 0-9 . _ - + = and not starting with '.' or '-' (automatic labels also hold ':').
bool valid_label(const std::string& label);

}  // namespace clothcmp
