#pragma once
// The fixture of the CLI tests that need quick runs: a directory of the test's own
// (ScratchDirTest), the short drape of cli_process::write_short_drape in it as scene_,
// the clothcmp binary run there, and `clothcmp run` of that scene.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cli_process.h"
#include "scratch_dir.h"

class ShortDrapeCliTest : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    scene_ = dir_ / "short.json";
    cli_process::write_short_drape(scene_);
  }

  cli_process::Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
  // `clothcmp run` of the short scene with `solver` into dir_/name, expected to exit so.
  std::filesystem::path make_run(const std::string& name, const std::string& solver,
                                 int expected_exit = 0) const {
    const std::filesystem::path out = dir_ / name;
    const cli_process::Result r =
        clothcmp({"run", scene_.string(), "--solver", solver, "-o", out.string(), "-q"});
    EXPECT_EQ(r.exit_code, expected_exit) << r.err;
    return out;
  }

  std::filesystem::path scene_;
};
