// The command line's own errors and words (issue 23, defects 17 and 14; docs/hardening.md):
// a mistyped flag or command gets one line with the closest name, a bare `clothcmp` points
// at --help, --threads 0 says what it expected, -o under a file is bad input, each exit 2
// with nothing written; the step option has one name on every solver (Bullet's
// substeps_per_frame an alias of it); `run` prints mm and % as compare does; and
// --max-memory covers the pictures of compare and render, refused up front.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/draw/image.h"
#include "compare/draw/render.h"
#include "compare/run/resources.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using nlohmann::json;

class CliErrors : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    scene_ = dir_ / "short.json";
    cli_process::write_short_drape(scene_);
  }

  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }

  // A usage error: exit 2, one line on standard error holding each of `expected`.
  static void expect_one_line(const Result& r, const std::vector<std::string>& expected) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
    EXPECT_LT(r.err.size(), 400u) << r.err;
    for (const std::string& text : expected)
      EXPECT_NE(r.err.find(text), std::string::npos) << r.err;
  }

  // The summary.json of `clothcmp run` with `solver` into dir_/name.
  json run_summary(const std::string& name, const std::string& solver) const {
    const fs::path out = dir_ / name;
    const Result r =
        clothcmp({"run", scene_.string(), "--solver", solver, "-o", out.string(), "-q"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(read_text(out / "summary.json"), nullptr, false);
  }

  fs::path scene_;
};

TEST_F(CliErrors, MistypedFlagNamesTheClosestAndWritesNothing) {
  const fs::path out = dir_ / "cmp";
  expect_one_line(clothcmp({"compare", scene_.string(), "--solver", "mycloth", "-o", out.string()}),
                  {"compare: unknown flag \"--solver\"", "did you mean \"--solvers\"?"});
  EXPECT_FALSE(fs::exists(out));
  // Its value after "=" is not part of the name; far from every flag, none is offered.
  expect_one_line(clothcmp({"run", scene_.string(), "--obj-sequense=1"}),
                  {"run: unknown flag \"--obj-sequense\"", "did you mean \"--obj-sequence\"?"});
  const Result far = clothcmp({"run", scene_.string(), "--zzzzzzzz"});
  expect_one_line(far, {"unknown flag \"--zzzzzzzz\"", "clothcmp run --help"});
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
}

TEST_F(CliErrors, UnexpectedArgumentIsNamed) {
  expect_one_line(clothcmp({"solvers", scene_.string(), "extra.json"}),
                  {"solvers: unexpected argument \"extra.json\"", "clothcmp solvers --help"});
}

TEST_F(CliErrors, MistypedCommandNamesTheClosest) {
  expect_one_line(clothcmp({"compar", scene_.string()}),
                  {"unknown command \"compar\"", "did you mean \"compare\"?", "run, compare"});
  expect_one_line(clothcmp({"-q", "rnu", scene_.string()}), {"did you mean \"run\"?"});
}

TEST_F(CliErrors, NoCommandPointsAtHelp) {
  expect_one_line(clothcmp({}), {"expected a command", "clothcmp --help"});
  expect_one_line(clothcmp({"-q"}), {"expected a command", "clothcmp --help"});
  EXPECT_EQ(clothcmp({"--help"}).exit_code, 0);
}

TEST_F(CliErrors, WholeNumberFlagsSayWhatTheyExpect) {
  expect_one_line(clothcmp({"compare", scene_.string(), "--threads", "0"}),
                  {"--threads: expected a positive whole number, got \"0\""});
  expect_one_line(clothcmp({"compare", scene_.string(), "--threads", "two"}),
                  {"--threads: expected a positive whole number, got \"two\""});
  expect_one_line(clothcmp({"compare", scene_.string(), "--panel-size", "8", "480"}),
                  {"--panel-size: expected a whole number from 16 to 4096, got \"8\""});
  expect_one_line(clothcmp({"compare", scene_.string(), "--refine", "9"}),
                  {"--refine: expected a whole number from 0 to 6, got \"9\""});
}

TEST_F(CliErrors, OutputUnderAFileIsBadInput) {
  const fs::path file = dir_ / "file";
  cli_process::write_text(file, "not a directory\n");
  const Result under = clothcmp({"run", scene_.string(), "-o", (file / "out").string(), "-q"});
  expect_one_line(under, {"is under \"" + file.string() + "\", a file; expected a directory"});
  expect_one_line(clothcmp({"compare", scene_.string(), "-o", file.string(), "-q"}),
                  {"\"" + file.string() + "\" is a file; expected a directory"});
  EXPECT_EQ(read_text(file), "not a directory\n");
}

TEST_F(CliErrors, StepOptionHasOneNameOnEverySolver) {
  // steps_per_frame on Bullet as on mycloth, recorded under that name; Bullet's older
  // substeps_per_frame is read as it, with the same result, and both at once are refused.
  const json named = run_summary("named", "bullet-classic:steps_per_frame=60");
  const json alias = run_summary("alias", "bullet-classic:substeps_per_frame=60");
  EXPECT_EQ(named["options"]["steps_per_frame"], 60) << named.dump();
  EXPECT_FALSE(named["options"].contains("substeps_per_frame")) << named.dump();
  EXPECT_EQ(alias["options"], named["options"]);
  EXPECT_EQ(alias["steps"], named["steps"]);
  EXPECT_EQ(alias["final"], named["final"]);
  // One run under either name: its automatic label and spec use the one name.
  EXPECT_EQ(alias["label"], "bullet-classic:steps_per_frame=60");
  EXPECT_EQ(alias["spec"], named["spec"]);
  expect_one_line(
      clothcmp({"run", scene_.string(), "--solver",
                "bullet-classic:steps_per_frame=60:substeps_per_frame=60", "-o",
                (dir_ / "both").string()}),
      {"option \"steps_per_frame\" given twice", "\"substeps_per_frame\" is another name"});
  EXPECT_FALSE(fs::exists(dir_ / "both"));

  const Result listed = clothcmp({"solvers"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_EQ(listed.out.find("  substeps_per_frame "), std::string::npos) << listed.out;
  EXPECT_NE(listed.out.find("also accepted as substeps_per_frame"), std::string::npos);
}

TEST_F(CliErrors, RunPrintsMillimetresAndPercent) {
  // Long enough to reach the sphere, so that the penetration is not zero.
  json scene = json::parse(read_text(scene_));
  scene["simulation"]["duration"] = 0.6;
  cli_process::write_text(scene_, scene.dump());
  const fs::path out = dir_ / "run";
  const Result r = clothcmp({"run", scene_.string(), "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::size_t at = r.out.find("max penetration ");
  ASSERT_NE(at, std::string::npos) << r.out;
  double millimetres = -1.0, percent = -1.0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + at, "max penetration %lf mm, max strain %lf %%",
                        &millimetres, &percent),
            2)
      << r.out;
  const json final = json::parse(read_text(out / "summary.json"))["final"];
  const double penetration = final["max_penetration"], strain = final["max_strain"];
  ASSERT_GT(penetration, 0.0);
  EXPECT_NEAR(millimetres, 1e3 * penetration, 5e-3 * 1e3 * penetration) << r.out;
  EXPECT_NEAR(percent, 100.0 * strain, 5e-3 * 100.0 * std::abs(strain)) << r.out;
}

// A PNG header declaring `side` x `side` pixels and nothing after it: the estimate reads
// only the header, so a refusal never gets as far as decoding.
void write_png_header(const fs::path& path, unsigned side) {
  std::string bytes = "\x89PNG\r\n\x1a\n";
  bytes += std::string("\0\0\0\x0d", 4) + "IHDR";
  for (int k = 0; k < 2; ++k) {
    for (int shift = 24; shift >= 0; shift -= 8) bytes += static_cast<char>(side >> shift & 0xff);
  }
  bytes += std::string("\x08\x02\0\0\0", 5);
  cli_process::write_text(path, bytes);
}

TEST_F(CliErrors, CompareCountsItsPicturesAgainstMaxMemory) {
  const fs::path out = dir_ / "cmp";
  const std::vector<std::string> base = {"compare",      scene_.string(),
                                         "--solvers",    "mycloth,mycloth:integrator=xpbd",
                                         "--no-refine",  "-q",
                                         "-o",           out.string(),
                                         "--max-memory", "300M"};
  std::vector<std::string> large = base;
  large.insert(large.end(), {"--panel-size", "4096", "4096"});
  expect_one_line(clothcmp(large), {"drawing the pictures needs about", "2 panels of 4096 x 4096",
                                    "300 MiB allowed (--max-memory)", "--no-pictures"});
  EXPECT_FALSE(fs::exists(out));

  const fs::path texture = dir_ / "big.png";
  write_png_header(texture, 8192);
  std::vector<std::string> textured = base;
  textured.insert(textured.end(), {"--shading", "texture", "--texture", texture.string()});
  expect_one_line(clothcmp(textured), {"a texture of 67108864 pixels", "--max-memory"});
  EXPECT_FALSE(fs::exists(out));

  // Without the pictures, or with the default ones, the same comparison fits.
  large.push_back("--no-pictures");
  const Result without = clothcmp(large);
  EXPECT_EQ(without.exit_code, 0) << without.err;
  const Result fits = clothcmp(base);
  EXPECT_EQ(fits.exit_code, 0) << fits.err;
}

TEST_F(CliErrors, RenderCountsItsPicturesAgainstMaxMemory) {
  const fs::path run = dir_ / "A";
  ASSERT_FALSE(run_summary("A", "mycloth").is_discarded());
  expect_one_line(clothcmp({"render", run.string(), "--panel-size", "4096", "4096", "--max-memory",
                            "300M", "-q"}),
                  {"drawing the pictures needs about", "1 panel of 4096 x 4096", "--max-memory"});
  EXPECT_FALSE(fs::exists(run / "render"));
  const Result fits = clothcmp({"render", run.string(), "--max-memory", "300M", "-q"});
  EXPECT_EQ(fits.exit_code, 0) << fits.err;
  EXPECT_TRUE(fs::exists(run / "render"));
}

// The pictures' estimate against the peak resident set of a real render, where the
// pictures are most of it: a large panel, then a large texture. At least what it took
// (else a limit would let too much start), at most a quarter more.
TEST_F(CliErrors, PictureEstimateBoundsThePeakOfARealRender) {
#ifdef CLOTHCMP_SANITIZED
  GTEST_SKIP() << "a sanitizer's memory is not the estimate's";
#endif
  const fs::path run = dir_ / "A";
  ASSERT_FALSE(run_summary("A", "mycloth").is_discarded());
  const fs::path texture = dir_ / "texture.png";
  clothcmp::render::write_png(texture, clothcmp::render::Image(4096, 4096));
  struct Case {
    int width, height;
    std::uint64_t texture_pixels;
  };
  for (const Case& c : {Case{2048, 2048, 0}, Case{640, 480, 4096u * 4096u}}) {
    std::vector<std::string> arguments = {"render",
                                          run.string(),
                                          "--frames",
                                          "0",
                                          "-q",
                                          "--panel-size",
                                          std::to_string(c.width),
                                          std::to_string(c.height),
                                          "-o",
                                          (dir_ / "render").string()};
    if (c.texture_pixels > 0) {
      arguments.insert(arguments.end(), {"--shading", "texture", "--texture", texture.string()});
    }
    const Result r = clothcmp(arguments);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::uint64_t estimate =
        clothcmp::pictures_need(
            {c.width, c.height, clothcmp::render::RenderOptions{}.supersample, 1, c.texture_pixels})
            .memory;
    const std::uint64_t peak = static_cast<std::uint64_t>(r.peak_resident_kib) * 1024;
    EXPECT_GE(estimate, peak) << c.width << " x " << c.height << ", texture " << c.texture_pixels;
    EXPECT_LE(estimate, peak + peak / 4) << c.width << " x " << c.height;
  }
}

TEST_F(CliErrors, TextureThatIsNotARegularPngIsBadInput) {
  const fs::path run = dir_ / "A";
  ASSERT_FALSE(run_summary("A", "mycloth").is_discarded());
  const fs::path fifo = dir_ / "fifo.png";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  expect_one_line(clothcmp({"render", run.string(), "--texture", fifo.string(), "-q"}),
                  {fifo.string() + ": expected a regular file for --texture"});
  const fs::path text = dir_ / "text.png";
  cli_process::write_text(text, "not a picture, though long enough for a header\n");
  expect_one_line(clothcmp({"render", run.string(), "--texture", text.string(), "-q"}),
                  {text.string() + ": expected a PNG file for --texture"});
  EXPECT_FALSE(fs::exists(run / "render"));
}

}  // namespace
