// The pictures of a regression baseline (issue 24, "a picture check that can fail"): the
// frames pictured show the scene's parts (mid-fall with the collider in view, the largest
// difference between the runs, the last frame); in the same build the baseline's own stored
// states are redrawn and must give its pictures pixel for pixel, so one pixel's worth of
// change in the renderer fails; a picture's file is the one its frame names; a damaged or
// oversized picture is bad input (exit 2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/draw/render.h"
#include "compare/regress/baseline.h"
#include "compare/regress/regress.h"
#include "core/text.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using namespace clothcmp;
using nlohmann::json;

const fs::path kRegression = fs::path(CLOTHCMP_SOURCE_DIR) / "tests" / "regression";
const std::string kSphere = (kRegression / "drape_sphere_small.json").string();
const std::string kPlane = (kRegression / "drape_plane_small.json").string();

MeasuredScene measure(const std::string& scene) {
  MeasureOptions options;
  options.threads = 2;
  return measure_scene(scene, options);
}

std::vector<const FigureCheck*> checks_of(const SceneCheck& check, const std::string& figure) {
  std::vector<const FigureCheck*> out;
  for (const FigureCheck& c : check.checks) {
    if (c.figure == figure) out.push_back(&c);
  }
  return out;
}

std::string listed(const SceneCheck& check) {
  std::string text;
  for (const FigureCheck& c : check.checks) {
    if (c.figure == "picture" || c.figure == "render" || c.failed()) {
      text += c.name() + (c.checked ? "" : " (unchecked)") + (c.pass ? " pass: " : " FAIL: ") +
              c.detail + "\n";
    }
  }
  return text;
}

const StoredPicture* with_reason(const RegressResult& r, const std::string& reason) {
  for (const StoredPicture& p : r.pictures) {
    if (p.reason.find(reason) != std::string::npos) return &p;
  }
  return nullptr;
}

// The nearest distance of the cloth to the scene's colliders, computed here from the scene's
// spheres and planes (not through collider_gap).
double gap_of(const Model& model, std::span<const Vec3> positions) {
  double gap = INFINITY;
  for (const Vec3& x : positions) {
    for (const SphereDef& s : model.spheres) {
      const Vec3 d = x - s.origin;
      gap = std::min(gap, std::sqrt(d.x() * d.x() + d.y() * d.y() + d.z() * d.z()) - s.radius);
    }
    for (const PlaneDef& p : model.planes) {
      const Vec3 d = x - p.point;
      gap = std::min(gap, d.x() * p.normal.x() + d.y() * p.normal.y() + d.z() * p.normal.z());
    }
  }
  return gap;
}

class RegressPictures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sphere_ = std::make_unique<MeasuredScene>(measure(kSphere));
    scratch_ = std::make_unique<ScratchDir>("RegressPictures");
    // The baseline as a file holds it: written, then read back (states quantised).
    write_baseline(baseline_dir(scratch_->path(), "drape_sphere_small"), sphere_->result);
    stored_ = std::make_unique<RegressResult>(
        read_baseline(baseline_dir(scratch_->path(), "drape_sphere_small")));
  }
  static void TearDownTestSuite() {
    stored_.reset();
    scratch_.reset();
    sphere_.reset();
  }
  static const RegressResult& now() { return sphere_->result; }
  static const RegressResult& stored() { return *stored_; }
  static fs::path stored_dir() { return baseline_dir(scratch_->path(), "drape_sphere_small"); }

  static std::unique_ptr<MeasuredScene> sphere_;
  static std::unique_ptr<ScratchDir> scratch_;
  static std::unique_ptr<RegressResult> stored_;
};
std::unique_ptr<MeasuredScene> RegressPictures::sphere_;
std::unique_ptr<ScratchDir> RegressPictures::scratch_;
std::unique_ptr<RegressResult> RegressPictures::stored_;

// ---- (a) the same build redraws the stored states pixel for pixel ----

TEST_F(RegressPictures, AnUnchangedBaselineRedrawsEveryPictureExactly) {
  // Mid-fall, and the last frame, which here is also the largest difference.
  ASSERT_GE(stored().pictures.size(), 2u);
  EXPECT_TRUE(same_picture_build(stored().provenance, now().provenance));
  EXPECT_FALSE(now().provenance.gl_renderer.empty());
  const SceneCheck check = check_against_baseline(stored(), now());
  EXPECT_EQ(check.failures(), 0u) << listed(check);
  const std::vector<const FigureCheck*> renders = checks_of(check, "render");
  ASSERT_EQ(renders.size(), stored().pictures.size()) << listed(check);
  for (const FigureCheck* c : renders) {
    EXPECT_TRUE(c->checked) << c->detail;
    EXPECT_EQ(c->tolerance, ToleranceClass::exact);
    EXPECT_NE(c->detail.find("pixel for pixel equal"), std::string::npos) << c->detail;
  }
  EXPECT_EQ(checks_of(check, "picture").size(), stored().pictures.size());
}

