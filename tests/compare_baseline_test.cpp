// The regression baseline (compare/regress/baseline.h) and the checks against it
// (compare/regress/regress.h): the baseline's round trip through its files, the refusal of a
// corrupt or hostile baseline, the tolerance classes, the measured spread, what an update
// changes, the JUnit file and the state hash. Results are made by hand (a 4 x 4 cloth, a
// few frames) except one tiny scene measured for a realistic round trip.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <typeinfo>
#include <vector>

#include "compare/draw/render.h"
#include "compare/regress/baseline.h"
#include "compare/regress/regress.h"
#include "core/text.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using render::Image;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A directory of its own per test, removed at the end.
struct TempDir : ScratchDir {
  TempDir()
      : ScratchDir(std::string("baseline_test_") +
                   ::testing::UnitTest::GetInstance()->current_test_info()->name()) {}
};

using test_files::read_text;

using test_files::write_text;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A 4 x 4 cloth falling, slightly irregular so that quantisation is not trivially exact.
std::vector<Vec3> grid(std::int64_t frame) {
  std::vector<Vec3> out;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const double k = 4 * i + j;
      out.emplace_back(0.1 * i + 1e-3 * std::sin(k), 0.5 - 0.01 * static_cast<double>(frame),
                       0.1 * j + 7e-4 * std::cos(3 * k));
    }
  }
  return out;
}

std::vector<Vec3> velocities(std::int64_t frame) {
  std::vector<Vec3> out(16, Vec3(0.0, -0.2 * static_cast<double>(frame), 0.01));
  return out;
}

// A picture with every channel away from 0 and 255.
Image gradient(int width, int height) {
  Image image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* p = image.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(40 + 5 * x);
      p[1] = static_cast<std::uint8_t>(60 + 7 * y);
      p[2] = static_cast<std::uint8_t>(100 + (x * y) % 50);
    }
  }
  return image;
}

const char* kOtherBuild = "GCC 12.1; Debug -O0; Bullet 325 double";

// Two runs (one failed at frame 6), five sampled frames 0.04 s apart, five figures.
RegressResult small_result() {
  RegressResult r;
  r.scene = "tests/regression/tiny.json";
  r.scene_name = "tiny";
  r.scene_sha256 = std::string(64, 'a');
  r.provenance = {
      "0123abcd", true, "2024-05-01T12:00:00Z", "GCC 13.2", "Release -O2", 325, "double", "", ""};
  r.settings.every_frames = 2;
  r.settings.state_every_frames = 4;
  r.settings.short_horizon = 0.05;  // frames 0 and 2
  r.settings.tight_relative = 1e-6;
  r.settings.time_tolerance_frames = 1.0;
  r.settings.picture_channel_tolerance = 8;
  r.settings.picture_max_outside = 1e-3;
  r.settings.picture_width = 16;
  r.settings.picture_height = 16;
  r.frame_interval = 0.02;
  r.vertices = 16;
  r.frames = {0, 2, 4, 6, 8};

  RunResult a;
  a.label = "mycloth";
  a.solver = "mycloth";
  a.spec = "mycloth";
  a.status = "ok";
  a.last_frame = 8;
  a.final_state_sha256 = state_sha256(8, grid(8), velocities(8));
  for (std::int64_t f : {0, 4, 8}) a.states.push_back({f, grid(f)});
  RunResult b;
  b.label = "bullet-classic";
  b.solver = "bullet-classic";
  b.spec = "bullet-classic:refine=1";
  b.status = "failed";
  b.failure = "bullet-classic: blew up at frame 6 (t = 0.12 s)";
  b.last_frame = 6;
  b.final_state_sha256 = state_sha256(6, grid(6), velocities(6));
  for (std::int64_t f : {0, 4}) b.states.push_back({f, grid(f)});
  r.runs = {a, b};

  r.series = {
      {"mycloth", "elastic", "J", {0.0, 1.0, 2.0, 3.0, 4.0}, {{"double", {0.01, {kOtherBuild}}}}},
      {"mycloth", "com_y", "m", {0.5, 0.5, 0.5, 0.5, 0.5}, {{"double", {0.05, {}}}}},
      {"mycloth", "max_penetration", "m", {kNaN, kNaN, 0.001, 0.002, kNaN}, {}},
      {"bullet-classic", "elastic", "J", {0.0, 1.5, 2.5, 3.5}, {}},
      {"mycloth vs bullet-classic",
       "rms",
       "m",
       {0.0, 0.01, 0.02, 0.03},
       {{"double", {0.002, {"b1", "b2"}}}}},
  };
  // The two runs' panels at frame 6.
  r.pictures = {{6,
                 "last frame",
                 "picture_6.png",
                 gradient(render::side_by_side_width(2, 16), 16),
                 {{"double", {0.01, {kOtherBuild}}}}}};
  return r;
}

FigureSeries& series(RegressResult& r, const std::string& name) {
  for (FigureSeries& s : r.series) {
    if (s.name() == name) return s;
  }
  throw std::logic_error("no series " + name);
}

RunResult& run(RegressResult& r, const std::string& label) {
  for (RunResult& x : r.runs) {
    if (x.label == label) return x;
  }
  throw std::logic_error("no run " + label);
}

// The checks of one figure (name "owner/figure"), at one class when given.
std::vector<const FigureCheck*> checks_of(const SceneCheck& check, const std::string& name,
                                          std::optional<ToleranceClass> tolerance = {}) {
  std::vector<const FigureCheck*> out;
  for (const FigureCheck& c : check.checks) {
    if (c.name() == name && (!tolerance || c.tolerance == *tolerance)) out.push_back(&c);
  }
  return out;
}

const FigureCheck& only_check(const SceneCheck& check, const std::string& name,
                              std::optional<ToleranceClass> tolerance = {}) {
  const auto found = checks_of(check, name, tolerance);
  if (found.size() != 1) {
    throw std::logic_error(std::to_string(found.size()) + " checks of " + name);
  }
  return *found.front();
}

std::string all_failures(const SceneCheck& check) {
  std::string out;
  for (const std::string& line : failure_lines(check)) out += line + "\n";
  return out;
}

void expect_same_series(const std::vector<double>& got, const std::vector<double>& want,
                        const std::string& name) {
  ASSERT_EQ(got.size(), want.size()) << name;
  for (std::size_t k = 0; k < want.size(); ++k) {
    if (std::isnan(want[k])) {
      EXPECT_TRUE(std::isnan(got[k])) << name << " value " << k << ": " << got[k];
    } else {
      EXPECT_EQ(got[k], want[k]) << name << " value " << k;
    }
  }
}

// ---- 1. the round trip ----

