// `clothcmp run` end to end: the files it writes, that they read back to exactly what an
// in-process mycloth run computes, determinism, frame selection, a run that blows up
// (exit 3, status "failed") and bad --frames (exit 2, nothing written).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace {

namespace fs = std::filesystem;
using clothcmp::Vec3;

using test_files::read_text;

using test_files::write_text;

// The CS184 sphere scene (self-collision on, as CS184 runs it) with extra sections.
std::string sphere_scene_with(const std::string& extra_sections) {
  std::string text = read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/cs184/sphere.json");
  const auto end = text.rfind('}');
  return text.substr(0, end) + ", " + extra_sections + "}\n";
}

class RunCommand : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    short_scene_ = dir_ / "short.json";
    write_text(short_scene_, sphere_scene_with(R"("simulation": {"duration": 0.1})"));
  }

  // Runs clothcmp quietly; returns its exit code.
  static int clothcmp(const std::string& arguments) {
    const std::string command =
        std::string("'") + CLOTHCMP_BINARY + "' -q " + arguments + " >/dev/null 2>&1";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  int run(const fs::path& scene, const fs::path& out, const std::string& more = "") const {
    return clothcmp("run '" + scene.string() + "' -o '" + out.string() + "' " + more);
  }

  fs::path short_scene_;
};

std::vector<Vec3> obj_vertices(const fs::path& path) {
  std::vector<Vec3> vertices;
  std::istringstream in(read_text(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) != 0) continue;
    const char* p = line.c_str() + 2;
    char* end = nullptr;
    Vec3 v;
    for (int axis = 0; axis < 3; ++axis) {
      v[axis] = std::strtod(p, &end);
      p = end;
    }
    vertices.push_back(v);
  }
  return vertices;
}

TEST_F(RunCommand, WritesFilesThatReadBackToTheInProcessRun) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(run(short_scene_, out), 0);
  for (const char* name : {"states.bin", "frames.csv", "final.obj", "summary.json"}) {
    EXPECT_TRUE(fs::is_regular_file(out / name)) << name;
  }

  // The same scene, in process.
  const clothcmp::SceneDef scene = clothcmp::load_scene(short_scene_.string());
  const clothcmp::Model model = clothcmp::build_model(scene);
  ASSERT_EQ(model.frame_count, 9);
  ASSERT_TRUE(scene.mycloth.self_collision);
  const mycloth::Options options = mycloth::options_from(scene);
  const auto solver = mycloth::make_solver(model, options);
  std::vector<std::vector<Vec3>> expected = {model.initial_positions};
  for (int f = 1; f <= model.frame_count; ++f) {
    for (int s = 0; s < options.steps_per_frame; ++s) solver->step();
    expected.emplace_back(solver->positions().begin(), solver->positions().end());
  }
  std::vector<Vec3> velocity(model.vertex_count());
  solver->velocities(velocity);

  const std::vector<clothcmp::StoredFrame> frames = clothcmp::read_states(out / "states.bin");
  ASSERT_EQ(frames.size(), 10u);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    EXPECT_EQ(frames[f].frame, static_cast<std::int64_t>(f));
    EXPECT_NEAR(frames[f].time, f / 90.0, 1e-12);
    // Bit-identical positions at every frame (operator== on doubles).
    EXPECT_TRUE(frames[f].positions == expected[f]) << "frame " << f;
  }
  EXPECT_TRUE(frames.back().velocities == velocity);
  // final.obj holds the last frame's vertices, exactly (shortest round-trip decimals).
  EXPECT_TRUE(obj_vertices(out / "final.obj") == frames.back().positions);

  // frames.csv: a header and one row per frame.
  std::istringstream csv(read_text(out / "frames.csv"));
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 10);

  const nlohmann::json summary = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["solver"], "mycloth");
  EXPECT_EQ(summary["label"], "mycloth");
  EXPECT_EQ(summary["spec"], "mycloth");
  EXPECT_EQ(summary["options"]["integrator"], "verlet");
  EXPECT_EQ(summary["options"]["steps_per_frame"], 30);
  EXPECT_EQ(summary["steps"], 270);
  EXPECT_EQ(summary["frames"], 9);
}