TEST_F(RegressPictures, OnePixelOfAStoredPictureChangedByOneFailsTheRenderCheck) {
  for (std::size_t i = 0; i < stored().pictures.size(); ++i) {
    RegressResult changed = stored();
    StoredPicture& picture = changed.pictures[i];
    SCOPED_TRACE(picture.file);
    // What a renderer that draws one pixel one step brighter would have stored.
    std::uint8_t& channel =
        picture.image.pixel(picture.image.width / 2, picture.image.height / 2)[1];
    channel = channel == 255 ? 254 : channel + 1;
    const SceneCheck check = check_against_baseline(changed, now());
    ASSERT_EQ(check.failures(), 1u) << listed(check);
    const FigureCheck* failed = nullptr;
    for (const FigureCheck& c : check.checks) failed = c.failed() ? &c : failed;
    EXPECT_EQ(failed->figure, "render");
    EXPECT_EQ(failed->frame, picture.frame);
    EXPECT_EQ(failed->got, 1.0);
    EXPECT_NE(failed->detail.find(picture.file), std::string::npos) << failed->detail;
    EXPECT_NE(failed->detail.find("1 of "), std::string::npos) << failed->detail;
    EXPECT_NE(failed->detail.find("largest channel difference 1"), std::string::npos)
        << failed->detail;
    // The measured picture check alone lets it through: within the channel tolerance.
    const std::vector<std::string> lines = failure_lines(check);
    ASSERT_EQ(lines.size(), 1u);
    EXPECT_NE(lines[0].find("render [exact] at frame " + std::to_string(picture.frame)),
              std::string::npos)
        << lines[0];
  }
}

TEST_F(RegressPictures, AnotherRendererIsHeldOnlyToTheMeasuredPictureCheck) {
  RegressResult other = stored();
  other.provenance.gl_version += " (another Mesa)";
  for (StoredPicture& p : other.pictures) p.image.pixel(0, 0)[0] ^= 1;
  const SceneCheck check = check_against_baseline(other, now());
  EXPECT_EQ(check.failures(), 0u) << listed(check);
  for (const FigureCheck* c : checks_of(check, "render")) {
    EXPECT_FALSE(c->checked);
    EXPECT_NE(c->detail.find("another build or renderer"), std::string::npos) << c->detail;
  }
  // A picture that moved beyond the channel tolerance fails that check across builds too.
  StoredPicture& last = other.pictures.back();
  for (int x = 0; x < last.image.width; ++x) {
    for (int y = 0; y < last.image.height / 4; ++y) last.image.pixel(x, y)[2] ^= 0x80;
  }
  const SceneCheck moved = check_against_baseline(other, now());
  ASSERT_EQ(moved.failures(), 1u) << listed(moved);
  EXPECT_NE(listed(moved).find("all runs/picture FAIL: " + last.file), std::string::npos)
      << listed(moved);
}

// ---- (b) the frames pictured ----

