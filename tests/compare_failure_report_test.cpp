// Failures a person reads (compare/regress/failure_report.h): one line per figure with its
// classes merged, the count outside and the largest deviation in band widths and in the
// unit people are shown, worked out here by hand; "the scene file changed" first; a
// picture only for the run whose own figures moved, drawn at the first frame out of band;
// failures.html with a plot per failed figure, written as one set. Results are made by
// hand (two runs, eleven frames) except the reduced sphere scene measured once for the
// pictures.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "compare/draw/render.h"
#include "compare/regress/baseline.h"
#include "compare/regress/failure_report.h"
#include "compare/regress/regress.h"
#include "core/text.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;

constexpr double kTight = 1e-3;  // tight_relative of the hand-made results

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

FigureSeries flat(const std::string& owner, const std::string& figure, const std::string& unit,
                  double value, double spread) {
  return {owner, figure, unit, std::vector<double>(11, value), {{"double", {spread, {}}}}};
}

// mycloth and bullet-classic over frames 0..10, 0.01 s apart; every figure tight, the
// short horizon the whole run, so both tight and measured see every sample.
RegressResult hand_made() {
  RegressResult r;
  r.scene = "tests/regression/tiny.json";
  r.scene_name = "tiny";
  r.scene_sha256 = std::string(64, 'a');
  r.provenance = {
      "0123abcd", false, "2026-12-01T00:00:00Z", "GCC 12.2", "Release -O3", 325, "double", "", ""};
  r.settings.every_frames = 1;
  r.settings.state_every_frames = 3;
  r.settings.short_horizon = 1.0;
  r.settings.tight_relative = kTight;
  r.settings.time_tolerance_frames = 1.0;
  r.settings.picture_width = 16;
  r.settings.picture_height = 16;
  r.frame_interval = 0.01;
  r.vertices = 4;
  for (std::int64_t f = 0; f <= 10; ++f) r.frames.push_back(f);
  for (const char* label : {"mycloth", "bullet-classic"}) {
    RunResult run;
    run.label = label;
    run.solver = label;
    run.spec = label;
    run.status = "ok";
    run.last_frame = 10;
    run.final_state_sha256 = std::string(64, 'b');
    r.runs.push_back(run);
  }
  std::vector<double> ramp;
  for (int k = 0; k <= 10; ++k) ramp.push_back(k);
  r.series = {
      flat("mycloth", "com_y", "m", 0.5, 0.01),
      {"mycloth", "elastic", "J", ramp, {{"double", {0.5, {}}}}},
      flat("mycloth", "max_strain", "1", 0.1, 0.005),
      flat("bullet-classic", "com_y", "m", 0.4, 0.01),
      flat("mycloth vs bullet-classic", "rms", "m", 0.02, 0.001),
  };
  r.pictures = {{10,
                 "last frame",
                 "picture_10.png",
                 render::Image(render::side_by_side_width(2, 16), 16),
                 {}}};
  return r;
}

FigureSeries& series(RegressResult& r, const std::string& name) {
  for (FigureSeries& s : r.series) {
    if (s.name() == name) return s;
  }
  throw std::logic_error("no series " + name);
}

std::vector<std::string> lines_naming(const std::vector<std::string>& lines,
                                      const std::string& part) {
  std::vector<std::string> out;
  for (const std::string& line : lines) {
    if (contains(line, part)) out.push_back(line);
  }
  return out;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}

