// Hardening of what the commands read back and where they write (docs/hardening.md): a
// mis-typed field of a run's summary.json is bad input naming the file and the field; a
// second clothcmp writing an output directory another one holds is refused before it
// writes; `render` finds a run's scene from any working directory.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using nlohmann::json;

class CliHardeningOutputs : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    scene_ = (dir_ / "short.json").string();
    cli_process::write_short_drape(scene_);
  }
  Result clothcmp(const std::vector<std::string>& args) {
    return cli_process::run(CLOTHCMP_BINARY, args, dir_);
  }
  std::size_t lines(const std::string& text) {
    return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  }
  std::string scene_;
};

TEST_F(CliHardeningOutputs, AMistypedSummaryFieldIsBadInputNamingTheFileAndTheField) {
  const std::string a = (dir_ / "A").string(), b = (dir_ / "B").string();
  ASSERT_EQ(clothcmp({"run", scene_, "-o", a, "-q"}).exit_code, 0);
  ASSERT_EQ(clothcmp({"run", scene_, "-o", b, "-q", "--solver", "bullet-classic"}).exit_code, 0);
  struct Case {
    const char* key;
    json value;
    const char* expected;
  };
  const std::vector<Case> cases = {{"label", 5, "/label: expected a string, got 5"},
                                   {"settings", "fast", "/settings: expected an object"},
                                   {"steps", 1.5, "/steps: expected an integer"},
                                   {"wall_seconds", "long", "/wall_seconds: expected a number"}};
  const std::string original = read_text(fs::path(a) / "summary.json");
  for (const Case& c : cases) {
    json summary = json::parse(original);
    summary[c.key] = c.value;
    cli_process::write_text(fs::path(a) / "summary.json", summary.dump());
    const fs::path out = dir_ / "out";
    const Result r = clothcmp({"compare", scene_, "--runs", a + "," + b, "-o", out.string(), "-q"});
    EXPECT_EQ(r.exit_code, 2) << c.key << ": " << r.err;
    EXPECT_NE(r.err.find("summary.json: " + std::string(c.expected)), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("json.exception"), std::string::npos) << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST_F(CliHardeningOutputs, ASecondWriterOfAnOutputDirectoryIsRefusedBeforeItWrites) {
  const fs::path out = dir_ / "A";
  fs::create_directories(out);
  // Another process's lock, held here the way clothcmp takes it.
  const int fd = open((out / ".clothcmp.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(write(fd, "4242", 4), 4);
  ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"run", scene_, "-o", out.string(), "-q"},
           {"compare", scene_, "--no-refine", "-o", out.string(), "-q"}}) {
    const Result r = clothcmp(args);
    EXPECT_EQ(r.exit_code, 2) << args[0] << ": " << r.err;
    EXPECT_NE(r.err.find(out.string() + ": another clothcmp (pid 4242) is writing there"),
              std::string::npos)
        << r.err;
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(out)) files.push_back(entry.path().filename());
    EXPECT_EQ(files, std::vector<std::string>{".clothcmp.lock"}) << args[0];
  }
  close(fd);  // released: the next one writes
  const Result r = clothcmp({"run", scene_, "-o", out.string(), "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

TEST_F(CliHardeningOutputs, RenderFindsTheRunsSceneFromAnyWorkingDirectory) {
  // The run is made with a scene path relative to dir_, then drawn from elsewhere.
  const fs::path elsewhere = dir_ / "elsewhere";
  fs::create_directories(elsewhere);
  const Result made =
      cli_process::run(CLOTHCMP_BINARY, {"run", "short.json", "-o", "runs/A", "-q"}, dir_, dir_);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const Result drawn = cli_process::run(
      CLOTHCMP_BINARY, {"render", (dir_ / "runs/A").string(), "-o", "../pictures", "-q"}, dir_,
      elsewhere);
  EXPECT_EQ(drawn.exit_code, 0) << drawn.err;
  EXPECT_TRUE(fs::exists(dir_ / "pictures")) << drawn.out;
}

}  // namespace
