// Hardening of the pictures through the command line (docs/hardening.md): the output path never
// reaches a shell (--animation runs ffmpeg with an argument vector), and --frames outside
// the runs' frames is bad input, refused before anything is written. On saved runs of a
// 0.1 s sphere drape at 10x10 (frames 0 to 9), compared with --runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_process.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;

// The directory on PATH holding `name`, or empty.
fs::path on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "";
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', begin), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(begin, end - begin)) / name;
    std::error_code error;
    if (!candidate.parent_path().empty() && fs::is_regular_file(candidate, error)) return candidate;
    begin = end + 1;
  }
  return {};
}

// Lines of `text` that are not empty.
std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    if (end > begin) out.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return out;
}

class CliHardeningPictures : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    scene_ = dir_ / "short.json";
    cli_process::write_short_drape(scene_);
    a_ = dir_ / "A";
    b_ = dir_ / "B";
    const Result ra = clothcmp({"run", scene_.string(), "-o", a_.string(), "-q"});
    ASSERT_EQ(ra.exit_code, 0) << ra.err;
    const Result rb =
        clothcmp({"run", scene_.string(), "--solver", "bullet-classic", "-o", b_.string(), "-q"});
    ASSERT_EQ(rb.exit_code, 0) << rb.err;
  }

  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
  std::string runs() const { return a_.string() + "," + b_.string(); }

  // Exit 2, one line on standard error naming the allowed range, nothing written.
  void expect_refused(const Result& r, const fs::path& out) const {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    const std::vector<std::string> err = lines(r.err);
    ASSERT_EQ(err.size(), 1u) << r.err;
    EXPECT_NE(err[0].find("--frames"), std::string::npos) << err[0];
    EXPECT_NE(err[0].find("[0, 9]"), std::string::npos) << err[0];
    EXPECT_FALSE(fs::exists(out)) << out;
  }

  fs::path scene_;
  fs::path a_;
  fs::path b_;
};

TEST_F(CliHardeningPictures, AnOutputPathNeverReachesAShell) {
  // The child runs in the test's working directory; a shell would touch PWNED there (or,
  // after a cd, in the output's directories).
  const fs::path cwd = fs::current_path();
  fs::remove(cwd / "PWNED");
  const fs::path out = dir_ / "x';touch PWNED;'";
  const Result r = clothcmp({"compare", scene_.string(), "--runs", runs(), "-o", out.string(),
                             "--animation", "--frames", "0", "-q"});
  EXPECT_FALSE(fs::exists(cwd / "PWNED"));
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir_)) {
    EXPECT_NE(entry.path().filename(), "PWNED") << entry.path();
  }
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "side_by_side_0000.png"));
}

TEST_F(CliHardeningPictures, AnOutputPathWithAQuoteGetsItsAnimation) {
  const fs::path out = dir_ / "bob's dir" / "compare";
  const Result r = clothcmp({"compare", scene_.string(), "--runs", runs(), "-o", out.string(),
                             "--animation", "--frames", "0", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(out)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos)
        << "a temporary left: " << entry.path();
  }
  if (on_path("ffmpeg").empty()) {
    // Without ffmpeg the frames are kept as PNGs, and the user is told where.
    EXPECT_NE(r.err.find("ffmpeg not found"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::exists(out / "animation" / "frame_0000.png"));
    EXPECT_TRUE(fs::exists(out / "animation" / "frame_0009.png"));
    GTEST_SKIP() << "ffmpeg is not installed: animation.mp4 not checked";
  }
  EXPECT_TRUE(r.err.empty()) << r.err;
  ASSERT_TRUE(fs::exists(out / "animation.mp4"));
  EXPECT_GT(fs::file_size(out / "animation.mp4"), 0u);
  EXPECT_FALSE(fs::exists(out / "animation"));
}

TEST_F(CliHardeningPictures, CompareRefusesFramesTheRunsDoNotHave) {
  for (const std::string frames : {"-1", "10", "-9223372036854775807"}) {
    const fs::path out = dir_ / ("out" + frames);
    SCOPED_TRACE(frames);
    expect_refused(clothcmp({"compare", scene_.string(), "--runs", runs(), "-o", out.string(),
                             "--frames=" + frames, "-q"}),
                   out);
  }
  // The last frame is one of them.
  const fs::path out = dir_ / "last";
  const Result r = clothcmp(
      {"compare", scene_.string(), "--runs", runs(), "-o", out.string(), "--frames=9", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "side_by_side_0009.png"));
}

TEST_F(CliHardeningPictures, RenderRefusesFramesTheRunDoesNotHave) {
  for (const std::string frames : {"-3", "10"}) {
    SCOPED_TRACE(frames);
    const fs::path out = dir_ / ("render" + frames);
    expect_refused(clothcmp({"render", a_.string(), "-o", out.string(), "--frames=" + frames}),
                   out);
    // Nor into its default output directory.
    expect_refused(clothcmp({"render", a_.string(), "--frames=" + frames}), a_ / "render");
  }
  const Result r = clothcmp({"render", a_.string(), "--frames", "0", "9", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(a_ / "render" / "side_by_side_0009.png"));
}

}  // namespace