TEST(FailureReport, TightAndMeasuredFailuresOfAFigureAreOneLineInBandWidthsAndMillimetres) {
  const RegressResult baseline = hand_made();
  RegressResult now = baseline;
  std::vector<double>& com_y = series(now, "mycloth/com_y").values;
  com_y[4] = com_y[6] = 0.5 + 0.05;
  com_y[5] = 0.5 + 0.08;
  const SceneCheck check = check_against_baseline(baseline, now);
  const std::vector<std::string> lines = failure_report(check);
  const std::vector<std::string> com = lines_naming(lines, "com_y");
  ASSERT_EQ(com.size(), 1u) << joined(lines);
  const std::string& line = com.front();
  EXPECT_TRUE(
      line.starts_with("tiny: mycloth: com_y [tight, measured] out of band from frame 4 "
                       "(t = 0.040 s):"))
      << line;
  // Tight: the band is baseline +- the tight level; the worst sample, frame 5, lies
  // 0.08 - level beyond it.
  const double level = kTight * 0.5;
  EXPECT_TRUE(contains(line, "tight 3 of 11 samples outside, up to " +
                                 format_text("%.3g", (0.08 - level) / level) + " band widths (" +
                                 format_text("%.3g", (0.08 - level) * 1e3) +
                                 " mm beyond the band) at frame 5"))
      << line;
  // Measured: band 2 x spread = 0.02 m around a flat curve.
  EXPECT_TRUE(contains(line, "measured 3 of 11 samples outside, up to " +
                                 format_text("%.3g", (0.08 - 0.02) / 0.02) + " band widths (" +
                                 format_text("%.3g", (0.08 - 0.02) * 1e3) +
                                 " mm beyond the band) at frame 5"))
      << line;
  // The JUnit file keeps a testcase per class.
  EXPECT_EQ(failure_lines(check).size(), 2u);
}

TEST(FailureReport, AnEnergyIsInJoulesAStrainInPercent) {
  const RegressResult baseline = hand_made();
  RegressResult now = baseline;
  series(now, "mycloth/elastic").values[8] += 3.0;     // 11 J; the window [7, 9] tops at 9 J
  series(now, "mycloth/max_strain").values[3] = 0.13;  // band 0.01 around 0.1
  const std::vector<std::string> lines = failure_report(check_against_baseline(baseline, now));
  const std::vector<std::string> elastic = lines_naming(lines, "mycloth: elastic");
  ASSERT_EQ(elastic.size(), 1u) << joined(lines);
  // Measured: the band 2 x 0.5 J over the window's top 9 J reaches 10 J; 11 J is 1 J beyond.
  EXPECT_TRUE(contains(elastic[0],
                       "measured 1 of 11 samples outside, up to 1 band widths (1 J "
                       "beyond the band) at frame 8"))
      << elastic[0];
  const std::vector<std::string> strain = lines_naming(lines, "mycloth: max_strain");
  ASSERT_EQ(strain.size(), 1u) << joined(lines);
  EXPECT_TRUE(contains(strain[0], "measured 1 of 11 samples outside, up to " +
                                      format_text("%.3g", (0.03 - 0.01) / 0.01) +
                                      " band widths (2 % beyond the band) at frame 3"))
      << strain[0];
}

TEST(FailureReport, TheChangedSceneFileIsSaidFirstAndTheSummaryLast) {
  const RegressResult baseline = hand_made();
  RegressResult now = baseline;
  now.scene_sha256 = std::string(64, 'c');
  now.provenance.compiler = "Clang 14";  // another build: a second note
  series(now, "mycloth/com_y").values[7] = 0.6;
  series(now, "mycloth/elastic").values[9] = 20.0;
  series(now, "mycloth vs bullet-classic/rms").values[6] = 0.05;
  now.runs[1].final_state_sha256 = std::string(64, 'd');
  const SceneCheck check = check_against_baseline(baseline, now);
  const std::vector<std::string> lines = failure_report(check);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0], "tiny: the scene file changed since the baseline: failures expected");
  EXPECT_TRUE(lines[1].starts_with("tiny: note: the baseline was made by another build"))
      << lines[1];
  EXPECT_EQ(failure_summary(check),
            "tiny: 2 figures of mycloth out of band, from frame 7; 1 figure of mycloth vs "
            "bullet-classic out of band, from frame 6; 1 final-state hash");

  // The same scene file: no such line.
  now.scene_sha256 = baseline.scene_sha256;
  for (const std::string& line : failure_report(check_against_baseline(baseline, now))) {
    EXPECT_FALSE(contains(line, "scene file changed")) << line;
  }
}