TEST_F(RegressPictures, ThePicturedFramesAreMidFallTheLargestDifferenceAndTheLast) {
  const RegressResult& r = now();
  const Model& model = *sphere_->model;
  // The frames every build stores a state of: every state_every_frames-th and the last.
  const std::int64_t last = r.runs[0].last_frame;
  std::vector<std::int64_t> grid;
  for (std::int64_t f = 0; f < last; f += r.settings.state_every_frames) grid.push_back(f);
  grid.push_back(last);

  // Mid-fall: the last grid frame before mycloth's cloth is within half its first gap.
  const FrameStore& cloth = sphere_->runs[0].positions;
  const double first_gap = gap_of(model, cloth[0]);
  ASSERT_GT(first_gap, 0.0);
  std::int64_t mid_fall = -1;
  for (std::size_t k = 1; k < grid.size() && mid_fall < 0; ++k) {
    if (gap_of(model, cloth[static_cast<std::size_t>(grid[k])]) <= 0.5 * first_gap)
      mid_fall = grid[k - 1];
  }
  ASSERT_GT(mid_fall, 0) << "the cloth falls onto the sphere";
  // The largest rms of either pair over those frames.
  std::int64_t largest_at = -1;
  double largest = -1.0;
  for (std::size_t k = 0; k < r.frames.size(); ++k) {
    if (std::find(grid.begin(), grid.end(), r.frames[k]) == grid.end()) continue;
    for (const char* pair : {"mycloth vs bullet-classic/rms", "mycloth vs bullet-deformable/rms"}) {
      const double v = r.find(pair)->values[k];
      if (v > largest) {
        largest = v;
        largest_at = r.frames[k];
      }
    }
  }
  std::vector<std::int64_t> expected = {mid_fall, largest_at, last};
  std::sort(expected.begin(), expected.end());
  expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
  std::vector<std::int64_t> got;
  for (const StoredPicture& p : r.pictures) got.push_back(p.frame);
  EXPECT_EQ(got, expected);
  ASSERT_NE(with_reason(r, "mid-fall"), nullptr);
  EXPECT_EQ(with_reason(r, "mid-fall")->frame, mid_fall);
  ASSERT_NE(with_reason(r, "largest difference"), nullptr);
  EXPECT_EQ(with_reason(r, "largest difference")->frame, largest_at);
  EXPECT_EQ(with_reason(r, "last frame")->frame, last);
  // Every run stores a state at every pictured frame (so that it can be redrawn), and the
  // measured result holds its states as the file gives them back.
  ASSERT_EQ(stored().runs.size(), r.runs.size());
  for (std::size_t i = 0; i < r.runs.size(); ++i) {
    ASSERT_EQ(stored().runs[i].states.size(), r.runs[i].states.size());
    for (std::size_t k = 0; k < r.runs[i].states.size(); ++k) {
      EXPECT_EQ(stored().runs[i].states[k].frame, r.runs[i].states[k].frame);
      EXPECT_TRUE(stored().runs[i].states[k].positions == r.runs[i].states[k].positions)
          << r.runs[i].label << " frame " << r.runs[i].states[k].frame;
    }
  }
  for (const RunResult& run : stored().runs) {
    for (const StoredPicture& p : stored().pictures) {
      EXPECT_TRUE(std::any_of(run.states.begin(), run.states.end(),
                              [&p](const CompactFrame& s) { return s.frame == p.frame; }))
          << run.label << " frame " << p.frame;
    }
  }
}

// The number of pixels of every panel that change when the scene is drawn without its
// sphere, the camera and the cloth kept: how much of the sphere the picture shows.
std::size_t sphere_pixels(const Model& model, const RegressResult& stored, std::int64_t frame) {
  std::vector<std::vector<Vec3>> states;
  for (const RunResult& run : stored.runs) {
    for (const CompactFrame& s : run.states) {
      if (s.frame == frame) states.push_back(s.positions);
    }
  }
  render::RenderOptions options;
  options.panel_width = stored.settings.picture_width;
  options.panel_height = stored.settings.picture_height;
  render::Renderer renderer(options);
  std::vector<render::Panel> panels;
  for (const std::vector<Vec3>& s : states) panels.push_back({s, "", {}});
  const render::Camera camera = render::camera_for_panels(model, panels, options);
  Model bare = model;
  bare.spheres.clear();
  const render::Image with = renderer.side_by_side(model, panels, camera);
  const render::Image without = renderer.side_by_side(bare, panels, camera);
  std::size_t differ = 0;
  for (std::size_t i = 0; i + 2 < with.rgb.size(); i += 3) {
    differ += with.rgb[i] != without.rgb[i] || with.rgb[i + 1] != without.rgb[i + 1] ||
              with.rgb[i + 2] != without.rgb[i + 2];
  }
  return differ;
}

TEST_F(RegressPictures, TheMidFallPictureShowsTheSphereTheLastFrameHides) {
  const StoredPicture* mid_fall = with_reason(stored(), "mid-fall");
  ASSERT_NE(mid_fall, nullptr);
  const std::size_t pixels =
      static_cast<std::size_t>(mid_fall->image.width) * mid_fall->image.height;
  const std::size_t shown = sphere_pixels(*sphere_->model, stored(), mid_fall->frame);
  const std::size_t at_last =
      sphere_pixels(*sphere_->model, stored(), stored().pictures.back().frame);
  // The sphere shows in 2.6 % of the pixels in mid-fall (6010 of 231360 when written); at
  // the last frame the cloth lies over it (0 pixels).
  EXPECT_GT(shown, pixels / 100) << shown << " of " << pixels;
  EXPECT_GT(shown, 3 * at_last) << shown << " against " << at_last;
}