TEST_F(RunCommand, TwoRunsAreBitIdentical) {
  ASSERT_EQ(run(short_scene_, dir_ / "a"), 0);
  ASSERT_EQ(run(short_scene_, dir_ / "b"), 0);
  for (const char* name : {"states.bin", "frames.csv", "final.obj"}) {
    const std::string a = read_text(dir_ / "a" / name);
    EXPECT_FALSE(a.empty()) << name;
    EXPECT_TRUE(a == read_text(dir_ / "b" / name)) << name;
  }
}

TEST_F(RunCommand, FrameSelectionStoresOnlyThoseFrames) {
  ASSERT_EQ(run(short_scene_, dir_ / "all"), 0);
  const auto all = clothcmp::read_states(dir_ / "all" / "states.bin");
  ASSERT_EQ(all.size(), 10u);

  ASSERT_EQ(run(short_scene_, dir_ / "last", "--frames last"), 0);
  const auto last = clothcmp::read_states(dir_ / "last" / "states.bin");
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last[0].frame, 9);
  EXPECT_TRUE(last[0].positions == all[9].positions);

  ASSERT_EQ(run(short_scene_, dir_ / "some", "--frames 0 5"), 0);
  const auto some = clothcmp::read_states(dir_ / "some" / "states.bin");
  ASSERT_EQ(some.size(), 2u);
  EXPECT_EQ(some[0].frame, 0);
  EXPECT_EQ(some[1].frame, 5);
  EXPECT_TRUE(some[0].positions == all[0].positions);
  EXPECT_TRUE(some[1].positions == all[5].positions);
  // frames.csv still has every frame.
  EXPECT_EQ(read_text(dir_ / "some" / "frames.csv"), read_text(dir_ / "all" / "frames.csv"));
}

TEST_F(RunCommand, BadFramesValueExitsTwoAndWritesNothing) {
  for (const char* frames : {"abc", "10", "-1", "5x"}) {
    const fs::path out = dir_ / (std::string("bad_") + frames);
    EXPECT_EQ(run(short_scene_, out, std::string("--frames '") + frames + "'"), 2) << frames;
    EXPECT_FALSE(fs::exists(out)) << frames;
  }
}

// Stiff springs with a step far too large (ks 1e12 N/m, dt = 1/90 s, omega dt ~ 5e4):
// the pinned corners start the stretch and the explicit step explodes within a few steps.
// With self-collision the hash range check stops it first; without, the finite check.
TEST_F(RunCommand, BlowUpExitsThreeWithFailedSummary) {
  for (const char* self_collision : {"true", "false"}) {
    std::string text = read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/cs184/pinned2.json");
    text = text.substr(0, text.rfind('}')) +
           R"(, "simulation": {"duration": 0.5, "steps_per_frame": 1},
                "mycloth": {"deformation_cap": false, "self_collision": )" +
           self_collision + "}}";
    const auto ks = text.find("5000.0");
    ASSERT_NE(ks, std::string::npos);
    text.replace(ks, 6, "1e12");
    const fs::path scene = dir_ / (std::string("blowup_") + self_collision + ".json");
    write_text(scene, text);
    ASSERT_EQ(clothcmp::load_scene(scene.string()).cloth.ks, 1e12);

    const fs::path out = dir_ / (std::string("out_") + self_collision);
    ASSERT_EQ(run(scene, out), 3) << self_collision;
    const nlohmann::json summary = nlohmann::json::parse(read_text(out / "summary.json"));
    EXPECT_EQ(summary["status"], "failed");
    const nlohmann::json& failure = summary["failure"];
    ASSERT_TRUE(failure.is_object());
    EXPECT_GT(failure["time"].get<double>(), 0.0);
    EXPECT_LE(failure["time"].get<double>(), 0.5);
    EXPECT_GE(failure["vertex"].get<int>(), 0);
    EXPECT_LT(failure["vertex"].get<int>(), 2500);
    EXPECT_FALSE(failure["reason"].get<std::string>().empty());
    EXPECT_LT(summary["frames"].get<int>(), 45);  // stopped before the end
    // What was written up to the failure still reads back, and is finite.
    const auto frames = clothcmp::read_states(out / "states.bin");
    ASSERT_FALSE(frames.empty());
    EXPECT_EQ(frames.back().frame, summary["frames"].get<int>());
    for (const Vec3& x : frames.back().positions) EXPECT_TRUE(x.allFinite());
  }
}

}  // namespace