TEST(BaselineRoundTrip, EveryFieldComesBack) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  const RegressResult r = small_result();
  write_baseline(dir, r);
  // The NaN figure is written as null.
  EXPECT_TRUE(contains(read_text(dir / "baseline.json"), "null"));
  const RegressResult b = read_baseline(dir);

  EXPECT_EQ(b.scene, r.scene);
  EXPECT_EQ(b.scene_name, r.scene_name);
  EXPECT_EQ(b.scene_sha256, r.scene_sha256);
  EXPECT_EQ(b.provenance.commit, "0123abcd");
  EXPECT_TRUE(b.provenance.dirty);
  EXPECT_EQ(b.provenance.date, "2024-05-01T12:00:00Z");
  EXPECT_EQ(b.provenance.compiler, "GCC 13.2");
  EXPECT_EQ(b.provenance.build, "Release -O2");
  EXPECT_EQ(b.provenance.bullet_version, 325);
  EXPECT_EQ(b.provenance.bullet_precision, "double");
  EXPECT_EQ(b.settings.every_frames, 2);
  EXPECT_EQ(b.settings.state_every_frames, 4);
  EXPECT_EQ(b.settings.short_horizon, 0.05);
  EXPECT_EQ(b.settings.tight_relative, 1e-6);
  EXPECT_EQ(b.settings.time_tolerance_frames, 1.0);
  EXPECT_EQ(b.settings.picture_channel_tolerance, 8);
  EXPECT_EQ(b.settings.picture_max_outside, 1e-3);
  EXPECT_EQ(b.settings.picture_width, 16);
  EXPECT_EQ(b.settings.picture_height, 16);
  EXPECT_EQ(b.frame_interval, 0.02);
  EXPECT_EQ(b.vertices, 16u);
  EXPECT_EQ(b.frames, (std::vector<std::int64_t>{0, 2, 4, 6, 8}));

  ASSERT_EQ(b.runs.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const RunResult& want = r.runs[i];
    const RunResult& got = b.runs[i];
    SCOPED_TRACE(want.label);
    EXPECT_EQ(got.label, want.label);
    EXPECT_EQ(got.solver, want.solver);
    EXPECT_EQ(got.spec, want.spec);
    EXPECT_EQ(got.status, want.status);
    EXPECT_EQ(got.failure, want.failure);
    EXPECT_EQ(got.last_frame, want.last_frame);
    EXPECT_EQ(got.final_state_sha256, want.final_state_sha256);
    ASSERT_EQ(got.states.size(), want.states.size());
    for (std::size_t f = 0; f < want.states.size(); ++f) {
      EXPECT_EQ(got.states[f].frame, want.states[f].frame);
      ASSERT_EQ(got.states[f].positions.size(), 16u);
      const double resolution = compact_states_resolution(want.states[f]);
      EXPECT_GT(resolution, 0.0);
      for (std::size_t v = 0; v < 16; ++v) {
        for (int a = 0; a < 3; ++a) {
          EXPECT_LE(std::abs(got.states[f].positions[v][a] - want.states[f].positions[v][a]),
                    resolution * (1 + 1e-9))
              << "frame " << want.states[f].frame << " vertex " << v << " axis " << a;
        }
      }
    }
  }
  EXPECT_EQ(b.runs[1].failure, "bullet-classic: blew up at frame 6 (t = 0.12 s)");

  ASSERT_EQ(b.series.size(), r.series.size());
  for (std::size_t i = 0; i < r.series.size(); ++i) {
    const FigureSeries& want = r.series[i];
    const FigureSeries& got = b.series[i];
    EXPECT_EQ(got.owner, want.owner);
    EXPECT_EQ(got.figure, want.figure);
    EXPECT_EQ(got.unit, want.unit);
    ASSERT_EQ(got.spreads.size(), want.spreads.size()) << want.name();
    for (const auto& [name, spread] : want.spreads) {
      ASSERT_TRUE(got.spreads.contains(name)) << want.name() << " " << name;
      EXPECT_EQ(got.spreads.at(name).spread, spread.spread) << want.name();
      EXPECT_EQ(got.spreads.at(name).builds, spread.builds) << want.name();
    }
    expect_same_series(got.values, want.values, want.name());
  }
  EXPECT_TRUE(std::isnan(b.find("mycloth/max_penetration")->values[0]));

  ASSERT_EQ(b.pictures.size(), 1u);
  EXPECT_EQ(b.pictures[0].frame, 6);
  EXPECT_EQ(b.pictures[0].reason, "last frame");
  EXPECT_EQ(b.pictures[0].file, "picture_6.png");
  EXPECT_EQ(b.pictures[0].image.width, 34);
  EXPECT_EQ(b.pictures[0].image.height, 16);
  EXPECT_EQ(b.pictures[0].image.rgb, r.pictures[0].image.rgb);
  ASSERT_TRUE(b.pictures[0].spreads.contains("double"));
  EXPECT_EQ(b.pictures[0].spreads.at("double").spread, 0.01);
  EXPECT_EQ(b.pictures[0].spreads.at("double").builds, std::vector<std::string>{kOtherBuild});

  // What was read back checks clean against what was written.
  const SceneCheck check = check_against_baseline(b, r);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
}

TEST(BaselineRoundTrip, WriteReplacesTheOldDirectoryWholeAndLeavesNoSibling) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  RegressResult r = small_result();
  write_baseline(dir, r);
  write_text(dir / "stray.txt", "left over");
  write_text(dir / "states" / "gone.bin", "left over");
  r.runs.pop_back();  // the second write has one run only
  r.pictures[0].image = gradient(16, 16);
  r.series.back().values[1] = 0.25;
  write_baseline(dir, r);

  EXPECT_FALSE(fs::exists(dir / "stray.txt"));
  EXPECT_FALSE(fs::exists(dir / "states" / "gone.bin"));
  EXPECT_FALSE(fs::exists(dir / "states" / "bullet-classic.bin"));
  EXPECT_TRUE(fs::exists(dir / "states" / "mycloth.bin"));
  for (const auto& entry : fs::directory_iterator(tmp.path())) {
    const std::string name = entry.path().filename().string();
    EXPECT_FALSE(contains(name, ".tmp-")) << name;
    EXPECT_FALSE(contains(name, ".old-")) << name;
  }
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    EXPECT_FALSE(contains(entry.path().filename().string(), "tmp")) << entry.path();
  }
  const RegressResult b = read_baseline(dir);
  EXPECT_EQ(b.runs.size(), 1u);
  EXPECT_EQ(b.series.back().values[1], 0.25);
}

// Fixed (found by this test): values_json (compare/regress/baseline_file.cpp) writes every
// non-finite value as null, and null reads back as NaN: a figure that is +inf (a blown-up run's
// energy) comes back NaN, and the tube holds NaN and +inf apart, so the baseline then fails against
// the very result it was made from ("not finite").
TEST(BaselineRoundTrip, InfiniteValueComesBackInfinite) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  RegressResult r = small_result();
  series(r, "bullet-classic/elastic").values.back() = kInf;
  write_baseline(dir, r);
  const RegressResult b = read_baseline(dir);
  const double last = b.find("bullet-classic/elastic")->values.back();
  EXPECT_TRUE(std::isinf(last) && last > 0) << last;
  const SceneCheck check = check_against_baseline(b, r);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
}

// A baseline is untrusted: text a failure prints from it reaches the terminal escaped.
TEST(BaselineRoundTrip, ControlCharactersInItsTextComeBackEscaped) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  RegressResult r = small_result();
  r.runs.back().failure = "blew up \x1b[2J\x1b]0;owned\x07 at frame 6";
  write_baseline(dir, r);
  const RegressResult b = read_baseline(dir);
  EXPECT_EQ(b.runs.back().failure, "blew up \\x1b[2J\\x1b]0;owned\\x07 at frame 6");
}

// Fixed (found by this test): write_baseline writes what read_baseline then refuses, for settings a
// scene may have: core/scene_sections.cpp allow every_frames and state_every_frames up to INT_MAX
// but compare/regress/baseline_file.cpp read at most 1000000; and the side-by-side picture is runs
// x picture_width wide (up to 4096 px a panel) while read_png refuses more than 8192 px (three runs
// at 4096 px, or 26 runs at the default 320 px).
TEST(BaselineRoundTrip, WhatIsWrittenCanBeReadBack) {
  TempDir tmp;
  RegressResult r = small_result();
  r.settings.every_frames = 2000000;
  write_baseline(tmp.path() / "every", r);
  EXPECT_NO_THROW(read_baseline(tmp.path() / "every"));
  // A picture wider than read_png reads back is never written (measure_scene refuses the
  // scene's picture_width first).
  r = small_result();
  r.settings.picture_width = 4096;
  r.pictures[0].image = gradient(3 * 4096 + 2 * 4, 16);
  EXPECT_THROW(write_baseline(tmp.path() / "wide", r), std::invalid_argument);
  EXPECT_FALSE(fs::exists(tmp.path() / "wide"));
}

// ---- 2. a corrupt or hostile baseline is refused ----

// read_baseline must throw BadInput (nothing else) with every one of `wanted` in its message.
void expect_refused(const fs::path& dir, const std::vector<std::string>& wanted) {
  try {
    read_baseline(dir);
    ADD_FAILURE() << "read_baseline accepted it";
  } catch (const BadInput& error) {
    for (const std::string& w : wanted) {
      EXPECT_TRUE(contains(error.what(), w)) << "wanted \"" << w << "\" in: " << error.what();
    }
  } catch (const std::exception& error) {
    ADD_FAILURE() << "threw " << typeid(error).name() << " instead of BadInput: " << error.what();
  } catch (...) {
    ADD_FAILURE() << "threw something that is not a std::exception";
  }
}