TEST(RegressPictureFrames, APlaneSceneIsPicturedMidFallToo) {
  const MeasuredScene plane = measure(kPlane);
  const RegressResult& r = plane.result;
  const StoredPicture* mid_fall = with_reason(r, "mid-fall");
  ASSERT_NE(mid_fall, nullptr);
  const FrameStore& cloth = plane.runs[0].positions;
  const double first_gap = gap_of(*plane.model, cloth[0]);
  const double there = gap_of(*plane.model, cloth[static_cast<std::size_t>(mid_fall->frame)]);
  const auto next = static_cast<std::size_t>(mid_fall->frame + r.settings.state_every_frames);
  EXPECT_GT(there, 0.5 * first_gap);
  EXPECT_LE(gap_of(*plane.model, cloth[next]), 0.5 * first_gap);
  EXPECT_NE(with_reason(r, "last frame"), nullptr);
}

TEST(RegressPictureFrames, WithoutACollidersTheMiddleOfTheRunIsPictured) {
  // A cloth and nothing to fall on: the mid-run frame, and the frames stay in order.
  const Model model;
  FrameStore positions;
  for (int f = 0; f <= 10; ++f) positions.push_back(std::vector<Vec3>{Vec3(0.0, -0.1 * f, 0.0)});
  const std::vector<PictureFrame> chosen =
      choose_picture_frames(model, positions, {0, 4, 8, 10}, {0, 2, 4, 6, 8, 10}, {}, 10);
  ASSERT_EQ(chosen.size(), 2u);
  EXPECT_EQ(chosen[0].frame, 4);
  EXPECT_EQ(chosen[0].reason, "mid-run");
  EXPECT_EQ(chosen[1].frame, 10);
  EXPECT_EQ(chosen[1].reason, "last frame");
}

TEST(RegressPictureFrames, AFrameChosenTwiceIsPicturedOnceWithBothReasons) {
  Model model;
  model.planes.push_back({Vec3::Zero(), Vec3::UnitY(), 0.0});
  FrameStore positions;
  for (int f = 0; f <= 10; ++f)
    positions.push_back(std::vector<Vec3>{Vec3(0.0, 1.0 - 0.1 * f, 0.0)});
  // The gap is 1 m, then 0.6 m at frame 4, 0.2 m at 8: mid-fall is frame 4.
  const FigureSeries rms{"a vs b", "rms", "m", {0.0, 0.1, 0.5, 0.9, 0.2, 0.1}, {}};
  const std::vector<PictureFrame> chosen =
      choose_picture_frames(model, positions, {0, 4, 8, 10}, {0, 2, 4, 6, 8, 10}, {&rms}, 10);
  ASSERT_EQ(chosen.size(), 2u);
  // Frame 6 has the largest rms but no stored state in every build: frame 4 is the largest
  // among the state frames.
  EXPECT_EQ(chosen[0].frame, 4);
  EXPECT_EQ(chosen[0].reason, "mid-fall + largest difference");
  EXPECT_EQ(chosen[1].frame, 10);
}

// ---- the spread of each picture across builds ----

TEST_F(RegressPictures, EachPictureHasItsOwnSpreadEvenWhereTheOtherBuildPicturedNothing) {
  RegressResult result = now();
  const StoredPicture& mid = *with_reason(result, "mid-fall");
  RegressResult other = stored();
  other.provenance.compiler = "Clang 14";
  // The other build chose other frames: no picture of mid-fall's, only its states there,
  // where its last run's cloth is 5 cm to the side.
  std::erase_if(other.pictures, [&mid](const StoredPicture& p) { return p.frame == mid.frame; });
  for (CompactFrame& s : other.runs.back().states) {
    if (s.frame != mid.frame) continue;
    for (Vec3& x : s.positions) x.x() += 0.05;
  }
  add_spread(result, other);
  const std::string other_build = build_id(other.provenance);
  const StoredPicture& measured = *result.find_picture(mid.frame);
  ASSERT_TRUE(measured.spreads.contains("double"));  // the class of a double Clang build
  EXPECT_GT(measured.spreads.at("double").spread, 0.001);
  EXPECT_LT(measured.spreads.at("double").spread, 0.5);
  EXPECT_EQ(measured.spreads.at("double").builds, std::vector<std::string>{other_build});
  // The last frame, pictured by both and the same: no spread, but measured.
  const StoredPicture& last = result.pictures.back();
  ASSERT_TRUE(last.spreads.contains("double"));
  EXPECT_EQ(last.spreads.at("double").spread, 0.0);
  EXPECT_EQ(last.spreads.at("double").builds, std::vector<std::string>{other_build});

  // An update where the frame of a picture moved keeps the spread of its reason.
  RegressResult updated = now();
  RegressResult older = result;
  older.pictures.front().frame += 1;
  keep_spread(updated, older);
  EXPECT_EQ(updated.pictures.front().spreads.at("double").spread,
            measured.spreads.at("double").spread);
}

