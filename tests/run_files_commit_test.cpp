// A FileSet's commit as a whole (core/file_set.h): nothing written through a planted link,
// a commit cut at any of its steps by SIGKILL completed by complete_interrupted_commit(),
// one cut by SIGINT finished before the process ends, a hostile journal refused without
// a file moved, and the temporaries of dead processes removed, links not followed.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "cli_process.h"
#include "core/file_set.h"
#include "core/run_files.h"
#include "core/text.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace {

namespace fs = std::filesystem;
using test_files::read_text;
using test_files::write_text;

// Every regular file under `dir` (relative path -> content), the journal and temporaries
// included, so that a leftover shows.
std::map<std::string, std::string> contents(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (fs::is_regular_file(entry.symlink_status()))
      files[entry.path().lexically_relative(dir).string()] = read_text(entry.path());
  }
  return files;
}
using cli_process::dead_pid;

class RunFilesCommit : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    run_ = dir_ / "run";
    fs::create_directories(run_ / "obj");
    victim_ = dir_ / "victim.txt";
    write_text(victim_, "victim");
  }

  // The older run: three files, an obj/ frame the new one does not write, and the summary.
  void write_old() {
    write_text(run_ / "states.bin", "old states");
    write_text(run_ / "frames.csv", "old frames");
    write_text(run_ / "obj" / "frame_0001.obj", "old frame");
    write_text(run_ / "summary.json", "old summary");
  }
  // The newer run, committed: two files replaced, one new, the obj/ frame removed.
  void commit_new() const {
    clothcmp::FileSet files;
    files.remove_on_commit(run_ / "obj" / "frame_0001.obj");
    files.add(run_ / "states.bin", "new states");
    files.add(run_ / "frames.csv", "new frames");
    files.add(run_ / "final.obj", "new mesh");
    files.add(run_ / "summary.json", "new summary");
    files.commit();
  }
  static std::map<std::string, std::string> old_files() {
    return {{"states.bin", "old states"},
            {"frames.csv", "old frames"},
            {"obj/frame_0001.obj", "old frame"},
            {"summary.json", "old summary"}};
  }
  static std::map<std::string, std::string> new_files() {
    return {{"states.bin", "new states"},
            {"frames.csv", "new frames"},
            {"final.obj", "new mesh"},
            {"summary.json", "new summary"}};
  }
  // commit_new() in a child that `fault` (CLOTHCMP_FAULT_COMMIT_STEP) ends; its wait status.
  int commit_in_child(const std::string& fault) const {
    const pid_t pid = fork();
    if (pid == 0) {
      clothcmp::install_temporary_cleanup();
      setenv("CLOTHCMP_FAULT_COMMIT_STEP", fault.c_str(), 1);
      try {
        commit_new();
      } catch (...) {
        _exit(1);
      }
      _exit(0);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return status;
  }

  fs::path run_;
  fs::path victim_;
};

TEST_F(RunFilesCommit, APlantedTemporaryIsReplacedNotWrittenThrough) {
  const fs::path destination = run_ / "summary.json";
  fs::create_symlink(victim_, destination.string() + ".tmp-" + std::to_string(getpid()));
  clothcmp::write_file_atomically(destination, "new");
  EXPECT_EQ(read_text(victim_), "victim");
  EXPECT_EQ(read_text(destination), "new");
  EXPECT_FALSE(fs::is_symlink(destination));
}

