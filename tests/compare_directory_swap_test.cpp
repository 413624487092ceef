// Replacing a baseline directory whole (compare/regress/directory_swap.h), by an exchange or
// by two renames where there is none, and putting back what an update killed between its
// renames left beside it (issue 23, defect 8): with the baseline missing, the DIR.old-PID
// of a dead process becomes the baseline again; with the baseline present, such leftovers
// and unfinished DIR.tmp-PID are removed; what belongs to a live process, and a link of
// such a name, is left alone.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/regress/directory_swap.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;
using cli_process::dead_pid;
using test_files::read_text;
using test_files::write_text;

// A directory holding one file, `marker`, with `text`.
void make_dir(const fs::path& dir, const std::string& text) {
  fs::create_directories(dir);
  write_text(dir / "marker", text);
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

class DirectorySwap : public ScratchDirTest {
 protected:
  fs::path beside(const std::string& suffix, pid_t pid) const {
    return dir_ / ("scene" + suffix + std::to_string(pid));
  }
  fs::path baseline() const { return dir_ / "scene"; }
};

TEST_F(DirectorySwap, TheNewDirectoryTakesThePlaceOfTheOldAndNothingIsLeftBeside) {
  make_dir(dir_ / "fresh", "new");
  swap_in_directory(dir_ / "fresh", baseline());  // no old one: a rename
  EXPECT_EQ(read_text(baseline() / "marker"), "new");
  make_dir(dir_ / "fresh", "newer");
  swap_in_directory(dir_ / "fresh", baseline());
  EXPECT_EQ(read_text(baseline() / "marker"), "newer");
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"scene"});
}

// The way without an exchange: the same result, and a failed second rename leaves the old
// directory in place.
TEST_F(DirectorySwap, WithoutAnExchangeTwoRenamesGiveTheSameAndAFailureKeepsTheOld) {
  make_dir(baseline(), "old");
  make_dir(dir_ / "fresh", "new");
  swap_by_renames(dir_ / "fresh", baseline());
  EXPECT_EQ(read_text(baseline() / "marker"), "new");
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"scene"});
  EXPECT_THROW(swap_by_renames(dir_ / "missing", baseline()), fs::filesystem_error);
  EXPECT_EQ(read_text(baseline() / "marker"), "new");
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"scene"});
}

TEST_F(DirectorySwap, AnOldDirectoryOfADeadUpdateIsPutBackWhenTheBaselineIsMissing) {
  const pid_t dead = dead_pid();
  ASSERT_GT(dead, 0);
  make_dir(beside(".old-", dead), "old");
  const std::vector<std::string> notes = recover_swapped_directory(baseline());
  EXPECT_EQ(read_text(baseline() / "marker"), "old");
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"scene"});
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("put back from scene.old-" + std::to_string(dead)), std::string::npos)
      << notes[0];
}

TEST_F(DirectorySwap, LeftoversOfDeadUpdatesAreRemovedWhenTheBaselineIsPresent) {
  const pid_t dead = dead_pid();
  ASSERT_GT(dead, 0);
  make_dir(baseline(), "current");
  make_dir(beside(".old-", dead), "old");
  make_dir(beside(".tmp-", dead), "unfinished");
  EXPECT_EQ(recover_swapped_directory(baseline()).size(), 2u);
  EXPECT_EQ(read_text(baseline() / "marker"), "current");
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"scene"});
}

TEST_F(DirectorySwap, WhatALiveProcessOrALinkHoldsIsLeftAlone) {
  const pid_t dead = dead_pid();
  ASSERT_GT(dead, 0);
  make_dir(dir_ / "elsewhere", "not a baseline");
  // An update of this process (alive) between its renames, and a link planted where a
  // dead update's directory would be: neither is moved or removed.
  make_dir(beside(".old-", getpid()), "being replaced");
  fs::create_directory_symlink(dir_ / "elsewhere", beside(".old-", dead));
  EXPECT_TRUE(recover_swapped_directory(baseline()).empty());
  EXPECT_FALSE(fs::exists(baseline()));
  EXPECT_EQ(read_text(beside(".old-", getpid()) / "marker"), "being replaced");
  EXPECT_TRUE(fs::is_symlink(beside(".old-", dead)));
  EXPECT_EQ(read_text(dir_ / "elsewhere" / "marker"), "not a baseline");
}

}  // namespace
}  // namespace clothcmp