// ---- (c) a picture's file is the one its frame names ----

TEST_F(RegressPictures, APictureFileOtherThanItsFramesIsRefused) {
  const ScratchDir scratch("RegressPictures_name");
  const fs::path dir = scratch.path() / "drape_sphere_small";
  fs::copy(stored_dir(), dir, fs::copy_options::recursive);
  for (const std::string& name : {std::string("../picture_90.png"), std::string("last_frame.png"),
                                  picture_file_name(stored().pictures.front().frame + 1)}) {
    SCOPED_TRACE(name);
    json j = json::parse(cli_process::read_text(stored_dir() / "baseline.json"));
    j["pictures"][0]["file"] = name;
    cli_process::write_text(dir / "baseline.json", j.dump(1));
    try {
      read_baseline(dir);
      ADD_FAILURE() << "read";
    } catch (const BadInput& error) {
      EXPECT_NE(std::string(error.what()).find("/pictures/0/file"), std::string::npos)
          << error.what();
    }
  }
}

// A picture is decoded at the full size its panels allow, so a baseline lists at most one
// per reason a frame is pictured: more is refused before any is read.
TEST_F(RegressPictures, MoreThanThreePicturesAreRefused) {
  const ScratchDir scratch("RegressPictures_count");
  const fs::path dir = scratch.path() / "drape_sphere_small";
  fs::copy(stored_dir(), dir, fs::copy_options::recursive);
  json j = json::parse(cli_process::read_text(stored_dir() / "baseline.json"));
  while (j["pictures"].size() < 4) j["pictures"].push_back(j["pictures"].back());
  cli_process::write_text(dir / "baseline.json", j.dump(1));
  try {
    read_baseline(dir);
    ADD_FAILURE() << "read";
  } catch (const BadInput& error) {
    EXPECT_NE(std::string(error.what()).find("/pictures"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("at most 3"), std::string::npos) << error.what();
  }
}

// ---- update_changes names each picture that moved ----

TEST_F(RegressPictures, AnUpdateNamesEachPictureThatMoved) {
  RegressResult newer = stored();
  StoredPicture& mid = newer.pictures.front();
  mid.image.pixel(3, 3)[0] ^= 1;
  const std::vector<std::string> lines = update_changes(stored(), newer);
  const std::string name = "drape_sphere_small: picture " + mid.file + " (" + mid.reason + "): ";
  EXPECT_NE(std::find(lines.begin(), lines.end(), name + "1 pixels changed, 0 by more than 8"),
            lines.end())
      << ::testing::PrintToString(lines);
  EXPECT_EQ(update_changes(stored(), stored()).size(), 1u);  // "N figures unchanged"
}

// ---- (d) a damaged or oversized picture is refused: exit 2, one line, nothing written ----

TEST_F(RegressPictures, TheCommandPassesAnIntactBaselineAndRefusesADamagedPicture) {
  const ScratchDir scratch("RegressPictures_cli");
  const fs::path baselines = scratch.path() / "baselines";
  fs::create_directories(baselines);
  fs::copy(stored_dir(), baselines / "drape_sphere_small", fs::copy_options::recursive);
  const fs::path out = scratch.path() / "out";
  const auto check = [&] {
    return cli_process::run(
        CLOTHCMP_BINARY,
        {"regress", kSphere, "--baselines", baselines.string(), "-o", out.string(), "-q"},
        scratch.path());
  };
  // Another process redraws the stored states to the same pixels.
  cli_process::Result r = check();
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;

  const fs::path picture = baselines / "drape_sphere_small" / stored().pictures.front().file;
  const std::string png = cli_process::read_text(picture);
  const render::Image& image = stored().pictures.front().image;
  const std::size_t raw = (3 * static_cast<std::size_t>(image.width) + 1) * image.height;
  const std::vector<std::string> damaged = {
      png.substr(0, png.size() / 2),                // truncated
      "not a picture at all",                       // not a PNG
      png + std::string(2 * raw + (64 << 10), 'x')  // larger than its pixels allow
  };
  for (const std::string& bytes : damaged) {
    SCOPED_TRACE(bytes.size());
    cli_process::write_text(picture, bytes);
    r = check();
    EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
    EXPECT_EQ(cli_process::lines_of(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find(picture.string()), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "refused before anything ran";
  }
}

}  // namespace
