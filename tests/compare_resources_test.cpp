// Resource estimates and limits (compare/run/resources.h; docs/hardening.md): sizes read from
// flags, each solver's memory estimate against the peak resident size of a real run,
// commands refused before they allocate or write, and a comparison whose memory does not
// grow with its frames.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_process.h"
#include "compare/run/resources.h"
#include "core/text.h"
#include "scratch_dir.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::write_text;

// The canonical drape at n x n for `duration` s, with `runs` as its comparison.
fs::path drape(const fs::path& dir, int n, double duration, const nlohmann::json& runs = nullptr,
               int forensic_states = -1) {
  nlohmann::json scene =
      nlohmann::json::parse(read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/drape_sphere.json"));
  scene["cloth"]["num_width_points"] = n;
  scene["cloth"]["num_height_points"] = n;
  scene["simulation"]["duration"] = duration;
  if (runs.is_null()) {
    scene.erase("compare");
  } else {
    scene["compare"] = {{"runs", runs}};
  }
  if (forensic_states >= 0) scene["stability"]["forensic_states"] = forensic_states;
  const fs::path path = dir / ("drape_" + std::to_string(n) + ".json");
  write_text(path, scene.dump(2));
  return path;
}

// Under AddressSanitizer or ThreadSanitizer the binary's memory is the sanitizer's, not
// what the estimate describes.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

cli_process::Result clothcmp(const std::vector<std::string>& args, const fs::path& dir) {
  return cli_process::run(CLOTHCMP_BINARY, args, dir);
}

TEST(Resources, SizesReadAsBytesOrPowersOf1024) {
  EXPECT_EQ(parse_size("800", "--max-memory"), 800u);
  EXPECT_EQ(parse_size("1.5K", "--max-memory"), 1536u);
  EXPECT_EQ(parse_size("512M", "--max-memory"), 512ull << 20);
  EXPECT_EQ(parse_size("4G", "--max-memory"), 4ull << 30);
  EXPECT_EQ(parse_size("4gib", "--max-memory"), 4ull << 30);
  EXPECT_EQ(parse_size("2TB", "--max-disk"), 2ull << 40);
  for (const char* bad : {"", "G", "-1G", "0", "1Q", "nan", "inf", "1e30T", "4 G B"}) {
    try {
      parse_size(bad, "--max-disk");
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const BadInput& error) {
      EXPECT_NE(std::string(error.what()).find("--max-disk"), std::string::npos) << error.what();
    }
  }
  EXPECT_EQ(format_size(512), "512 bytes");
  EXPECT_EQ(format_size(3ull << 30), "3.00 GiB");
}

TEST(Resources, EstimatesSaturateInsteadOfWrapping) {
  RunFootprint huge{"bullet-deformable", "", std::int64_t{1} << 62, std::int64_t{1} << 40, 30};
  EXPECT_EQ(run_memory(huge), UINT64_MAX);
  const ResourceNeed need = runs_need({huge, huge}, 2, true, true, 0, 0);
  EXPECT_EQ(need.memory, UINT64_MAX);
  EXPECT_EQ(need.scratch, UINT64_MAX);
  // A suite's lead-ups: each fits in 64 bits, their sum does not.
  RunFootprint long_ring{"mycloth", "", std::int64_t{1} << 31, 100, 1 << 26};
  EXPECT_EQ(suite_need({long_ring, long_ring, long_ring, long_ring}, 1).output, UINT64_MAX);
  // One ring of 10 states of 1000 vertices: at least its 480 000 bytes of positions and
  // velocities beside the tables.
  const RunFootprint small{"mycloth", "", 1000, 100, 10};
  EXPECT_GE(suite_need({small}, 1).output - suite_need({}, 1).output, 480000u);
}

// Scratch frames and outputs on one file system are held to its free space together, on
// two file systems each to its own.
TEST(Resources, ScratchAndOutputsShareTheFreeSpaceOfOneFileSystem) {
  const ScratchDir scratch("resources_disks");
  const fs::path& dir = scratch.path();
  const char* old_tmpdir = std::getenv("TMPDIR");
  const std::string kept = old_tmpdir ? old_tmpdir : "";
  setenv("TMPDIR", dir.c_str(), 1);
  const ResourceLimits same = resource_limits(0, 0, dir / "out");
  // /proc is a file system of its own on Linux.
  const ResourceLimits apart = resource_limits(0, 0, "/proc/clothcmp-out");
  if (old_tmpdir) {
    setenv("TMPDIR", kept.c_str(), 1);
  } else {
    unsetenv("TMPDIR");
  }
  EXPECT_TRUE(same.one_disk);
  EXPECT_FALSE(apart.one_disk);
  EXPECT_TRUE(resource_limits(0, 1 << 30, "/proc/clothcmp-out").one_disk);  // one --max-disk

  ResourceLimits limits;
  limits.scratch_disk = limits.output_disk = 100;
  ResourceNeed need;
  need.scratch = need.output = 60;
  limits.one_disk = false;
  EXPECT_NO_THROW(check_resources(need, limits, "this"));
  limits.one_disk = true;
  EXPECT_THROW(check_resources(need, limits, "this"), BadInput);
}

// Each solver's estimate against the peak resident set of `clothcmp run` on the same
// scene: at least what it took (else a limit would let too much start), at most twice.
TEST(Resources, EachSolversEstimateBoundsThePeakOfARealRun) {
  if (kSanitized) GTEST_SKIP() << "a sanitizer's memory is not the estimate's";
  const ScratchDir scratch("resources_peak");
  const fs::path& dir = scratch.path();
  struct Case {
    const char* spec;
    int n;
    double duration;
    int forensic_states;  // -1: the scene's default (30), filled by a 0.4 s run
  };
  const Case cases[] = {{"mycloth", 128, 0.4, -1},
                        {"mycloth:integrator=implicit_euler", 128, 0.1, 5},
                        {"mycloth:integrator=xpbd", 128, 0.1, 5},
                        {"bullet-classic", 80, 0.07, 5},
                        {"bullet-deformable", 80, 0.07, 5}};
  for (const Case& c : cases) {
    const fs::path scene = drape(dir, c.n, c.duration, nullptr, c.forensic_states);
    const cli_process::Result result = clothcmp(
        {"run", scene.string(), "--solver", c.spec, "-o", (dir / "run").string(), "-q"}, dir);
    ASSERT_EQ(result.exit_code, 0) << c.spec << ": " << result.err;
    const SceneDef def = load_scene(scene.string());
    const RunFootprint footprint = footprints(def, {parse_run_spec(c.spec, "test")}).front();
    const std::uint64_t estimate = run_need(footprint, footprint.frames, false).memory;
    const std::uint64_t peak = static_cast<std::uint64_t>(result.peak_resident_kib) * 1024;
    EXPECT_GE(estimate, peak) << c.spec << " at " << c.n << "x" << c.n;
    EXPECT_LE(estimate, 2 * peak) << c.spec << " at " << c.n << "x" << c.n;
  }
}

// Frames are held in scratch files and forgotten once measured: a comparison 9x longer
// takes about the same memory. Held in memory, the 244 more frames of two 64x64 runs
// would add 2 x 244 x 4096 x 48 bytes = 96 MB.
TEST(Resources, AComparisonsMemoryDoesNotGrowWithItsFrames) {
  if (kSanitized) GTEST_SKIP() << "a sanitizer's memory is not the estimate's";
  const ScratchDir scratch("resources_frames");
  const fs::path& dir = scratch.path();
  const nlohmann::json runs = {"mycloth", "mycloth:label=again"};
  long peak[2] = {0, 0};
  const double durations[2] = {0.3, 3.0};
  for (int i = 0; i < 2; ++i) {
    const fs::path scene = drape(dir, 64, durations[i], runs);
    const cli_process::Result result =
        clothcmp({"compare", scene.string(), "-o", (dir / ("out" + std::to_string(i))).string(),
                  "-q", "--no-pictures", "--no-refine"},
                 dir);
    ASSERT_EQ(result.exit_code, 0) << result.err;
    peak[i] = result.peak_resident_kib;
  }
  EXPECT_LT(peak[1] - peak[0], 24 * 1024)
      << "KiB: " << peak[0] << " for 28 frames, " << peak[1] << " for 271";
}

// A 4096 x 4096 cloth (the loader's largest) is refused by every command that simulates,
// in well under a second, before a model is built, with the figures and the flag, and
// nothing is written.
TEST(Resources, AGridTooLargeForTheMachineIsRefusedBeforeAnythingIsBuilt) {
  const ScratchDir scratch("resources_huge");
  const fs::path& dir = scratch.path();
  const fs::path scene = drape(dir, 4096, 3.0, {"mycloth", "bullet-deformable"});
  for (const std::string command : {"run", "compare", "regress"}) {
    const fs::path out = dir / ("out_" + command);
    std::vector<std::string> args = {command, scene.string(), "-o", out.string()};
    if (command == "regress") args.insert(args.end(), {"--baselines", dir.string()});
    const auto start = std::chrono::steady_clock::now();
    const cli_process::Result result = clothcmp(args, dir);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(result.exit_code, 2) << command << ": " << result.err;
    EXPECT_NE(result.err.find("of memory"), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("--max-memory"), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("16777216 vertices"), std::string::npos) << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_LT(seconds, 5.0) << command << " took " << seconds << " s to refuse";
    if (!kSanitized) {
      EXPECT_LT(result.peak_resident_kib, 200 * 1024) << command;
    }
    EXPECT_FALSE(fs::exists(out)) << command;
  }
}

TEST(Resources, TheLimitsFromTheFlagsDecide) {
  const ScratchDir scratch("resources_flags");
  const fs::path& dir = scratch.path();
  const fs::path scene = drape(dir, 40, 0.1);
  const fs::path out = dir / "run";
  cli_process::Result result =
      clothcmp({"run", scene.string(), "-o", out.string(), "--max-memory", "40M"}, dir);
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("allowed (--max-memory)"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(out));

  result = clothcmp({"run", scene.string(), "-o", out.string(), "--max-disk", "64K"}, dir);
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("disk for its outputs"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(out));

  const fs::path compared = dir / "compare";
  result = clothcmp({"compare", scene.string(), "-o", compared.string(), "--max-disk", "1M",
                     "--no-refine", "--no-pictures"},
                    dir);
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_FALSE(fs::exists(compared));

  result = clothcmp(
      {"run", scene.string(), "-o", out.string(), "--max-memory", "1G", "--max-disk", "1G", "-q"},
      dir);
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(fs::exists(out / "summary.json"));

  result = clothcmp({"run", scene.string(), "-o", out.string(), "--max-memory", "lots"}, dir);
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("--max-memory: expected a size"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace clothcmp