TEST(FailurePictures, OnlyTheRunWhoseOwnFiguresMovedIsPictured) {
  const RegressResult baseline = hand_made();
  RegressResult now = baseline;
  // mycloth moved: its figures and its distance to bullet-classic, whose own figures hold
  // (its hash moved by a rounding, which is no motion).
  series(now, "mycloth/com_y").values[6] = 0.6;
  series(now, "mycloth/elastic").values[4] = 9.0;
  series(now, "mycloth vs bullet-classic/rms").values[2] = 0.05;
  now.runs[1].final_state_sha256 = std::string(64, 'd');
  const std::vector<PictureOfRun> runs = runs_to_picture(check_against_baseline(baseline, now));
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].run, "mycloth");
  EXPECT_EQ(runs[0].first_failure, 4);  // elastic, before com_y; the pair's frame 2 is not its
  EXPECT_EQ(runs[0].why, "elastic");

  // The pair alone moved: its first run is pictured, at the pair's first frame out of band.
  RegressResult pair_only = baseline;
  series(pair_only, "mycloth vs bullet-classic/rms").values[2] = 0.05;
  const std::vector<PictureOfRun> pair =
      runs_to_picture(check_against_baseline(baseline, pair_only));
  ASSERT_EQ(pair.size(), 1u);
  EXPECT_EQ(pair[0].run, "mycloth");
  EXPECT_EQ(pair[0].first_failure, 2);
  EXPECT_EQ(pair[0].why, "mycloth vs bullet-classic/rms");

  // A Bullet run that moved is pictured for itself.
  RegressResult bullet = baseline;
  series(bullet, "bullet-classic/com_y").values[5] = 0.3;
  const std::vector<PictureOfRun> own = runs_to_picture(check_against_baseline(baseline, bullet));
  ASSERT_EQ(own.size(), 1u);
  EXPECT_EQ(own[0].run, "bullet-classic");
}

class FailurePicturesOfAScene : public ScratchDirTest {
 protected:
  static void SetUpTestSuite() {
    MeasureOptions options;
    options.threads = 2;
    scene_ = std::make_unique<MeasuredScene>(measure_scene(
        std::string(CLOTHCMP_SOURCE_DIR) + "/tests/regression/drape_sphere_small.json", options));
  }
  static void TearDownTestSuite() { scene_.reset(); }
  // A check of the scene against itself in which mycloth's elastic failed from `frame`.
  static SceneCheck failed_from(std::int64_t frame) {
    SceneCheck check;
    check.scene = scene_->result.scene_name;
    FigureCheck c;
    c.scene = check.scene;
    c.owner = "mycloth";
    c.figure = "elastic";
    c.pass = false;
    c.frame = frame;
    c.time = scene_->result.time_of(frame);
    check.checks.push_back(c);
    return check;
  }
  static std::unique_ptr<MeasuredScene> scene_;
};
std::unique_ptr<MeasuredScene> FailurePicturesOfAScene::scene_;

TEST_F(FailurePicturesOfAScene, IsDrawnAtTheFirstFrameOutOfBandOrTheLastStoredStateBefore) {
  const RegressResult& baseline = scene_->result;
  const std::vector<CompactFrame>& states = baseline.find_run("mycloth")->states;
  ASSERT_GT(states.size(), 20u) << "about 30 states per run";
  // A stored frame, and the one after it (not stored: states are kept every 3 frames).
  const std::int64_t stored = states[states.size() / 2].frame;
  ASSERT_EQ(states[states.size() / 2 + 1].frame, stored + baseline.settings.state_every_frames);
  ASSERT_GT(baseline.settings.state_every_frames, 1);

  std::vector<FailurePicture> at = failure_pictures(failed_from(stored), baseline, *scene_, dir_);
  ASSERT_EQ(at.size(), 1u);
  EXPECT_EQ(at[0].run, "mycloth");
  EXPECT_EQ(at[0].frame, stored);
  EXPECT_EQ(at[0].baseline_label, "baseline mycloth  frame " + std::to_string(stored));
  EXPECT_EQ(at[0].now_label, "now  frame " + std::to_string(stored) +
                                 "  (elastic out of band from " + std::to_string(stored) + ")");
  EXPECT_EQ(at[0].file.filename(),
            "drape_sphere_small-mycloth-frame" + std::to_string(stored) + ".png");
  EXPECT_FALSE(fs::exists(at[0].file)) << "drawn, not written";
  const render::Image image = render::decode_png(at[0].png, "picture");
  EXPECT_EQ(image.height, 2 * baseline.settings.picture_height);

  const std::vector<FailurePicture> after =
      failure_pictures(failed_from(stored + 1), baseline, *scene_, dir_);
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0].frame, stored);
  EXPECT_EQ(after[0].first_failure, stored + 1);
  EXPECT_EQ(after[0].baseline_label, "baseline mycloth  frame " + std::to_string(stored) +
                                         ", the last stored before " + std::to_string(stored + 1));
  EXPECT_EQ(after[0].now_label, "now  frame " + std::to_string(stored) +
                                    "  (elastic out of band from " + std::to_string(stored + 1) +
                                    ")");
}