struct JsonEdit {
  std::string pointer;        // the member changed
  std::optional<json> value;  // its new value; none: removed
  std::string path;           // the JSON path the message must name
};

TEST(BaselineRefused, MalformedFieldsNameTheFileAndTheJsonPath) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  const RegressResult r = small_result();
  write_baseline(dir, r);
  const json good = json::parse(read_text(dir / "baseline.json"));
  // The layout this test edits.
  ASSERT_EQ(good.at("runs").at(0).at("label"), "mycloth");
  ASSERT_EQ(good.at("figures").at(0).at("figure"), "elastic");
  const std::string hash = r.runs[0].final_state_sha256;

  const std::vector<JsonEdit> edits = {
      {"/format", "clothcmp-baseline/1", "/format"},
      {"/format", std::nullopt, "/format"},
      {"/scene", 5, "/scene"},
      {"/provenance/dirty", "yes", "/provenance/dirty"},
      {"/settings/every_frames", 0, "/settings/every_frames"},
      {"/settings/tight_relative", -1.0, "/settings/tight_relative"},
      {"/settings/picture_width", 2.5, "/settings/picture_width"},
      {"/frame_interval", 0.0, "/frame_interval"},
      {"/frame_interval", json(nullptr), "/frame_interval"},
      {"/frame_interval", 1e308, "/frame_interval"},  // frame 8 at an infinite time
      {"/vertices", 0, "/vertices"},
      {"/vertices", std::int64_t{1} << 40, "/vertices"},
      {"/vertices", -16, "/vertices"},
      {"/frames", "0 2 4 6 8", "/frames"},
      {"/frames", json::array(), "/frames"},
      {"/frames", json::array({0, 2, 2, 6, 8}), "/frames/2"},
      {"/frames", json::array({0, 4, 2, 6, 8}), "/frames/2"},
      {"/frames", json::array({0, 2, 4, 6, 8.5}), "/frames/4"},
      {"/frames", json::array({-2, 2, 4, 6, 8}), "/frames/0"},
      {"/runs", json::object(), "/runs"},
      {"/runs/0/status", "maybe", "/runs/0/status"},
      {"/runs/0/failure", std::nullopt, "/runs/0/failure"},
      {"/runs/0/last_frame", 9, "/runs/0/last_frame"},
      {"/runs/0/last_frame", -1, "/runs/0/last_frame"},
      {"/runs/0/final_state_sha256/double", hash.substr(1), "/runs/0/final_state_sha256/double"},
      {"/runs/0/final_state_sha256/double", hash + "0", "/runs/0/final_state_sha256/double"},
      {"/runs/0/final_state_sha256/double", 7, "/runs/0/final_state_sha256/double"},
      {"/runs/0/final_state_sha256", json::object({{"float", hash}}),
       "/runs/0/final_state_sha256/double"},
      {"/runs/0/final_state_sha256", hash, "/runs/0/final_state_sha256"},
      {"/provenance/bullet_precision", "float", "/runs/0/final_state_sha256/float"},
      {"/runs/1/label", "mycloth", "/runs/1/label"},
      {"/runs/0/states", "mycloth.txt", "/runs/0/states"},
      {"/runs/0/states", ".bin", "/runs/0/states"},
      {"/figures/0/values", json::array({0, 1, 2, 3, 4, 5}), "/figures/0/values"},
      {"/figures/0/values/1", "1", "/figures/0/values/1"},
      {"/figures/0/spreads/double/spread", -1.0, "/figures/0/spreads/double/spread"},
      {"/figures/0/spreads/double/spread", json(nullptr), "/figures/0/spreads/double/spread"},
      {"/figures/0/spreads/double/builds", json::array({1}), "/figures/0/spreads/double/builds/0"},
      {"/figures/0/spreads/quad", json::object(), "/figures/0/spreads/quad"},
      {"/figures/0/spreads", json::array(), "/figures/0/spreads"},
      {"/figures/0/owner", std::nullopt, "/figures/0/owner"},
      {"/pictures/0/frame", 9, "/pictures/0/frame"},
      {"/pictures/0/frame", -1, "/pictures/0/frame"},
      {"/pictures/0/spreads/double/spread", 1.5, "/pictures/0/spreads/double/spread"},
      {"/pictures/0/file", "other.png", "/pictures/0/file"},
      {"/pictures/0/file", "../picture_6.png", "/pictures/0/file"},
      {"/pictures/0/file", "picture_4.png", "/pictures/0/file"},  // not its frame's
      {"/pictures", json::array(), "/pictures"},
  };
  for (const JsonEdit& edit : edits) {
    SCOPED_TRACE(edit.pointer + " = " + (edit.value ? edit.value->dump() : "(removed)"));
    json j = good;
    const json::json_pointer pointer(edit.pointer);
    if (edit.value) {
      j[pointer] = *edit.value;
    } else {
      j[pointer.parent_pointer()].erase(pointer.back());
    }
    write_text(dir / "baseline.json", j.dump(1));
    expect_refused(dir, {"baseline.json", edit.path});
  }
  // Not an object at all.
  write_text(dir / "baseline.json", "[1, 2, 3]");
  expect_refused(dir, {"baseline.json"});
  // And the untouched file is read (the refusals above are the edits').
  write_text(dir / "baseline.json", good.dump(1));
  EXPECT_NO_THROW(read_baseline(dir));
}

TEST(BaselineRefused, MissingDirectoryNotJsonAndOversizedFile) {
  TempDir tmp;
  expect_refused(tmp.path() / "nowhere", {"baseline.json"});

  const fs::path dir = tmp.path() / "tiny";
  write_baseline(dir, small_result());
  write_text(dir / "baseline.json", "{\"format\": \"clothcmp-baseline/1\", ");
  expect_refused(dir, {"baseline.json", "JSON"});
  write_text(dir / "baseline.json", "\x89PNG\r\n");
  expect_refused(dir, {"baseline.json"});

  // Just over 64 MiB, sparse: refused from its size, before it is read.
  write_baseline(dir, small_result());
  fs::resize_file(dir / "baseline.json", (std::uintmax_t{64} << 20) + 1);
  expect_refused(dir, {"baseline.json", std::to_string((std::uintmax_t{64} << 20) + 1)});
}

TEST(BaselineRefused, StatesFileOutsideTheStatesDirectoryIsNotRead) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  write_baseline(dir, small_result());
  const json good = json::parse(read_text(dir / "baseline.json"));
  const fs::path states = dir / "states" / good.at("runs").at(0).at("states").get<std::string>();
  ASSERT_TRUE(fs::exists(states));
  // A valid copy of the states file at every place a name below could reach, so that only
  // refusing the name can make the read fail.
  fs::copy_file(states, dir / "mycloth.bin");
  fs::copy_file(states, tmp.path() / "escape.bin");
  fs::create_directories(dir / "states" / "sub");
  fs::copy_file(states, dir / "states" / "sub" / "mycloth.bin");
  for (const std::string& name :
       {std::string("../mycloth.bin"), std::string("../../escape.bin"),
        (tmp.path() / "escape.bin").string(), std::string("sub/mycloth.bin"),
        std::string("./mycloth.bin"), std::string("..\\mycloth.bin")}) {
    SCOPED_TRACE(name);
    json j = good;
    j["runs"][0]["states"] = name;
    write_text(dir / "baseline.json", j.dump(1));
    expect_refused(dir, {"baseline.json", "/runs/0/states"});
  }
}