TEST_F(RunFilesCommit, ADestinationThatIsALinkIsRefusedBeforeAnythingIsWritten) {
  const fs::path destination = run_ / "side_by_side_0027.png";
  fs::create_symlink(victim_, destination);
  try {
    clothcmp::write_file_atomically(destination, "png");
    ADD_FAILURE() << "a link as the destination was replaced";
  } catch (const clothcmp::BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("found a symbolic link"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_text(victim_), "victim");
  EXPECT_TRUE(fs::is_symlink(destination));
  EXPECT_EQ(contents(run_).size(), 0u);  // no temporary left either
}

TEST_F(RunFilesCommit, ACommitReplacesTheOlderFilesAndLeavesNoJournal) {
  write_old();
  commit_new();
  EXPECT_EQ(contents(run_), new_files());
}

// Each step of the commit (journal, 5 removals, 4 renames) cut by SIGKILL: before it is
// completed a reader finds the old run whole or no summary; completed, the new run whole.
TEST_F(RunFilesCommit, ACommitKilledAtAnyStepIsCompletedByTheNext) {
  for (int step = 1; step <= 10; ++step) {
    SCOPED_TRACE("killed after step " + std::to_string(step));
    fs::remove_all(run_);
    fs::create_directories(run_ / "obj");
    write_old();
    const int status = commit_in_child(std::to_string(step) + ":KILL");
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;
    const std::map<std::string, std::string> cut = contents(run_);
    if (cut.contains("summary.json")) {
      EXPECT_EQ(cut.at("summary.json"), step == 1 ? "old summary" : "new summary");
    }
    EXPECT_TRUE(clothcmp::complete_interrupted_commit(run_));
    EXPECT_EQ(contents(run_), new_files());
    EXPECT_FALSE(clothcmp::complete_interrupted_commit(run_));  // nothing left to do
  }
}

// SIGINT waits for the commit: the process ends by it, the new run in place, whole.
TEST_F(RunFilesCommit, ASigintDuringACommitWaitsForItsEnd) {
  for (int step : {1, 4, 8}) {
    SCOPED_TRACE("SIGINT after step " + std::to_string(step));
    write_old();
    const int status = commit_in_child(std::to_string(step) + ":INT");
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << status;
    EXPECT_EQ(contents(run_), new_files());
  }
}

TEST_F(RunFilesCommit, AHostileJournalIsRefusedAndNothingMoves) {
  const std::string pid = std::to_string(dead_pid());
  write_text(run_ / ("summary.json.tmp-" + pid), "planted");
  fs::create_symlink(dir_, run_ / "up");
  const std::string journals[] = {
      R"({"version":1,"renames":[],"removals":["../victim.txt"]})",
      R"({"version":1,"renames":[],"removals":[")" + victim_.string() + R"("]})",
      R"({"version":1,"renames":[],"removals":["up/victim.txt"]})",
      R"({"version":1,"renames":[["summary.json.tmp-)" + pid +
          R"(","../victim.txt"]],"removals":[]})",
      R"({"version":1,"renames":[["summary.json.tmp-)" + pid + R"(","states.bin"]],"removals":[]})",
      R"({"version":2,"renames":[],"removals":[]})",
      R"({"version":1,"renames":[[[[[[[[[[[]]]]]]]]]]],"removals":[]})",
  };
  for (const std::string& journal : journals) {
    SCOPED_TRACE(journal);
    write_text(run_ / clothcmp::kCommitJournal, journal);
    EXPECT_THROW(clothcmp::complete_interrupted_commit(run_), clothcmp::BadInput);
    EXPECT_EQ(read_text(victim_), "victim");
    EXPECT_EQ(read_text(run_ / ("summary.json.tmp-" + pid)), "planted");
  }
  fs::remove(run_ / clothcmp::kCommitJournal);
  fs::create_symlink(victim_, run_ / clothcmp::kCommitJournal);
  EXPECT_THROW(clothcmp::complete_interrupted_commit(run_), clothcmp::BadInput);
  EXPECT_EQ(read_text(victim_), "victim");
}

TEST_F(RunFilesCommit, TemporariesOfDeadProcessesAreRemovedLinksNotFollowed) {
  const std::string dead = std::to_string(dead_pid());
  const std::string alive = std::to_string(getppid());
  write_text(run_ / ("states.bin.tmp-" + dead), "stale");
  write_text(run_ / ("states.bin.tmp-" + alive), "another process's, still writing");
  write_text(run_ / "obj" / ("frame_0001.obj.tmp-" + dead), "stale");
  fs::create_directories(run_ / ("animation.tmp-" + dead) / "inner");
  write_text(run_ / ("animation.tmp-" + dead) / "inner" / "frame.png", "stale");
  fs::create_symlink(victim_, run_ / ("final.obj.tmp-" + dead));
  fs::create_symlink(dir_, run_ / ("render.tmp-" + dead));
  write_text(run_ / "notes.tmp-x", "not a temporary of ours");
  clothcmp::remove_stale_temporaries(run_);
  const std::map<std::string, std::string> expected = {
      {"states.bin.tmp-" + alive, "another process's, still writing"},
      {"notes.tmp-x", "not a temporary of ours"}};
  EXPECT_EQ(contents(run_), expected);
  EXPECT_FALSE(fs::exists(fs::symlink_status(run_ / ("final.obj.tmp-" + dead))));
  EXPECT_FALSE(fs::exists(fs::symlink_status(run_ / ("render.tmp-" + dead))));
  EXPECT_EQ(read_text(victim_), "victim");
  EXPECT_TRUE(fs::is_directory(dir_));
}

TEST_F(RunFilesCommit, ADirectoryOfTheSetReplacesTheOlderOne) {
  fs::create_directories(run_ / "animation");
  write_text(run_ / "animation" / "frame_0007.png", "old");
  clothcmp::FileSet files;
  const fs::path frames = files.add_directory(run_ / "animation");
  write_text(frames / "frame_0000.png", "new");
  files.add(run_ / "summary.json", "new summary");
  files.commit();
  const std::map<std::string, std::string> expected = {{"animation/frame_0000.png", "new"},
                                                       {"summary.json", "new summary"}};
  EXPECT_EQ(contents(run_), expected);
}

}  // namespace
