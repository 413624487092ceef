// Output directories someone else prepared, and commits cut short (issue 23's defects 1,
// 6, 7, 10 and 11; docs/hardening.md): a link planted where clothcmp writes (RUN/render,
// its lock file) is refused and nothing is written through it; no lock file stays behind;
// `compare --runs` never writes over one of its runs; and `run` or `compare` killed at
// any step of its commit leaves a directory that, once the next command takes its lock,
// is the new one whole, while SIGINT at any step waits for the commit to end.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/run/output_dir.h"
#include "short_drape_cli.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using cli_process::write_text;

// Every entry under `dir`, relative path -> content ("<dir>" for a directory, "-> T" for
// a link to T); summary.json's timings, which differ between two runs of the same scene,
// left out.
std::map<std::string, std::string> contents(const fs::path& dir) {
  std::map<std::string, std::string> entries;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const std::string name = entry.path().lexically_relative(dir).string();
    if (entry.is_symlink()) {
      entries[name] = "-> " + fs::read_symlink(entry.path()).string();
    } else if (entry.is_directory()) {
      entries[name] = "<dir>";
    } else if (entry.path().filename() == "summary.json") {
      nlohmann::json summary = nlohmann::json::parse(read_text(entry.path()), nullptr, false);
      if (summary.is_object()) {
        summary.erase("wall_seconds");
        summary.erase("microseconds_per_step");
      }
      entries[name] = summary.dump();
    } else {
      entries[name] = read_text(entry.path());
    }
  }
  return entries;
}

class CliHostileOutputs : public ShortDrapeCliTest {
 protected:
  void SetUp() override {
    ShortDrapeCliTest::SetUp();
    victim_ = dir_ / "victim.txt";
    write_text(victim_, "victim");
  }
  void TearDown() override {
    unsetenv("CLOTHCMP_FAULT_COMMIT_STEP");
    ShortDrapeCliTest::TearDown();
  }
  // `clothcmp run` of the short scene into `out`, with extra arguments.
  Result run(const fs::path& out, const std::string& solver = "mycloth") const {
    return clothcmp({"run", scene_.string(), "--solver", solver, "-o", out.string(), "-q"});
  }
  Result compare(const fs::path& a, const fs::path& b, const fs::path& out) const {
    return clothcmp({"compare", scene_.string(), "--runs", a.string() + "," + b.string(), "-o",
                     out.string(), "-q", "--panel-size", "64", "48"});
  }

  fs::path victim_;
};

