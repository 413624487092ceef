// The real CLI on every bad scene of tests/data/bad_scenes (the table in bad_scenes.h):
// exit 2, one line on stderr naming the file and the JSON path, and no output directory.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "scratch_dir.h"
#include "test_files.h"
#include "tests/bad_scenes.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;

using testing_data::bad_scene_dir;
using testing_data::bad_scene_name;
using testing_data::BadScene;
using testing_data::kBadScenes;

using test_files::read_text;

// A temporary directory (dir_) for the command's output and standard error.
class SceneCliRun : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    ASSERT_TRUE(fs::is_directory(dir_)) << dir_;
  }

  // Runs `clothcmp run FILE -o DIR/out --quiet`; returns the exit code, stderr in `err`.
  int run(const std::string& file, std::string& err) const {
    const std::string command = std::string("'") + CLOTHCMP_BINARY + "' run '" + file + "' -o '" +
                                (dir_ / "out").string() + "' --quiet >/dev/null 2>'" +
                                (dir_ / "stderr").string() + "'";
    const int status = std::system(command.c_str());
    err = read_text(dir_ / "stderr");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
};

class SceneCli : public SceneCliRun, public testing::WithParamInterface<BadScene> {};

TEST_P(SceneCli, ExitsTwoWithOneLineAndWritesNothing) {
  const BadScene& bad = GetParam();
  const std::string file = (bad_scene_dir() / bad.file).string();
  std::string err;
  EXPECT_EQ(run(file, err), 2) << err;
  ASSERT_FALSE(err.empty());
  EXPECT_EQ(err.find('\n'), err.size() - 1) << err;
  EXPECT_NE(err.find(file + ": " + bad.path + ": "), std::string::npos) << err;
  EXPECT_NE(err.find(bad.expectation), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

INSTANTIATE_TEST_SUITE_P(Files, SceneCli, testing::ValuesIn(kBadScenes), bad_scene_name);

TEST_F(SceneCliRun, MissingFileExitsTwo) {
  const std::string file = (dir_ / "no_such_scene.json").string();
  std::string err;
  EXPECT_EQ(run(file, err), 2) << err;
  EXPECT_EQ(err.find('\n'), err.size() - 1) << err;
  EXPECT_NE(err.find(file + ": cannot open: "), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

}  // namespace
}  // namespace clothcmp
