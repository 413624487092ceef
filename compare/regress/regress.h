#pragma once
// `clothcmp regress`: a scene measured now (compare/regress/baseline.h) checked figure by figure
// against its baseline, each figure by its tolerance class (core/scene.h ToleranceClass,
// docs/regress.md); what an update changes; the JUnit file; the picture of a failure; and
// the whole command in one call (run_regress).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "compare/regress/baseline.h"
#include "compare/run/resources.h"

namespace clothcmp {

// One check of one figure at one class.
struct FigureCheck {
  std::string scene;   // scene name
  std::string owner;   // run label, "A vs B", or the scene for the picture
  std::string figure;  // "elastic", "final_state", "status", "picture"
  ToleranceClass tolerance = ToleranceClass::measured;
  bool checked = true;  // false: report-only, or stricter than --tolerance allows
  bool pass = true;
  std::int64_t frame = -1;  // the first frame out of its band (-1: not a frame's figure)
  double time = 0.0;        // s
  double expected = 0.0, got = 0.0, lower = 0.0, upper = 0.0;
  std::string unit;
  std::string detail;  // why it failed, or what was compared
  // A series out of band (core/tube.h): why ("outside the band", "not finite", "run ends
  // at ..."), how many samples lie outside of how many compared, and the sample farthest
  // outside: its frame, and how far beyond the band it lies (in `unit`; +inf when
  // it is outside for another reason than its value). band_half_width is the band's value
  // tolerance, so deviation_in_bands() = worst_distance / band_half_width: 0.5 is half a
  // band's half-width beyond its edge (for tight: in tight levels, tight_relative x scale).
  std::string reason;
  std::size_t samples_outside = 0, samples = 0;
  std::int64_t worst_frame = -1;
  double worst_distance = 0.0;
  double band_half_width = 0.0;
  double deviation_in_bands() const;
  std::string name() const { return owner + "/" + figure; }
  bool failed() const { return checked && !pass; }
};

struct SceneCheck {
  std::string scene;
  std::vector<FigureCheck> checks;
  std::vector<std::string> notes;  // what the reader should know (other build, changed scene)
  std::vector<std::filesystem::path> pictures;  // written for failures
  std::size_t failures() const;
};

// The class of a figure: the scene's compare.regress.classes ("LABEL/figure" before
// "figure"), else its default: final_state exact, picture and status measured, every other
// figure tight.
ToleranceClass figure_class(const RegressDef& settings, const std::string& owner,
                            const std::string& figure);

// Checks `now` against `baseline` with `now`'s settings (the scene's classes and
// tolerances, which may have changed since the baseline). Checks of a class stricter than
// `strictest` are reported unchecked. Pure: no file is read or written.
SceneCheck check_against_baseline(const RegressResult& baseline, const RegressResult& now,
                                  ToleranceClass strictest = ToleranceClass::exact);

// The band of the measured class for one figure: max(2 x spread, tight level) in value
// (the spread of the checked build's class, spread_for_class), time_tolerance_frames frames
// in time.
double measured_band(const FigureSeries& baseline, const RegressDef& settings, double spread);

// The note that the scene file's bytes differ from those the baseline was made with
// (baseline_notes); compare/regress/failure_report.h prints it first.
inline constexpr const char* kSceneChangedNote =
    "the scene file changed since the baseline: failures expected";

// One line per failed check: scene, owner, figure, class, frame and time, expected, got,
// the band (the JUnit file's message). Empty when nothing failed. For people the terminal
// prints compare/regress/failure_report.h's failure_report: one line per figure.
std::vector<std::string> failure_lines(const SceneCheck& check);

// What an update changes, one line per figure that moved (by how much, where), one per
// changed hash, status or picture, and a line counting the unchanged ones.
std::vector<std::string> update_changes(const RegressResult& older, const RegressResult& newer);

// The same in one line, what `--update -q` prints: "drape_sphere: 12 figures moved, largest
// mycloth/elastic 3.1 % of its scale at frame 40; 2 hashes changed; picture changed", or
// "drape_sphere: nothing moved". `changes` is update_changes(older, newer), whose picture
// lines it counts (the picture is compared once, there).
std::string update_summary(const RegressResult& older, const RegressResult& newer,
                           const std::vector<std::string>& changes);

// JUnit XML: one testsuite per scene, one testcase per figure and class.
std::string junit_xml(const std::vector<SceneCheck>& scenes);

// A scene to check or update, and the name of its baseline directory.
struct RegressScene {
  std::string file;
  std::string name;
};
// The scene files with their names (each file's stem). Throws BadInput when two share a
// name: a baseline is kept per scene name.
std::vector<RegressScene> regress_scenes(const std::vector<std::string>& files);

// One scene done: what its update changed, or its check.
struct RegressSceneOutcome {
  std::string name;
  std::vector<std::string> changes;  // update: update_changes, or "NAME: new baseline"
  std::string summary;               // update: update_summary, or "NAME: new baseline"
  SceneCheck check;                  // check: every figure, the notes, pictures of failures
};

struct RegressRequest {
  std::vector<RegressScene> scenes;  // distinct names (regress_scenes)
  std::filesystem::path baselines;   // one directory per scene name
  bool update = false;               // rewrite the baselines instead of checking them
  bool remeasure = false;            // update: drop the spreads the baselines kept
  // Update: baseline directories made by other builds, whose differences set the bands.
  std::vector<std::filesystem::path> spread_from;
  ToleranceClass strictest = ToleranceClass::exact;  // stricter classes are not checked
  std::filesystem::path junit;                       // check: JUnit XML here ("" none)
  std::filesystem::path output_dir;  // check: pictures of failures and failures.html
  int threads = 1;
  bool progress = false;
  ResourceLimits limits;
  // Told as the work goes (each may be empty): a note before anything runs (a baseline
  // that cannot be read is replaced), and each scene as soon as it is done.
  std::function<void(const std::string& note)> on_note;
  std::function<void(const RegressSceneOutcome& scene)> on_scene;
};

struct RegressOutcome {
  std::vector<RegressSceneOutcome> scenes;
  Provenance commit;  // update: the commit the baselines record
  // Check: failed checks, checks made, checks not made (report-only or stricter than
  // `strictest`), scenes with a failed check.
  std::size_t failures = 0, checked = 0, unchecked = 0, failed_scenes = 0;
  std::filesystem::path failures_page;  // check: the page written of the failures ("" none)
};

// Checks every scene against its baseline (writing the pictures of failures with
// failures.html, compare/regress/failure_report.h, and the JUnit file), or updates the baselines.
// Everything that can be refused is refused before anything is simulated: BadInput for a scene that
// cannot be run or is too large for the limits, a baseline that cannot be read (on update: one of
// --spread-from), or, on update, baselines outside a git work tree with a commit.
RegressOutcome run_regress(const RegressRequest& request);

}  // namespace clothcmp