TEST(BaselineRefused, BadStatesFileNamesTheStatesFile) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  write_baseline(dir, small_result());
  const fs::path states = dir / "states" / "mycloth.bin";
  ASSERT_TRUE(fs::exists(states));
  const std::string bytes = read_text(states);

  fs::resize_file(states, bytes.size() - 3);  // truncated
  expect_refused(dir, {"mycloth.bin"});
  fs::resize_file(states, 20);  // inside the header
  expect_refused(dir, {"mycloth.bin"});
  fs::remove(states);
  expect_refused(dir, {"mycloth.bin"});
  write_text(states, bytes);
  EXPECT_NO_THROW(read_baseline(dir));

  // States of another vertex count than the baseline's.
  const std::string good = read_text(dir / "baseline.json");
  json j = json::parse(good);
  j["vertices"] = 15;
  write_text(dir / "baseline.json", j.dump(1));
  expect_refused(dir, {"mycloth.bin"});
  // A stored state after the run's last frame (mycloth keeps frame 8).
  j = json::parse(good);
  j["runs"][0]["last_frame"] = 6;
  write_text(dir / "baseline.json", j.dump(1));
  expect_refused(dir, {"mycloth.bin", "8"});
}

TEST(BaselineRefused, MissingOrBrokenPicture) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  write_baseline(dir, small_result());
  const std::string png = read_text(dir / "picture_6.png");
  fs::remove(dir / "picture_6.png");
  expect_refused(dir, {"picture_6.png"});
  write_text(dir / "picture_6.png", "not a picture at all");
  expect_refused(dir, {"picture_6.png"});
  write_text(dir / "picture_6.png", png.substr(0, png.size() / 2));  // truncated
  expect_refused(dir, {"picture_6.png"});
  write_text(dir / "picture_6.png", png);
  EXPECT_NO_THROW(read_baseline(dir));
}

// Issue 23, defect 12: a picture of another size than the baseline's runs side by side at
// its own panel size was read, and counted as a failed check; it is the baseline that is
// malformed.
TEST(BaselineRefused, APictureOfAnotherSizeNamesTheFileAndTheSettings) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  RegressResult r = small_result();
  write_baseline(dir, r);
  const std::string png = read_text(dir / "picture_6.png");
  for (const auto& [width, height] : {std::pair{33, 16}, std::pair{34, 17}, std::pair{16, 16}}) {
    SCOPED_TRACE(std::to_string(width) + " x " + std::to_string(height));
    render::write_png(dir / "picture_6.png", gradient(width, height));
    expect_refused(dir, {"picture_6.png", "expected 34 x 16 pixels", "/settings/picture_width",
                         std::to_string(width) + " x " + std::to_string(height)});
  }
  write_text(dir / "picture_6.png", png);
  EXPECT_NO_THROW(read_baseline(dir));
}

// Issue 23, defect 9: a FIFO as the picture (or any other file of a baseline) hung the reader
// until someone wrote to it; a link to a device was read until memory ran out. Each is
// refused from what it is, without being opened for reading.
TEST(BaselineRefused, AFifoOrADeviceAsAnyOfItsFilesIsRefusedWithoutWaiting) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  write_baseline(dir, small_result());
  const std::string states =
      json::parse(read_text(dir / "baseline.json")).at("runs").at(0).at("states");
  for (const fs::path& file :
       {dir / "picture_6.png", dir / "states" / states, dir / "baseline.json"}) {
    SCOPED_TRACE(file.string());
    const std::string bytes = read_text(file);
    fs::remove(file);
    ASSERT_EQ(::mkfifo(file.c_str(), 0600), 0);
    auto reading = std::async(std::launch::async, [&dir] { expect_refused(dir, {"a FIFO"}); });
    if (reading.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      // Let the reader go (a writer that closes at once) before failing.
      const int fd = ::open(file.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd >= 0) ::close(fd);
      ADD_FAILURE() << "reading a FIFO in a baseline waited for a writer";
    }
    reading.get();
    fs::remove(file);
    fs::create_symlink("/dev/zero", file);
    expect_refused(dir, {file.filename().string(), "a character device"});
    fs::remove(file);
    write_text(file, bytes);
  }
  EXPECT_NO_THROW(read_baseline(dir));
}

// Fixed (found by this test): read_baseline accepts a final_state_sha256 of 64 characters that are
// not hex (compare/regress/baseline_file.cpp checks the length only, while its message says "a
// SHA-256 in hex"); such a hash can never equal a computed one.
TEST(BaselineRefused, HashThatIsNotHex) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  write_baseline(dir, small_result());
  json j = json::parse(read_text(dir / "baseline.json"));
  j["runs"][0]["final_state_sha256"]["double"] = std::string(64, 'z');
  write_text(dir / "baseline.json", j.dump(1));
  expect_refused(dir, {"baseline.json", "/runs/0/final_state_sha256/double"});
}

// Fixed (found by this test): the baseline reader (compare/regress/baseline_file.cpp) dumps the
// whole offending value before cutting it to 60 characters; nlohmann's dump recurses per nesting
// level, so a deeply nested value in a field that is refused (here 1 MB of '[' in "frames")
// overflows the stack and kills the process instead of throwing BadInput. Run in a forked child
// (this suite runs first, before any thread exists).
TEST(BaselineRefusedDeathTest, DeeplyNestedValueIsRefusedNotACrash) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tiny";
  write_baseline(dir, small_result());
  json j = json::parse(read_text(dir / "baseline.json"));
  j["frames"] = "@DEEP@";
  const std::size_t depth = 1000000;
  std::string text = j.dump();
  const std::string deep = std::string(depth, '[') + std::string(depth, ']');
  text.replace(text.find("\"@DEEP@\""), 8, deep);
  write_text(dir / "baseline.json", text);
  EXPECT_EXIT(
      {
        int code = 3;
        try {
          read_baseline(dir);
          code = 1;
        } catch (const BadInput& error) {
          code = contains(error.what(), "/frames") ? 0 : 2;
        } catch (...) {
          code = 4;
        }
        std::_Exit(code);
      },
      ::testing::ExitedWithCode(0), "");
}

// ---- 3. check_against_baseline ----

TEST(RegressCheck, IdenticalResultsPassEveryCheck) {
  const RegressResult r = small_result();
  const SceneCheck check = check_against_baseline(r, r);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
  EXPECT_TRUE(check.notes.empty());
  // Per run status and final state; per (tight by default) figure tight and measured; per
  // picture the picture and its redraw, which no renderer recorded here leaves unchecked.
  EXPECT_EQ(check.checks.size(), 2 * r.runs.size() + 2 * r.series.size() + 2 * r.pictures.size());
  for (const FigureCheck& c : check.checks) {
    EXPECT_EQ(c.checked, c.figure != "render") << c.name();
    EXPECT_TRUE(c.pass) << c.name() << ": " << c.detail;
    EXPECT_EQ(c.scene, "tiny");
  }
  EXPECT_TRUE(failure_lines(check).empty());
}

TEST(RegressCheck, ValueOutsideTheMeasuredBandFailsAtItsFrame) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  now.settings.classes = {{"com_y", ToleranceClass::measured}};
  // Band: 2 x spread 0.05 = 0.1 (the tight level 0.5e-6 is smaller); com_y is flat, so the
  // time tolerance does not widen it.
  series(now, "mycloth/com_y").values[2] = 0.5 + 0.15;  // frame 4
  SceneCheck check = check_against_baseline(baseline, now);
  ASSERT_EQ(check.failures(), 1u) << all_failures(check);
  const FigureCheck& c = only_check(check, "mycloth/com_y");
  EXPECT_TRUE(c.failed());
  EXPECT_EQ(c.tolerance, ToleranceClass::measured);
  EXPECT_EQ(c.frame, 4);
  EXPECT_NEAR(c.time, 4 * 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(c.expected, 0.5);
  EXPECT_DOUBLE_EQ(c.got, 0.65);
  EXPECT_NEAR(c.lower, 0.4, 1e-12);
  EXPECT_NEAR(c.upper, 0.6, 1e-12);
  const std::vector<std::string> lines = failure_lines(check);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_TRUE(contains(lines[0], "mycloth: com_y [measured] at frame 4")) << lines[0];
  EXPECT_TRUE(contains(lines[0], "expected 0.5 m, got 0.65 m")) << lines[0];

  // Moved by less than the band: passes.
  series(now, "mycloth/com_y").values[2] = 0.5 + 0.09;
  check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
  EXPECT_TRUE(only_check(check, "mycloth/com_y").pass);
}

