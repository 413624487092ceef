#pragma once
// The model terms the reduced regression set must see (issue 24, "Coverage by design"):
// for each, how a copy of its scene scales the term by a factor, and which failed checks
// name it. Shared by regress_coverage_test (each term at +1 % fails a check that names it)
// and regress_sensitivity (the smallest change each term needs to fail: docs/regress.md,
// "Coverage"), so that the table and its test are about the same changes.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_process.h"
#include "core/run_spec.h"

namespace regress_terms {

using nlohmann::json;
namespace fs = std::filesystem;

// One row of the table: a failed check counts for it when its owner is one of `owners`
// (empty: any) and, to name the term, its figure is one of `figures`.
struct Row {
  std::string name;  // "ks of mycloth-xpbd"
  std::vector<std::string> owners;
  std::vector<std::string> figures;
};

// A change of a scene's copy: the rows share one run of regress (a per-run change that
// moves only its own run: the runs of a scene do not interact).
struct Term {
  std::string scene;   // file stem under tests/regression
  std::string change;  // what is scaled, for the table
  std::function<void(json& scene, double factor)> apply;
  std::vector<Row> rows;
};

// The runs regress guards in a scene file: compare.regress.runs, else compare.runs.
inline json& regress_runs(json& scene) {
  json& regress = scene["compare"]["regress"];
  if (!regress.contains("runs")) regress["runs"] = scene["compare"]["runs"];
  return regress["runs"];
}

inline std::vector<std::string> run_labels(json scene) {
  std::vector<std::string> labels;
  for (const json& text : regress_runs(scene)) {
    clothcmp::RunSpec spec = clothcmp::parse_run_spec(text.get<std::string>(), "scene");
    labels.push_back(spec.label.empty() ? clothcmp::automatic_label(spec) : spec.label);
  }
  return labels;
}

// The scene's value at `pointer`, or `fallback` where the scene leaves it to the default.
inline double value_at(const json& scene, const std::string& pointer, double fallback) {
  const json::json_pointer at(pointer);
  return scene.contains(at) ? scene.at(at).get<double>() : fallback;
}

inline std::function<void(json&, double)> scale_value(std::string pointer, double fallback) {
  return [pointer, fallback](json& scene, double factor) {
    scene[json::json_pointer(pointer)] = value_at(scene, pointer, fallback) * factor;
  };
}

// The scene value at `pointer` scaled on the runs labelled `labels` only (a RunSpec scene
// override, each run keeping its label).
inline std::function<void(json&, double)> scale_on_runs(std::vector<std::string> labels,
                                                        std::string pointer, double fallback) {
  return [labels, pointer, fallback](json& scene, double factor) {
    const double scaled = value_at(scene, pointer, fallback) * factor;
    for (json& text : regress_runs(scene)) {
      clothcmp::RunSpec spec = clothcmp::parse_run_spec(text.get<std::string>(), "scene");
      if (spec.label.empty()) spec.label = clothcmp::automatic_label(spec);
      if (std::find(labels.begin(), labels.end(), spec.label) == labels.end()) continue;
      spec.scene_patch[json::json_pointer(pointer)] = scaled;
      text = clothcmp::to_text(spec);
    }
  };
}

// The plane's distance below `start` (m, the height the cloth starts from) scaled: how far
// the cloth falls before the plane holds it.
inline std::function<void(json&, double)> scale_plane_drop(double start) {
  return [start](json& scene, double factor) {
    json& y = scene["plane"]["point"][1];
    y = start - (start - y.get<double>()) * factor;
  };
}

// The pins moved by `factor - 1` of the grid spacing along x (cloth.pin_offset).
inline void move_pins(json& scene, double factor) {
  const double spacing = value_at(scene, "/cloth/width", 1.0) /
                         (value_at(scene, "/cloth/num_width_points", 50.0) - 1.0);
  scene["cloth"]["pin_offset"] = json::array({(factor - 1.0) * spacing, 0.0, 0.0});
}

inline const std::vector<std::string> kSeriesFigures = {
    "com_x",           "com_y",      "com_z", "kinetic", "elastic", "gravitational", "total",
    "max_penetration", "max_strain", "rms",   "max",     "chamfer", "centre_offset"};

// The scenes of the reduced set whose figures move with the springs (drape_plane_small's
// cloth falls flat: its springs never work).
inline const std::vector<std::string> kScenes = {"drape_sphere_small", "fold_plane_small",
                                                 "pinned_plane_small"};

inline std::vector<Term> coverage_terms(const fs::path& regression_dir) {
  const auto read_scene = [&regression_dir](const std::string& stem) {
    std::ifstream in(regression_dir / (stem + ".json"));
    return json::parse(in);
  };
  std::vector<Term> terms;
  const auto add = [&terms](std::string scene, std::string change,
                            std::function<void(json&, double)> apply, std::string row,
                            std::vector<std::string> owners, std::vector<std::string> figures) {
    terms.push_back({std::move(scene),
                     std::move(change),
                     std::move(apply),
                     {{std::move(row), std::move(owners), std::move(figures)}}});
  };
  const std::vector<std::string> springs = {"elastic", "max_strain"};
  const std::vector<std::string> motion = {"com_x", "com_y", "com_z", "kinetic"};
  const std::vector<std::string> height = {"com_y", "gravitational", "max_penetration"};
  for (const std::string& scene : kScenes) {
    add(scene, "/mycloth/structural_scale on run mycloth",
        scale_on_runs({"mycloth"}, "/mycloth/structural_scale", 1.0), "structural springs",
        {"mycloth"}, springs);
    add(scene, "/mycloth/shearing_scale on run mycloth",
        scale_on_runs({"mycloth"}, "/mycloth/shearing_scale", 1.0), "shearing springs", {"mycloth"},
        springs);
    add(scene, "/mycloth/bending_scale", scale_value("/mycloth/bending_scale", 0.2),
        "bending springs", {}, springs);
    add(scene, "/cloth/damping", scale_value("/cloth/damping", 0.2), "damping", {},
        {"kinetic", "total"});
    add(scene, "/mycloth/deformation_cap_ratio", scale_value("/mycloth/deformation_cap_ratio", 1.1),
        "deformation cap", {}, springs);
  }
  add("drape_sphere_small", "/sphere/radius", scale_value("/sphere/radius", 0.0), "sphere contact",
      {}, height);
  add("drape_sphere_small", "/sphere/friction", scale_value("/sphere/friction", 0.0),
      "sphere friction", {}, motion);
  // The vertical cloth starts with its lower edge at y = 0, the horizontal one at y = 1.
  add("fold_plane_small", "the plane's drop below the cloth's lower edge (-/plane/point/1)",
      scale_plane_drop(0.0), "plane contact", {}, height);
  add("pinned_plane_small", "the plane's drop below the cloth (1 - /plane/point/1)",
      scale_plane_drop(1.0), "plane contact", {}, height);
  for (const std::string scene : {"fold_plane_small", "pinned_plane_small"}) {
    add(scene, "/plane/friction", scale_value("/plane/friction", 0.0), "plane friction", {},
        motion);
  }
  add("fold_plane_small", "/cloth/thickness on run mycloth (self-collision)",
      scale_on_runs({"mycloth"}, "/cloth/thickness", 0.0095), "self-collision", {"mycloth"},
      {"com_x", "com_y", "com_z", "kinetic", "elastic", "max_strain"});
  add("pinned_plane_small", "pins moved by (factor - 1) x the spacing along x (/cloth/pin_offset)",
      move_pins, "pins", {}, {"elastic", "max_strain", "com_x"});
  // Every run's own ks at once: a run's own figures depend on its own spec only.
  for (const std::string& scene : kScenes) {
    const std::vector<std::string> labels = run_labels(read_scene(scene));
    Term term{scene, "/cloth/ks on each run", scale_on_runs(labels, "/cloth/ks", 5000.0), {}};
    for (const std::string& label : labels) term.rows.push_back({"ks of " + label, {label}, {}});
    terms.push_back(std::move(term));
  }
  return terms;
}

// A failed check of a JUnit file of regress: its owner (a run label or "A vs B"), figure
// and the first frame it failed at (-1 when the line names none: a hash, a status).
struct FailedCheck {
  std::string owner;
  std::string figure;
  long frame = -1;
};

inline std::vector<FailedCheck> failed_checks(const std::string& junit, const std::string& scene) {
  static const std::regex testcase(
      R"re(<testcase classname="([^"]*)" name="([^" ]*) \[[^\]]*\]"><failure message="([^"]*)")re");
  static const std::regex frame(R"(at frame (\d+))");
  std::vector<FailedCheck> out;
  for (auto it = std::sregex_iterator(junit.begin(), junit.end(), testcase);
       it != std::sregex_iterator(); ++it) {
    const std::string classname = (*it)[1];
    if (classname.rfind(scene + ".", 0) != 0) continue;
    FailedCheck check{classname.substr(scene.size() + 1), (*it)[2], -1};
    std::smatch at;
    const std::string message = (*it)[3];
    if (std::regex_search(message, at, frame)) check.frame = std::stol(at[1]);
    out.push_back(std::move(check));
  }
  return out;
}

inline bool owned_by(const FailedCheck& check, const Row& row) {
  return row.owners.empty() ||
         std::find(row.owners.begin(), row.owners.end(), check.owner) != row.owners.end();
}

inline bool names(const FailedCheck& check, const Row& row) {
  const std::vector<std::string>& figures = row.figures.empty() ? kSeriesFigures : row.figures;
  return owned_by(check, row) &&
         std::find(figures.begin(), figures.end(), check.figure) != figures.end();
}

// Runs `clothcmp regress` on a copy of the term's scene scaled by `factor` (in `work`,
// under the scene's own name so it is checked against its stored baseline); returns the
// failed checks of its JUnit file (every class, or only those of `tolerance`). Throws unless
// regress passed or failed checks.
inline std::vector<FailedCheck> regress_scaled(const std::string& clothcmp,
                                               const fs::path& source_dir, const Term& term,
                                               double factor, const fs::path& work, bool one_thread,
                                               const std::string& tolerance = "") {
  std::ifstream in(source_dir / "tests/regression" / (term.scene + ".json"));
  json scene = json::parse(in);
  term.apply(scene, factor);
  fs::create_directories(work / "scene");
  const fs::path copy = work / "scene" / (term.scene + ".json");
  cli_process::write_text(copy, scene.dump(2));
  const fs::path junit = work / "regress.xml";
  fs::remove(junit);
  std::vector<std::string> args = {"regress",
                                   copy.string(),
                                   "--baselines",
                                   (source_dir / "tests/baselines").string(),
                                   "-q",
                                   "-o",
                                   (work / "out").string(),
                                   "--junit",
                                   junit.string()};
  if (one_thread) args.insert(args.end(), {"--threads", "1"});
  if (!tolerance.empty()) args.insert(args.end(), {"--tolerance", tolerance});
  const cli_process::Result r = cli_process::run(clothcmp, args, work);
  if (r.exit_code != 0 && r.exit_code != 1) {
    std::ostringstream what;
    what << term.scene << ": " << term.change << " x " << factor << ": regress exited "
         << r.exit_code << ": " << r.err;
    throw std::runtime_error(what.str());
  }
  return failed_checks(cli_process::read_text(junit), term.scene);
}

}  // namespace regress_terms