TEST_F(FailurePicturesOfAScene, ThePageHasAPlotPerFailedFigureAndIsWrittenWhole) {
  const RegressResult baseline = hand_made();
  RegressResult now = baseline;
  series(now, "mycloth/com_y").values[6] = 0.6;
  series(now, "mycloth/elastic").values[4] = 9.0;
  series(now, "mycloth vs bullet-classic/rms").values[2] = 0.05;
  const SceneCheck check = check_against_baseline(baseline, now);
  FailurePicture picture;
  picture.run = "mycloth";
  picture.file = dir_ / "tiny-mycloth-frame3.png";
  picture.png = render::encode_png(render::Image(4, 4));
  picture.now_label = "now  frame 3";
  const fs::path older = dir_ / "tiny-bullet-classic-frame9.png";
  test_files::write_text(older, "an earlier check's");
  const fs::path other_scene = dir_ / "other-mycloth-frame9.png";
  test_files::write_text(other_scene, "another scene's");

  FailureFiles files;
  files.scenes = {"tiny"};
  files.pictures = {picture};
  files.sections = {failures_section_html(check, baseline, now, files.pictures)};
  const fs::path page = write_failure_files(dir_, files);
  ASSERT_EQ(page, dir_ / "failures.html");
  const std::string html = test_files::read_text(page);
  std::set<std::string> plotted;
  const std::regex figure("data-figure=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), figure);
       it != std::sregex_iterator(); ++it) {
    plotted.insert((*it)[1]);
  }
  EXPECT_EQ(plotted, (std::set<std::string>{"mycloth/com_y", "mycloth/elastic",
                                            "mycloth vs bullet-classic/rms"}));
  std::size_t plots = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1))
    ++plots;
  EXPECT_EQ(plots, 3u);
  EXPECT_TRUE(contains(html, "out of band from frame 6")) << "the first frame is marked";
  EXPECT_TRUE(contains(html, "<img src=\"tiny-mycloth-frame3.png\""));
  EXPECT_TRUE(fs::exists(picture.file));
  EXPECT_FALSE(fs::exists(older)) << "an earlier picture of the scene is removed";
  EXPECT_TRUE(fs::exists(other_scene)) << "another scene's is not";
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_FALSE(contains(entry.path().filename().string(), ".tmp-")) << entry.path();
    EXPECT_FALSE(contains(entry.path().filename().string(), ".clothcmp-commit")) << entry.path();
  }

  // A check that passes leaves no page and no picture of the scene to mistake for its own.
  FailureFiles passed;
  passed.scenes = {"tiny"};
  EXPECT_EQ(write_failure_files(dir_, passed), fs::path());
  EXPECT_FALSE(fs::exists(page));
  EXPECT_FALSE(fs::exists(picture.file));
  EXPECT_TRUE(fs::exists(other_scene));
}

// A stored picture redrawn differently is one line with what differs, not a series' count
// of samples, and the summary names the renderer.
TEST(FailureReport, ARenderFailureSaysWhichPixelsDiffer) {
  SceneCheck check;
  check.scene = "tiny";
  FigureCheck render;
  render.scene = "tiny";
  render.owner = "all runs";
  render.figure = "render";
  render.tolerance = ToleranceClass::exact;
  render.pass = false;
  render.frame = 27;
  render.time = 0.3;
  render.detail = "picture_27.png redrawn from the baseline's states: 3 of 100 pixels differ";
  check.checks.push_back(render);
  const std::vector<std::string> lines = failure_report(check);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_TRUE(contains(lines[0], "tiny: all runs: render [exact] at frame 27")) << lines[0];
  EXPECT_TRUE(contains(lines[0], "3 of 100 pixels differ")) << lines[0];
  EXPECT_EQ(failure_summary(check), "tiny: the renderer (a stored picture redrawn differs)");
  EXPECT_TRUE(runs_to_picture(check).empty());
}

}  // namespace
}  // namespace clothcmp