TEST(RegressCheck, TightFailsInsideTheShortHorizonWhileMeasuredHolds) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  // Tight level: 1e-6 x scale 4 = 4e-6 J; measured band max(2 x 0.01, 4e-6) = 0.02 J.
  series(now, "mycloth/elastic").values[1] += 1e-3;  // frame 2, t = 0.04 s <= 0.05 s
  SceneCheck check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 1u) << all_failures(check);
  const FigureCheck& tight = only_check(check, "mycloth/elastic", ToleranceClass::tight);
  EXPECT_TRUE(tight.failed());
  EXPECT_EQ(tight.frame, 2);
  EXPECT_DOUBLE_EQ(tight.expected, 1.0);
  EXPECT_DOUBLE_EQ(tight.got, 1.001);
  EXPECT_NEAR(tight.upper, 1.0 + 4e-6, 1e-12);
  EXPECT_TRUE(only_check(check, "mycloth/elastic", ToleranceClass::measured).pass);

  // The same change after the horizon (frame 6, t = 0.12 s): tight does not look there.
  now = baseline;
  series(now, "mycloth/elastic").values[3] += 1e-3;
  check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
  // Beyond the measured band there it fails the measured check.
  series(now, "mycloth/elastic").values[3] = 3.0 + 2.0;
  check = check_against_baseline(baseline, now);
  EXPECT_TRUE(only_check(check, "mycloth/elastic", ToleranceClass::measured).failed());
  EXPECT_EQ(only_check(check, "mycloth/elastic", ToleranceClass::measured).frame, 6);
}

TEST(RegressCheck, FigureClassPrefersLabelFigureOverFigureOverDefaults) {
  RegressDef s;
  EXPECT_EQ(figure_class(s, "mycloth", "final_state"), ToleranceClass::exact);
  EXPECT_EQ(figure_class(s, "mycloth", "status"), ToleranceClass::measured);
  EXPECT_EQ(figure_class(s, "all runs", "picture"), ToleranceClass::measured);
  EXPECT_EQ(figure_class(s, "mycloth", "elastic"), ToleranceClass::tight);
  EXPECT_EQ(figure_class(s, "a vs b", "rms"), ToleranceClass::tight);
  // "figure" listed before "LABEL/figure": the label's entry still wins for its label.
  s.classes = {{"elastic", ToleranceClass::report_only},
               {"mycloth/elastic", ToleranceClass::measured},
               {"a vs b/chamfer", ToleranceClass::exact},
               {"final_state", ToleranceClass::measured}};
  EXPECT_EQ(figure_class(s, "mycloth", "elastic"), ToleranceClass::measured);
  EXPECT_EQ(figure_class(s, "bullet-classic", "elastic"), ToleranceClass::report_only);
  EXPECT_EQ(figure_class(s, "a vs b", "chamfer"), ToleranceClass::exact);
  EXPECT_EQ(figure_class(s, "a vs c", "chamfer"), ToleranceClass::tight);
  EXPECT_EQ(figure_class(s, "mycloth", "final_state"), ToleranceClass::measured);
  EXPECT_EQ(figure_class(s, "mycloth", "kinetic"), ToleranceClass::tight);
}

TEST(RegressCheck, ToleranceMeasuredLeavesExactAndTightUnchecked) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  run(now, "mycloth").final_state_sha256 = state_sha256(8, grid(9), velocities(8));
  series(now, "mycloth/elastic").values[1] += 1e-3;
  // At the default --tolerance exact both count.
  SceneCheck check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 2u) << all_failures(check);

  check = check_against_baseline(baseline, now, ToleranceClass::measured);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
  for (const FigureCheck& c : check.checks) {
    const bool stricter =
        c.tolerance == ToleranceClass::exact || c.tolerance == ToleranceClass::tight;
    EXPECT_EQ(c.checked, !stricter) << c.name();
    if (stricter) {
      EXPECT_TRUE(contains(c.detail, "not checked at --tolerance measured")) << c.detail;
    }
  }
  EXPECT_FALSE(only_check(check, "mycloth/final_state").pass);
  EXPECT_FALSE(only_check(check, "mycloth/elastic", ToleranceClass::tight).pass);
}

TEST(RegressCheck, RunMissingNowFails) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  now.runs.pop_back();  // bullet-classic
  std::erase_if(now.series,
                [](const FigureSeries& s) { return contains(s.owner, "bullet-classic"); });
  const SceneCheck check = check_against_baseline(baseline, now);
  const FigureCheck& status = only_check(check, "bullet-classic/status");
  EXPECT_TRUE(status.failed());
  EXPECT_TRUE(contains(status.detail, "bullet-classic")) << status.detail;
  EXPECT_TRUE(checks_of(check, "bullet-classic/final_state").empty());
  for (const FigureCheck* c : checks_of(check, "bullet-classic/elastic")) EXPECT_TRUE(c->failed());
  EXPECT_GE(check.failures(), 1u);
  EXPECT_TRUE(only_check(check, "mycloth/status").pass);
}

TEST(RegressCheck, RunNewNowFails) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  RunResult extra = now.runs[0];
  extra.label = "extra";
  now.runs.push_back(extra);
  const SceneCheck check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 1u) << all_failures(check);
  const FigureCheck& c = only_check(check, "extra/status");
  EXPECT_TRUE(c.failed());
  EXPECT_TRUE(contains(c.detail, "no run extra")) << c.detail;
}

TEST(RegressCheck, StatusChangeFails) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  run(now, "bullet-classic").status = "ok";
  run(now, "bullet-classic").failure = "";
  const SceneCheck check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 1u) << all_failures(check);
  const FigureCheck& c = only_check(check, "bullet-classic/status");
  EXPECT_TRUE(c.failed());
  EXPECT_EQ(c.tolerance, ToleranceClass::measured);
  EXPECT_TRUE(contains(c.detail, "expected failed, got ok")) << c.detail;
}

// Fixed (found by this test): the time printed with a failure's frame is not that frame's time.
// compare/regress/regress.cpp:155 sets a changed status's frame but leaves its time 0 ("at frame 6
// (t = 0.000 s)"); compare/regress/regress.cpp:73-74 give a run that ends early the frame it
// reached but the time where the baseline ends.
TEST(RegressCheck, FailureTimeIsItsFramesTime) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  run(now, "bullet-classic").status = "ok";
  SceneCheck check = check_against_baseline(baseline, now);
  const FigureCheck& status = only_check(check, "bullet-classic/status");
  ASSERT_TRUE(status.failed());
  EXPECT_EQ(status.frame, 6);
  EXPECT_NEAR(status.time, 6 * 0.02, 1e-12);

  now = baseline;
  series(now, "mycloth/com_y").values.resize(3);  // ends at frame 4
  check = check_against_baseline(baseline, now);
  const FigureCheck& ended = only_check(check, "mycloth/com_y", ToleranceClass::measured);
  ASSERT_TRUE(ended.failed());
  EXPECT_NEAR(ended.time, now.time_of(ended.frame), 1e-12)
      << "frame " << ended.frame << ": " << failure_lines(check).back();
}

TEST(RegressCheck, HashChangeFailsExact) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  std::string& hash = run(now, "mycloth").final_state_sha256;
  hash[10] = hash[10] == '0' ? '1' : '0';
  const SceneCheck check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 1u) << all_failures(check);
  const FigureCheck& c = only_check(check, "mycloth/final_state");
  EXPECT_TRUE(c.failed());
  EXPECT_EQ(c.tolerance, ToleranceClass::exact);
  EXPECT_EQ(c.frame, 8);
  EXPECT_TRUE(only_check(check, "bullet-classic/final_state").pass);
}

TEST(RegressCheck, OtherBulletPrecisionFailsExactWithANote) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  now.provenance.bullet_precision = "float";
  SceneCheck check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 2u) << all_failures(check);
  for (const char* name : {"mycloth/final_state", "bullet-classic/final_state"}) {
    const FigureCheck& c = only_check(check, name);
    EXPECT_TRUE(c.failed()) << name;
    EXPECT_TRUE(contains(c.detail, "float")) << c.detail;
  }
  ASSERT_FALSE(check.notes.empty());
  bool noted = false;
  for (const std::string& note : check.notes) noted = noted || contains(note, "another build");
  EXPECT_TRUE(noted);
  check = check_against_baseline(baseline, now, ToleranceClass::measured);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
}