TEST_F(CliHostileOutputs, ALinkedRenderDirectoryOrLockFileIsRefusedNotFollowed) {
  const fs::path sent = dir_ / "sent";
  ASSERT_EQ(run(sent).exit_code, 0);
  const fs::path elsewhere = dir_ / "elsewhere";
  fs::create_directories(elsewhere);
  fs::create_symlink(elsewhere, sent / "render");
  Result r = clothcmp({"render", sent.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("render: expected a directory for the outputs, found a symbolic link"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::is_empty(elsewhere));

  fs::remove(sent / "render");
  fs::create_directories(sent / "render");
  fs::create_symlink(victim_, sent / "render" / ".clothcmp.lock");
  r = clothcmp({"render", sent.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(".clothcmp.lock: expected clothcmp's lock file, found a symbolic link"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(read_text(victim_), "victim");
  EXPECT_EQ(contents(sent / "render").size(), 1u);  // the link alone: no picture written
}

TEST_F(CliHostileOutputs, APlantedPictureLinkIsRefusedAndTheVictimKept) {
  const fs::path sent = dir_ / "sent";
  ASSERT_EQ(run(sent).exit_code, 0);
  fs::create_directories(sent / "render");
  fs::create_symlink(victim_, sent / "render" / "side_by_side_0000.png");
  const Result r = clothcmp({"render", sent.string(), "-q"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("side_by_side_0000.png: expected a regular file or nothing there, found a "
                       "symbolic link"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(read_text(victim_), "victim");
  EXPECT_EQ(contents(sent / "render").size(), 1u);
}

TEST_F(CliHostileOutputs, NoLockFileStaysAndTwoRunsOfOneSceneHoldTheSameFiles) {
  ASSERT_EQ(run(dir_ / "first").exit_code, 0);
  ASSERT_EQ(run(dir_ / "second").exit_code, 0);
  EXPECT_FALSE(fs::exists(fs::symlink_status(dir_ / "first" / ".clothcmp.lock")));
  EXPECT_EQ(contents(dir_ / "first"), contents(dir_ / "second"));
}

TEST_F(CliHostileOutputs, CompareNeverWritesIntoOneOfItsRuns) {
  const fs::path a = dir_ / "A", b = dir_ / "B";
  ASSERT_EQ(run(a).exit_code, 0);
  ASSERT_EQ(run(b, "bullet-classic").exit_code, 0);
  const std::map<std::string, std::string> before = contents(a);
  const Result r = compare(a, b, a);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("is the run directory"), std::string::npos) << r.err;
  EXPECT_EQ(contents(a), before);
}

// `clothcmp run` over an older run (other springs), cut by SIGKILL after each step of its
// commit (journal, 4 removals, 4 renames), then by SIGINT, SIGTERM and SIGHUP: once a
// lock is taken or a reader reads it, the directory is the new run, whole.
TEST_F(CliHostileOutputs, ARunCutAtAnyStepOfItsCommitIsTheNewRunWhole) {
  const fs::path reference = dir_ / "reference", target = dir_ / "target";
  ASSERT_EQ(run(reference).exit_code, 0);
  const std::map<std::string, std::string> expected = contents(reference);
  const std::string older = "mycloth:/cloth/ks=4000";
  for (const std::string fault : {"1:KILL", "2:KILL", "3:KILL", "4:KILL", "5:KILL", "6:KILL",
                                  "7:KILL", "8:KILL", "9:KILL", "2:INT", "6:TERM", "9:HUP"}) {
    SCOPED_TRACE(fault);
    fs::remove_all(target);
    ASSERT_EQ(run(target, older).exit_code, 0);
    setenv("CLOTHCMP_FAULT_COMMIT_STEP", fault.c_str(), 1);
    EXPECT_EQ(run(target).exit_code, -1);  // ended by the signal
    unsetenv("CLOTHCMP_FAULT_COMMIT_STEP");
    if (!fault.ends_with("KILL")) {
      EXPECT_EQ(contents(target), expected);
    }
    // Finished by the next writer's lock, or by a reader.
    if (fault[0] % 2 == 0) {
      const clothcmp::OutputLock lock(target);
    } else {
      const Result r = clothcmp({"render", target.string(), "-o", (dir_ / "pictures").string(),
                                 "-q", "--panel-size", "64", "48"});
      EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    EXPECT_EQ(contents(target), expected);
  }
}

// `compare --runs` over an older comparison of other runs, killed at each step: the new
// comparison whole, its pictures included, none of the older one's left.
TEST_F(CliHostileOutputs, AComparisonCutAtAnyStepOfItsCommitIsTheNewOneWhole) {
  const fs::path a = dir_ / "A", b = dir_ / "B", older = dir_ / "older";
  ASSERT_EQ(run(a).exit_code, 0);
  ASSERT_EQ(run(b, "bullet-classic").exit_code, 0);
  ASSERT_EQ(run(older, "mycloth:/cloth/ks=4000").exit_code, 0);
  const fs::path reference = dir_ / "reference", target = dir_ / "target";
  const fs::path older_comparison = dir_ / "older_comparison";
  ASSERT_EQ(compare(a, b, reference).exit_code, 0);
  ASSERT_EQ(compare(a, older, older_comparison).exit_code, 0);
  const std::map<std::string, std::string> expected = contents(reference);
  ASSERT_NE(contents(older_comparison), expected);
  for (int step = 1; step <= 14; ++step) {
    SCOPED_TRACE("killed after step " + std::to_string(step));
    fs::remove_all(target);
    fs::copy(older_comparison, target, fs::copy_options::recursive);
    setenv("CLOTHCMP_FAULT_COMMIT_STEP", (std::to_string(step) + ":KILL").c_str(), 1);
    EXPECT_EQ(compare(a, b, target).exit_code, -1);  // ended by SIGKILL
    unsetenv("CLOTHCMP_FAULT_COMMIT_STEP");
    { const clothcmp::OutputLock lock(target); }
    EXPECT_EQ(contents(target), expected);
  }
}

}  // namespace
