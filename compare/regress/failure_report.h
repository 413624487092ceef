#pragma once
// A failed `clothcmp regress` check told to a person (docs/regress.md, "On a failure"):
// the terminal's lines grouped by run (or pair) and figure, one line per figure with its
// first frame out of band, its largest deviation in band widths and in the unit people are
// shown (mm, J, %), and the count; a summary per scene; the pictures of the runs whose own
// figures moved, at the first frame out of band; and failures.html, each failed curve
// plotted against its band beside those pictures.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "compare/regress/baseline.h"
#include "compare/regress/regress.h"

namespace clothcmp {

// The failures of one scene's check, one line per figure: the notes first (the scene file
// changed, first of all), then per owner (the runs, the pairs, all runs, in the checks'
// order) one line per figure, its failed classes merged, e.g.
//   drape_sphere_small: mycloth: elastic [tight, measured] out of band from frame 46
//   (t = 0.511 s): tight 20 of 68 samples outside, up to 3.1e+03 band widths (0.372 J beyond
//   the band) at frame 62; measured ...
// and a line per failed status, hash or picture. Empty when nothing failed.
std::vector<std::string> failure_report(const SceneCheck& check);

// One line of what failed in a scene, e.g. "drape_sphere_small: 3 figures of mycloth out of
// band, from frame 46; 4 of mycloth vs bullet-classic, from frame 40; 3 hashes; the
// picture". Empty when nothing failed.
std::string failure_summary(const SceneCheck& check);

// A run to picture: one whose own figures (or status) failed, at the first frame out of
// band among them; a pair's failure with neither run's own figures failing pictures the
// pair's first run (the solver under test, mycloth in the default runs). A final-state
// hash alone pictures nothing: the bits moved, not the cloth.
struct PictureOfRun {
  std::string run;
  std::int64_t first_failure = 0;  // the first frame out of band
  std::string why;                 // "elastic", "mycloth vs bullet-classic/rms"
};
std::vector<PictureOfRun> runs_to_picture(const SceneCheck& check);

// A failure picture, drawn and not yet written.
struct FailurePicture {
  std::string run;
  std::int64_t frame = 0;          // of both panels: the baseline's stored state
  std::int64_t first_failure = 0;  // the first frame out of band (frame <= it)
  std::string baseline_label;      // the first panel's: run, frame, whether before the failure
  std::string now_label;           // the second panel's: frame, what left its band from when
  std::filesystem::path file;      // DIR/<scene>-<run>-frame<F>.png
  std::string png;
};

// The picture of each run of runs_to_picture: baseline and now side by side at the
// baseline's last stored state at or before the first frame out of band (the baseline's
// label says so when they differ), the second panel coloured by the distance between them.
std::vector<FailurePicture> failure_pictures(const SceneCheck& check, const RegressResult& baseline,
                                             const MeasuredScene& now,
                                             const std::filesystem::path& dir);

// A scene's section of failures.html: its notes, a plot per failed figure (the baseline
// curve with its band, the curve now, the first frame out of band shaded on), its
// pictures.
std::string failures_section_html(const SceneCheck& check, const RegressResult& baseline,
                                  const RegressResult& now,
                                  const std::vector<FailurePicture>& pictures);

// What a check leaves for the output directory, written when every scene is done.
struct FailureFiles {
  std::vector<std::string> scenes;  // every scene checked: its older pictures go
  std::vector<FailurePicture> pictures;
  std::vector<std::string> sections;  // of the scenes that failed
};

// Writes the pictures and failures.html into `dir` as one set (core/file_set.h), removing
// the older pictures of the scenes checked; with no failure, writes nothing and removes
// an older failures.html and those pictures. Returns the page, or "" when none was written.
std::filesystem::path write_failure_files(const std::filesystem::path& dir,
                                          const FailureFiles& files);

// "1 figure", "3 figures": a count with the word for it, for the report's lines.
std::string count_of(std::size_t n, const char* one, const char* many);

}  // namespace clothcmp