TEST(RegressCheck, ReportOnlyNeverFails) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  now.settings.classes = {{"elastic", ToleranceClass::report_only}};
  for (double& v : series(now, "mycloth/elastic").values) v += 10.0;
  const SceneCheck check = check_against_baseline(baseline, now);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
  const FigureCheck& c = only_check(check, "mycloth/elastic");
  EXPECT_EQ(c.tolerance, ToleranceClass::report_only);
  EXPECT_FALSE(c.checked);
  EXPECT_FALSE(c.pass);  // it was compared, and is out of band
}

TEST(RegressCheck, MeasuredBandIsTwiceTheSpreadOrTheTightLevel) {
  RegressDef s;
  s.tight_relative = 1e-3;
  FigureSeries f{"mycloth", "elastic", "J", {-10.0, kNaN, 3.0, kInf}, {}};
  EXPECT_DOUBLE_EQ(measured_band(f, s, 0.3), 0.6);
  EXPECT_DOUBLE_EQ(measured_band(f, s, 0.001), 1e-3 * 10.0);  // scale: largest finite |value|
  f.values = {};
  EXPECT_EQ(measured_band(f, s, 0.0), 0.0);
}

// Each build class is checked with its own spread; a class not measured borrows the widest,
// except the baseline's own class, which is no spread from itself.
TEST(RegressCheck, SpreadForClassPicksTheCheckedBuildsClass) {
  const ClassSpreads spreads = {{"double", {0.0, {"Clang"}}}, {"float", {0.4, {"float twin"}}}};
  bool measured = false;
  EXPECT_EQ(spread_for_class(spreads, "double", "double", &measured), 0.0);
  EXPECT_TRUE(measured);
  EXPECT_EQ(spread_for_class(spreads, "float", "double", &measured), 0.4);
  EXPECT_TRUE(measured);
  const ClassSpreads float_only = {{"float", {0.4, {}}}};
  EXPECT_EQ(spread_for_class(float_only, "double", "double", &measured), 0.0);
  EXPECT_TRUE(measured);
  const ClassSpreads double_only = {{"double", {0.1, {}}}};
  EXPECT_EQ(spread_for_class(double_only, "float", "double", &measured), 0.1);
  EXPECT_FALSE(measured);
  EXPECT_EQ(spread_for_class({}, "float", "double", &measured), 0.0);
  EXPECT_FALSE(measured);
}

// A change far smaller than the float build's spread fails a double build at the measured
// class (its own class's band is the tight level) and passes a float build.
TEST(RegressCheck, MeasuredClassUsesTheBandOfTheBuildsOwnClass) {
  RegressResult baseline = small_result();
  baseline.settings.classes = {{"com_y", ToleranceClass::measured}};
  series(baseline, "mycloth/com_y").spreads = {{"double", {0.0, {"Clang"}}},
                                               {"float", {0.05, {"float twin"}}}};
  RegressResult now = baseline;
  series(now, "mycloth/com_y").values[2] += 0.02;  // 2 % of its scale: inside 2 x 0.05
  SceneCheck check = check_against_baseline(baseline, now);
  const FigureCheck& on_double = only_check(check, "mycloth/com_y");
  EXPECT_TRUE(on_double.failed()) << on_double.detail;
  EXPECT_NEAR(on_double.upper - on_double.expected, 1e-6 * 0.5, 1e-15);  // the tight level
  EXPECT_TRUE(contains(on_double.detail, "double builds")) << on_double.detail;

  now.provenance.bullet_precision = "float";
  check = check_against_baseline(baseline, now, ToleranceClass::measured);
  const FigureCheck& on_float = only_check(check, "mycloth/com_y");
  EXPECT_TRUE(on_float.pass) << on_float.detail;
  EXPECT_TRUE(contains(on_float.detail, "float builds")) << on_float.detail;

  // A float build against a baseline that measured no float build: the widest class's band,
  // said so.
  series(baseline, "mycloth/com_y").spreads.erase("float");
  check = check_against_baseline(baseline, now, ToleranceClass::measured);
  EXPECT_TRUE(contains(only_check(check, "mycloth/com_y").detail, "no spread measured for float"));
}

// ---- 4. the measured spread ----

// The spread is the band the other build needs inside the measured class's tube: a step
// one frame earlier there is absorbed by the tube's time tolerance, not widened into a band.
TEST(Spread, AStepOneFrameEarlierInTheOtherBuildNeedsNoBand) {
  for (const double frames_of_tolerance : {1.0, 0.0}) {
    RegressResult result = small_result();
    result.frames = {0, 1, 2, 3, 4};
    result.settings.time_tolerance_frames = frames_of_tolerance;
    FigureSeries& step = series(result, "mycloth/elastic");
    step.values = {0.0, 0.0, 1.0, 1.0, 1.0};
    step.spreads.clear();
    RegressResult other = result;
    other.provenance.compiler = "Clang 17";
    series(other, "mycloth/elastic").values = {0.0, 1.0, 1.0, 1.0, 1.0};
    add_spread(result, other);
    EXPECT_DOUBLE_EQ(result.find("mycloth/elastic")->spreads.at("double").spread,
                     frames_of_tolerance > 0 ? 0.0 : 1.0)
        << frames_of_tolerance;
  }
}

TEST(Spread, AddSpreadTakesTheLargestDifferenceOverCommonFrames) {
  RegressResult result = small_result();
  result.settings.time_tolerance_frames = 0.0;  // pointwise here: the window has its own test
  for (FigureSeries& s : result.series) s.spreads["double"].builds.clear();
  result.pictures[0].spreads.clear();
  series(result, "mycloth/elastic").spreads["double"].spread = 0.0;
  RegressResult other = small_result();
  other.provenance.compiler = "Clang 17";
  ASSERT_NE(build_id(other.provenance), build_id(result.provenance));
  series(other, "mycloth/elastic").values = {0.0, 1.25, 2.0, 2.5, 4.0};
  series(other, "mycloth/max_penetration").values = {kNaN, kNaN, 0.0015, 0.002, kNaN};
  // The other build's run got less far: only three common values.
  series(other, "bullet-classic/elastic").values = {0.1, 1.5, 2.5};
  series(result, "bullet-classic/elastic").values = {0.0, 1.5, 2.5, 9.0};
  for (int k = 0; k < 4; ++k) other.pictures[0].image.pixel(3 + k, 5)[1] += 50;

  add_spread(result, other);
  add_spread(result, other);  // the same build again: recorded once, nothing wider
  EXPECT_DOUBLE_EQ(result.find("mycloth/elastic")->spreads.at("double").spread, 0.5);
  const double penetration = result.find("mycloth/max_penetration")->spreads.at("double").spread;
  EXPECT_TRUE(std::isfinite(penetration));
  EXPECT_DOUBLE_EQ(penetration, std::abs(0.0015 - 0.001));
  EXPECT_DOUBLE_EQ(result.find("bullet-classic/elastic")->spreads.at("double").spread, 0.1);
  EXPECT_EQ(result.find("mycloth/com_y")->spreads.at("double").spread,
            0.05);  // equal values: never lowered
  EXPECT_EQ(result.find("mycloth vs bullet-classic/rms")->spreads.at("double").spread, 0.002);
  for (const FigureSeries& s : result.series) {
    EXPECT_EQ(s.spreads.at("double").builds, std::vector<std::string>{build_id(other.provenance)})
        << s.name();
  }
  EXPECT_DOUBLE_EQ(result.pictures[0].spreads.at("double").spread,
                   4.0 / (34 * 16));  // 4 of the picture's pixels
  EXPECT_EQ(result.pictures[0].spreads.at("double").builds,
            std::vector<std::string>{build_id(other.provenance)});

  // A larger spread already there stays.
  series(result, "mycloth/elastic").spreads["double"].spread = 5.0;
  add_spread(result, other);
  EXPECT_EQ(result.find("mycloth/elastic")->spreads.at("double").spread, 5.0);
}

