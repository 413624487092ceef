// A cloth that starts inside a collider through the commands (docs/hardening.md): `run` and
// `compare` exit 2 with one line naming the scene file, the collider's JSON path, how many
// vertices and how deep, and write nothing; a run's scene override that moves the sphere into
// the cloth is named by its run; the scene's simulation.allow_initial_penetration runs it.
// Every scene shipped under scenes/ and tests/ still prepares every default run.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/run/solvers.h"
#include "core/scene.h"
#include "scratch_dir.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;
using cli_process::Result;
using nlohmann::json;

// The sphere of the short drape, raised so that its top is 0.1 m above the cloth.
const char* const kRaisedSphere = "[0.5,0.9,0.5]";

class CliInitialContact : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    short_ = dir_ / "short.json";
    cli_process::write_short_drape(short_);
  }
  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
  // The short drape with the sphere through the cloth, and `simulation` merged in.
  fs::path sphere_through_cloth(const json& simulation = json::object()) const {
    json scene = json::parse(cli_process::read_text(short_));
    scene["sphere"]["origin"] = json::parse(kRaisedSphere);
    scene["simulation"].update(simulation);
    const fs::path path = dir_ / "inside.json";
    cli_process::write_text(path, scene.dump(2));
    return path;
  }
  fs::path short_;
};

void expect_one_line_refusal(const Result& r, const std::string& start) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_NE(r.err.find(start), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" of 100 free vertices inside it, up to "), std::string::npos) << r.err;
}

TEST_F(CliInitialContact, RunRefusesTheSceneAndWritesNothing) {
  const fs::path scene = sphere_through_cloth();
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"run", scene.string(), "-o", out.string(), "-q"});
  expect_one_line_refusal(r, scene.string() + ": /sphere: expected the cloth to start outside");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliInitialContact, CompareNamesTheRunWhoseOverrideMovesTheSphere) {
  json scene = json::parse(cli_process::read_text(short_));
  scene["compare"]["runs"] = {"mycloth",
                              {{"solver", "mycloth"},
                               {"label", "moved"},
                               {"scene", {{"sphere", {{"origin", json::parse(kRaisedSphere)}}}}}}};
  const fs::path path = dir_ / "moved.json";
  cli_process::write_text(path, scene.dump(2));
  const fs::path out = dir_ / "cmp";
  const Result r = clothcmp(
      {"compare", path.string(), "--no-refine", "--no-pictures", "-o", out.string(), "-q"});
  expect_one_line_refusal(r, path.string() + " (run moved): /sphere: ");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliInitialContact, TheSceneThatAllowsItRuns) {
  const fs::path scene = sphere_through_cloth({{"allow_initial_penetration", true}});
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"run", scene.string(), "-o", out.string(), "-q"});
  // It runs: to its end, or until a stability rule stops it (exit 3); not bad input.
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.exit_code << r.err;
  EXPECT_EQ(r.err.find("expected the cloth to start"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

// Every scene file under scenes/ and tests/ (those that load: tests/data/bad_scenes are
// refused for what they hold), with its own runs or the default ones.
TEST(ShippedScenes, EveryOneStillPreparesItsRuns) {
  int scenes = 0;
  for (const char* root : {"scenes", "tests"}) {
    for (const auto& entry :
         fs::recursive_directory_iterator(fs::path(CLOTHCMP_SOURCE_DIR) / root)) {
      if (!entry.is_regular_file() || entry.path().extension() != ".json") continue;
      SceneDef scene;
      try {
        scene = load_scene(entry.path().string());
      } catch (const SceneError&) {
        continue;  // not a scene, or a bad one on purpose
      }
      ++scenes;
      const std::vector<RunSpec> runs =
          scene.compare.runs.empty() ? default_runs("test") : scene.compare.runs;
      EXPECT_NO_THROW(prepare_runs(runs, scene)) << entry.path();
    }
  }
  // The 5 CS184 scenes, the 2 drapes and the 14 hard cases at least.
  EXPECT_GE(scenes, 21);
}

}  // namespace
}  // namespace clothcmp
