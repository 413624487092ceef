// `clothcmp sweep --plan` with hostile paths (issue 23, defect 3; docs/hardening.md): GNU
// parallel reads a plan one job per line, so an -o holding a line break split a quoted word
// into a job of its own (`-o $'a\ntouch PWN #'` ran `touch PWN`). A control character in
// any path the plan writes is refused (exit 2, one line naming the flag and the character,
// nothing written); a path with spaces and quotes still gives one job per line.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/sweep/plan.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using cli_process::lines_of;
using cli_process::read_text;
using cli_process::Result;

const std::string kSmallScene = std::string(CLOTHCMP_SOURCE_DIR) + "/tests/data/sweep_small.json";

class SweepPlanHostile : public ScratchDirTest {
 protected:
  // The issue's plan: one mycloth family at 1 and 2 steps, a reference at 4.
  Result plan(const std::string& output_dir) {
    return cli_process::run(CLOTHCMP_BINARY,
                            {"sweep", kSmallScene, "--solvers", "mycloth", "--steps", "1,2",
                             "--reference-factor", "2", "-o", output_dir, "--plan", "p.txt"},
                            dir_, dir_);
  }
};

TEST_F(SweepPlanHostile, AControlCharacterInTheOutputDirectoryIsRefusedAndNothingWritten) {
  for (const std::string& output_dir :
       {std::string("a\ntouch PWN #"), std::string("a\rb"), std::string("esc\x1b[2Jdir"),
        std::string("del\x7f"), std::string("tab\there")}) {
    SCOPED_TRACE(output_dir);
    const Result r = plan(output_dir);
    EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
    ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find("-o: "), std::string::npos) << r.err;
    char code[8];
    std::snprintf(code, sizeof code, "0x%02x",
                  static_cast<unsigned char>(
                      output_dir[output_dir.find_first_of(std::string("\n\r\x1b\x7f\t"))]));
    EXPECT_NE(r.err.find(code), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "p.txt"));
    EXPECT_FALSE(fs::exists(dir_ / output_dir));
    EXPECT_FALSE(fs::exists(dir_ / "PWN"));
  }
}

TEST_F(SweepPlanHostile, APathWithSpacesAndQuotesGivesOneJobPerLine) {
  const std::string output_dir = "it's a \"dir\" #1";
  const Result r = plan(output_dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::vector<std::string> lines = lines_of(read_text(dir_ / "p.txt"));
  ASSERT_EQ(lines.size(), 3u);  // 1 and 2 steps, the reference at 4
  for (const std::string& line : lines) {
    for (char c : line) {
      EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7f) << line;
    }
    const std::vector<std::string> words = clothcmp::shell_split(line);
    ASSERT_EQ(words.size(), 8u) << line;
    EXPECT_EQ(fs::path(words[6]).parent_path(), fs::absolute(dir_ / output_dir / "runs"));
  }
}

}  // namespace