TEST(Spread, AnotherClassesBuildAddsToItsOwnClass) {
  RegressResult result = small_result();
  result.settings.time_tolerance_frames = 0.0;
  RegressResult other = small_result();
  other.provenance.bullet_precision = "float";
  series(other, "mycloth/elastic").values = {0.0, 1.25, 2.0, 3.0, 4.0};
  add_spread(result, other);
  const FigureSeries& elastic = *result.find("mycloth/elastic");
  EXPECT_EQ(elastic.spreads.at("double").spread, 0.01);  // untouched
  EXPECT_DOUBLE_EQ(elastic.spreads.at("float").spread, 0.25);
  EXPECT_EQ(elastic.spreads.at("float").builds,
            std::vector<std::string>{build_id(other.provenance)});
}

TEST(Spread, AddSpreadRefusesOtherFrames) {
  RegressResult result = small_result();
  RegressResult other = small_result();
  other.frames = {0, 3, 4, 6, 8};
  EXPECT_THROW(add_spread(result, other), BadInput);
  other.frames = {0, 2, 4, 6};
  EXPECT_THROW(add_spread(result, other), BadInput);
}

TEST(Spread, KeepSpreadNeverLowersASpread) {
  RegressResult result = small_result();
  RegressResult older = small_result();
  series(result, "mycloth/elastic").spreads["double"].spread = 0.1;
  series(older, "mycloth/elastic").spreads["double"].spread = 0.3;
  series(result, "mycloth/com_y").spreads["double"].spread = 0.5;
  series(older, "mycloth/com_y").spreads["double"].spread = 0.2;
  series(result, "mycloth/elastic").spreads["double"].builds = {"x"};
  series(older, "mycloth/elastic").spreads["double"].builds = {"x", "y"};
  older.pictures[0].spreads["double"].spread = 0.2;
  older.pictures[0].spreads["double"].builds = {"z", kOtherBuild};
  keep_spread(result, older);
  EXPECT_EQ(result.find("mycloth/elastic")->spreads.at("double").spread, 0.3);
  EXPECT_EQ(result.find("mycloth/com_y")->spreads.at("double").spread, 0.5);
  EXPECT_EQ(result.find("mycloth/elastic")->spreads.at("double").builds,
            (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(result.pictures[0].spreads.at("double").spread, 0.2);
  EXPECT_EQ(result.pictures[0].spreads.at("double").builds,
            (std::vector<std::string>{kOtherBuild, "z"}));
  older.pictures[0].spreads["double"].spread = 0.0;
  keep_spread(result, older);
  EXPECT_EQ(result.pictures[0].spreads.at("double").spread, 0.2);
}

// ---- 5. update_changes ----

TEST(UpdateChanges, NothingChangedCountsEveryFigure) {
  const RegressResult r = small_result();
  // 2 runs, 5 figures, the picture.
  EXPECT_EQ(update_changes(r, r), std::vector<std::string>{"tiny: 8 figures unchanged"});
}

TEST(UpdateChanges, NamesTheMovedFigureAndTheChangedHash) {
  const RegressResult older = small_result();
  RegressResult newer = older;
  series(newer, "mycloth/elastic").values[1] += 0.1;
  series(newer, "mycloth/elastic").values[2] += 0.5;  // frame 4: the largest
  run(newer, "mycloth").final_state_sha256 = state_sha256(8, grid(9), velocities(8));
  const std::vector<std::string> lines = update_changes(older, newer);
  ASSERT_EQ(lines.size(), 3u);
  std::string all;
  for (const std::string& line : lines) all += line + "\n";
  bool moved = false, hashed = false;
  for (const std::string& line : lines) {
    if (contains(line, "mycloth/elastic")) {
      moved = true;
      EXPECT_TRUE(contains(line, "moved by up to 0.5 J at frame 4")) << line;
    }
    if (contains(line, "hash")) {
      hashed = true;
      EXPECT_TRUE(contains(line, "mycloth")) << line;
      EXPECT_TRUE(contains(line, older.runs[0].final_state_sha256.substr(0, 12))) << line;
      EXPECT_TRUE(contains(line, newer.runs[0].final_state_sha256.substr(0, 12))) << line;
    }
  }
  EXPECT_TRUE(moved) << all;
  EXPECT_TRUE(hashed) << all;
  // bullet-classic, 4 figures, the picture.
  EXPECT_EQ(lines.back(), "tiny: 6 figures unchanged");
}

TEST(UpdateChanges, NamesNewAndRemovedRuns) {
  const RegressResult older = small_result();
  RegressResult newer = older;
  newer.runs.pop_back();  // bullet-classic removed
  RunResult extra = newer.runs[0];
  extra.label = "extra";
  newer.runs.push_back(extra);
  const std::vector<std::string> lines = update_changes(older, newer);
  const auto has = [&lines](const std::string& line) {
    return std::find(lines.begin(), lines.end(), line) != lines.end();
  };
  EXPECT_TRUE(has("tiny: extra: new run"));
  EXPECT_TRUE(has("tiny: bullet-classic: removed"));
  EXPECT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines.back(), "tiny: 7 figures unchanged");  // mycloth, 5 figures, the picture
}

// Fixed (found by this test): update_changes (compare/regress/regress.cpp:377) takes a - b for two
// equal infinities, gets NaN and counts it as a change of inf: an unchanged +inf figure is reported
// as "moved by up to inf".
TEST(UpdateChanges, EqualInfinitiesAreUnchanged) {
  RegressResult older = small_result();
  series(older, "bullet-classic/elastic").values.back() = kInf;
  const std::vector<std::string> lines = update_changes(older, older);
  EXPECT_EQ(lines, std::vector<std::string>{"tiny: 8 figures unchanged"});
}

// ---- 6. junit_xml ----

// Every attribute value of the XML, in order, and whether any held a raw '<'.
std::vector<std::string> attribute_values(const std::string& xml, bool& raw_lt) {
  std::vector<std::string> values;
  bool in_tag = false, in_value = false;
  raw_lt = false;
  for (char c : xml) {
    if (in_value) {
      if (c == '"') {
        in_value = false;
      } else {
        if (c == '<') raw_lt = true;
        values.back() += c;
      }
    } else if (in_tag) {
      if (c == '"') {
        in_value = true;
        values.emplace_back();
      } else if (c == '>') {
        in_tag = false;
      }
    } else if (c == '<') {
      in_tag = true;
    }
  }
  return values;
}

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

TEST(Junit, CountsAndEscaping) {
  const std::string nasty =
      "a<b>&c\"d'e\x01"
      "f\x1bg";
  SceneCheck one;
  one.scene = "scene<1>&\"'";
  FigureCheck pass;
  pass.scene = one.scene;
  pass.owner = "mycloth";
  pass.figure = "elastic";
  pass.tolerance = ToleranceClass::tight;
  FigureCheck fail = pass;
  fail.pass = false;
  fail.owner = nasty;
  fail.detail = "detail " + nasty;
  fail.frame = 4;
  FigureCheck skipped = pass;
  skipped.checked = false;
  skipped.pass = false;
  skipped.tolerance = ToleranceClass::report_only;
  skipped.detail = nasty;
  one.checks = {pass, fail, skipped};
  SceneCheck two;
  two.scene = "second";
  FigureCheck hash = pass;
  hash.scene = "second";
  hash.figure = "final_state";
  hash.tolerance = ToleranceClass::exact;
  hash.pass = false;
  hash.detail = "SHA-256 differs";
  two.checks = {hash};

  const std::string xml = junit_xml({one, two});
  EXPECT_TRUE(contains(xml,
                       "<testsuites name=\"clothcmp regress\" tests=\"4\" failures=\"2\" "
                       "skipped=\"1\">"))
      << xml;
  EXPECT_TRUE(contains(xml, "tests=\"3\" failures=\"1\" skipped=\"1\"")) << xml;
  EXPECT_TRUE(contains(xml, "<testsuite name=\"second\" tests=\"1\" failures=\"1\" skipped=\"0\""))
      << xml;
  EXPECT_EQ(count_of(xml, "<testcase "), 4u);
  EXPECT_EQ(count_of(xml, "</testcase>"), 4u);
  EXPECT_EQ(count_of(xml, "<failure "), 2u);
  EXPECT_EQ(count_of(xml, "<skipped "), 1u);
  EXPECT_EQ(count_of(xml, "<testsuite "), 2u);

  for (unsigned char c : xml) {
    EXPECT_FALSE(c < 0x20 && c != '\t' && c != '\n') << "control byte " << int(c);
  }
  bool raw_lt = false;
  const std::vector<std::string> values = attribute_values(xml, raw_lt);
  EXPECT_FALSE(raw_lt);
  for (const std::string& v : values) {
    EXPECT_FALSE(contains(v, "'")) << v;
    // Every '&' starts an entity.
    for (std::size_t at = v.find('&'); at != std::string::npos; at = v.find('&', at + 1)) {
      const std::string rest = v.substr(at);
      EXPECT_TRUE(rest.starts_with("&amp;") || rest.starts_with("&lt;") ||
                  rest.starts_with("&gt;") || rest.starts_with("&quot;") ||
                  rest.starts_with("&apos;") || rest.starts_with("&#39;"))
          << v;
    }
  }
  EXPECT_TRUE(contains(xml, "a&lt;b&gt;&amp;c&quot;d&#39;e")) << xml;
  EXPECT_TRUE(contains(xml, "scene&lt;1&gt;&amp;&quot;&#39;")) << xml;
}

TEST(Junit, OneTestcasePerCheckOfARealCheck) {
  const RegressResult baseline = small_result();
  RegressResult now = baseline;
  series(now, "mycloth/com_y").values[2] = 3.0;
  const SceneCheck check = check_against_baseline(baseline, now, ToleranceClass::measured);
  ASSERT_GT(check.failures(), 0u);
  std::size_t unchecked = 0;
  for (const FigureCheck& c : check.checks) unchecked += c.checked ? 0 : 1;
  ASSERT_GT(unchecked, 0u);
  const std::string xml = junit_xml({check});
  EXPECT_EQ(count_of(xml, "<testcase "), check.checks.size());
  EXPECT_EQ(count_of(xml, "<failure "), check.failures());
  EXPECT_EQ(count_of(xml, "<skipped "), unchecked);
  EXPECT_TRUE(contains(xml, "tests=\"" + std::to_string(check.checks.size()) + "\" failures=\"" +
                                std::to_string(check.failures()) + "\" skipped=\"" +
                                std::to_string(unchecked) + "\""))
      << xml;
}

// ---- 7. state_sha256 ----

TEST(StateHash, KnownValueAndOneUlpChanges) {
  // SHA-256 of u64 1, u64 3, then 1, 2, 3, 0, -0.5, 0.25 as little-endian doubles
  // (computed with Python's hashlib).
  const std::vector<Vec3> x1 = {Vec3(1.0, 2.0, 3.0)};
  const std::vector<Vec3> v1 = {Vec3(0.0, -0.5, 0.25)};
  EXPECT_EQ(state_sha256(3, x1, v1),
            "89ab1b6fbdf465675afa99d1780f7db9f207b29295c343cd070345bbcceed816");

  const std::vector<Vec3> x = grid(5), v = velocities(5);
  const std::string h = state_sha256(5, x, v);
  EXPECT_EQ(h.size(), 64u);
  EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos);
  const std::vector<Vec3> x_copy = x, v_copy = v;
  EXPECT_EQ(state_sha256(5, x_copy, v_copy), h);
  EXPECT_NE(state_sha256(6, x, v), h);

  std::vector<Vec3> moved = x;
  moved[7].y() = std::nextafter(moved[7].y(), 1.0);
  EXPECT_NE(state_sha256(5, moved, v), h);
  std::vector<Vec3> faster = v;
  faster[15].z() = std::nextafter(faster[15].z(), -1.0);
  EXPECT_NE(state_sha256(5, x, faster), h);

  std::vector<Vec3> plus = x, minus = x;
  plus[3].x() = 0.0;
  minus[3].x() = -0.0;
  EXPECT_NE(state_sha256(5, plus, v), state_sha256(5, minus, v));
}

// ---- a measured scene, through its files ----

// compare.regress.runs, when given, are the runs measured, not compare.runs.
TEST(MeasuredScene, RegressRunsTakeThePlaceOfCompareRuns) {
  TempDir tmp;
  json scene = json::parse(read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "tests" / "regression" /
                                     "drape_sphere_small.json"));
  scene["cloth"]["num_width_points"] = 6;
  scene["cloth"]["num_height_points"] = 6;
  scene["simulation"]["duration"] = 0.05;
  scene["compare"]["runs"] = json::array({"mycloth"});
  scene["compare"]["regress"]["runs"] =
      json::array({"mycloth:label=verlet", "mycloth:integrator=xpbd:label=xpbd"});
  const fs::path scene_path = tmp.path() / "drape_tiny.json";
  write_text(scene_path, scene.dump(2));
  const RegressResult r = measure_scene(scene_path.string(), MeasureOptions{}).result;
  ASSERT_EQ(r.runs.size(), 2u);
  EXPECT_EQ(r.runs[0].label, "verlet");
  EXPECT_EQ(r.runs[1].label, "xpbd");
  EXPECT_NE(r.find("verlet vs xpbd/rms"), nullptr);
}

TEST(MeasuredScene, RoundTripOfATinyScene) {
  TempDir tmp;
  json scene = json::parse(read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "tests" / "regression" /
                                     "drape_sphere_small.json"));
  scene["cloth"]["num_width_points"] = 6;
  scene["cloth"]["num_height_points"] = 6;
  scene["simulation"]["duration"] = 0.1;
  scene["compare"]["runs"] = {"mycloth"};
  scene["compare"]["regress"].erase("runs");
  const fs::path scene_path = tmp.path() / "drape_tiny.json";
  write_text(scene_path, scene.dump(2));

  const MeasuredScene measured = measure_scene(scene_path.string(), MeasureOptions{});
  const RegressResult& r = measured.result;
  EXPECT_EQ(r.scene_name, "drape_tiny");
  EXPECT_EQ(r.vertices, 36u);
  ASSERT_EQ(r.runs.size(), 1u);
  ASSERT_EQ(measured.runs.size(), 1u);
  EXPECT_EQ(r.runs[0].status, "ok");
  ASSERT_FALSE(r.frames.empty());
  EXPECT_EQ(r.frames.front(), 0);
  EXPECT_EQ(r.frames.back(), r.runs[0].last_frame);
  EXPECT_EQ(r.runs[0].final_state_sha256,
            state_sha256(r.runs[0].last_frame, measured.runs[0].positions.back(),
                         measured.runs[0].velocities.back()));
  ASSERT_FALSE(r.pictures.empty());
  EXPECT_GT(r.pictures[0].image.width, 0);

  const fs::path dir = baseline_dir(tmp.path() / "baselines", r.scene_name);
  EXPECT_EQ(dir, tmp.path() / "baselines" / "drape_tiny");
  write_baseline(dir, r);
  const RegressResult b = read_baseline(dir);
  EXPECT_EQ(b.frames, r.frames);
  EXPECT_EQ(b.runs[0].final_state_sha256, r.runs[0].final_state_sha256);
  EXPECT_EQ(b.scene_sha256, file_sha256(scene_path));
  ASSERT_EQ(b.series.size(), r.series.size());
  for (std::size_t i = 0; i < r.series.size(); ++i) {
    EXPECT_EQ(b.series[i].name(), r.series[i].name());
    expect_same_series(b.series[i].values, r.series[i].values, r.series[i].name());
  }
  ASSERT_EQ(b.pictures.size(), r.pictures.size());
  for (std::size_t i = 0; i < r.pictures.size(); ++i) {
    EXPECT_EQ(b.pictures[i].image.rgb, r.pictures[i].image.rgb) << r.pictures[i].file;
  }
  const SceneCheck check = check_against_baseline(b, r);
  EXPECT_EQ(check.failures(), 0u) << all_failures(check);
  for (const FigureCheck& c : check.checks) EXPECT_TRUE(c.checked) << c.name();
}

}  // namespace
}  // namespace clothcmp
