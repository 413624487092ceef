// `clothcmp compare --runs` on damaged and failed run directories, and --threads beyond
// the machine (issue 11): a run with no frame is bad input (exit 2, one line naming the
// file); a run that failed, or whose states hold a non-finite coordinate, is reported and
// exits 3 as a run compare simulated does; --threads 2000 runs. Also parallel_tasks when
// threads cannot start.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/parallel.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define CLOTHCMP_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define CLOTHCMP_SANITIZED 1
#endif
#endif

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using nlohmann::json;

// The run that blows up: pinned at two corners, springs 100 times stiffer, one step per
// frame and no deformation cap; its energy rule stops it in the first frames.
const char* const kBlowUp =
    "mycloth:steps_per_frame=1:deformation_cap=false:/cloth/ks=500000:"
    "/cloth/pinned=[[0,0],[9,0]]:label=boom";

// Lines of `text` (the last one may lack its newline).
std::size_t line_count(const std::string& text) {
  std::size_t lines = 0;
  for (char c : text) lines += c == '\n';
  return lines + (!text.empty() && text.back() != '\n');
}

class CliHardeningRuns : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("clothcmp_cli_hardening_runs_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scene_ = dir_ / "short.json";
    cli_process::write_short_drape(scene_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
  // `clothcmp run` of the short scene into dir_/name.
  fs::path make_run(const std::string& name, const std::string& solver, int expected_exit = 0) {
    const fs::path out = dir_ / name;
    const Result r =
        clothcmp({"run", scene_.string(), "--solver", solver, "-o", out.string(), "-q"});
    EXPECT_EQ(r.exit_code, expected_exit) << r.err;
    return out;
  }
  Result compare_runs(const fs::path& a, const fs::path& b, bool quiet = true) const {
    std::vector<std::string> arguments = {
        "compare", scene_.string(),         "--runs",       a.string() + "," + b.string(),
        "-o",      (dir_ / "cmp").string(), "--no-pictures"};
    if (quiet) arguments.push_back("-q");
    return clothcmp(arguments);
  }

  fs::path dir_;
  fs::path scene_;
};

// Writes `value` over the double at `offset` of `path`.
void patch_double(const fs::path& path, std::streamoff offset, double value) {
  std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
  file.seekp(offset);
  file.write(reinterpret_cast<const char*>(&value), sizeof value);
  ASSERT_TRUE(file.good());
}

// The byte offset in states.bin (velocities present) of coordinate `axis` of vertex
// `vertex`'s position in stored frame `frame`.
std::streamoff position_offset(int vertices, int frame, int vertex, int axis) {
  const std::streamoff record = 16 + std::streamoff{vertices} * 48;
  return 24 + frame * record + 16 + vertex * 24 + axis * 8;
}

TEST_F(CliHardeningRuns, ARunWithNoFrameIsBadInputNamingItsStates) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path z = make_run("Z", "mycloth");
  // The header says 0 frames and the file holds just the header: a well-formed empty file.
  fs::resize_file(z / "states.bin", 24);
  {
    std::fstream file(z / "states.bin", std::ios::binary | std::ios::in | std::ios::out);
    const std::uint32_t zero = 0;
    file.seekp(16);
    file.write(reinterpret_cast<const char*>(&zero), sizeof zero);
  }
  for (bool quiet : {true, false}) {
    const Result r = compare_runs(a, z, quiet);
    EXPECT_EQ(r.exit_code, 2) << "quiet " << quiet << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find((z / "states.bin").string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("no frames"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "cmp" / "metrics.csv"));
}

TEST_F(CliHardeningRuns, ARunThatFailedIsReportedAndExitsThree) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path boom = make_run("boom", kBlowUp, 3);
  const json saved = json::parse(read_text(boom / "summary.json"));
  ASSERT_EQ(saved.at("status"), "failed");
  const std::string rule = saved.at("failure").at("rule").get<std::string>();
  const std::string reason = saved.at("failure").at("reason").get<std::string>();

  const Result r = compare_runs(a, boom);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("boom stopped at t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rule " + rule), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(reason), std::string::npos) << r.err;
  const json summary = json::parse(read_text(dir_ / "cmp" / "summary.json"));
  EXPECT_EQ(summary.at("runs").at(0).at("status"), "ok");
  EXPECT_EQ(summary.at("runs").at(1).at("status"), "failed");
  EXPECT_EQ(summary.at("runs").at(1).at("failure"), saved.at("failure"));
  // The table says so too.
  const Result shown = compare_runs(a, boom, false);
  EXPECT_EQ(shown.exit_code, 3);
  EXPECT_NE(shown.out.find("failed"), std::string::npos) << shown.out;
}

TEST_F(CliHardeningRuns, AMistypedStatusOrFailureIsBadInputNamingTheField) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path boom = make_run("boom", kBlowUp, 3);
  const json saved = json::parse(read_text(boom / "summary.json"));
  const auto refused = [&](const json& summary, const std::string& field) {
    cli_process::write_text(boom / "summary.json", summary.dump(2));
    const Result r = compare_runs(a, boom);
    EXPECT_EQ(r.exit_code, 2) << field << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find((boom / "summary.json").string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << r.err;
  };
  json s = saved;
  s["failure"]["step"] = "three";
  refused(s, "/failure/step");
  s = saved;
  s["failure"]["time"] = nullptr;
  refused(s, "/failure/time");
  s = saved;
  s["failure"]["vertex"] = 1.5;
  refused(s, "/failure/vertex");
  s["failure"]["vertex"] = 100;  // 10x10 vertices
  refused(s, "/failure/vertex");
  s = saved;
  s["failure"].erase("reason");
  refused(s, "/failure/reason");
  s = saved;
  s["failure"] = "blew up";
  refused(s, "/failure");
  s = saved;
  s["status"] = 3;
  refused(s, "/status");
  s = saved;
  s.erase("status");
  refused(s, "/status");
}

TEST_F(CliHardeningRuns, ANonFinitePositionMarksTheRunFailedAtItsFrame) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path n = make_run("N", "mycloth");
  patch_double(n / "states.bin", position_offset(100, 4, 5, 1), std::nan(""));
  const Result r = compare_runs(a, n);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("rule non_finite, vertex 5"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frame 4"), std::string::npos) << r.err;
  const json summary = json::parse(read_text(dir_ / "cmp" / "summary.json"));
  const json& failure = summary.at("runs").at(1).at("failure");
  EXPECT_EQ(failure.at("rule"), "non_finite");
  EXPECT_NEAR(failure.at("time").get<double>(), 4.0 / 90.0, 1e-9);
  EXPECT_EQ(failure.at("step"), 4 * 30);
  // The pair covers the frames before it, as for a run that stopped there.
  EXPECT_EQ(summary.at("pairs").at(0).at("last_frame"), 3);
  // An infinite one as well; in the initial state the file is bad input.
  patch_double(n / "states.bin", position_offset(100, 4, 5, 1), 0.0);
  patch_double(n / "states.bin", position_offset(100, 2, 0, 0),
               std::numeric_limits<double>::infinity());
  EXPECT_EQ(compare_runs(a, n).exit_code, 3);
  patch_double(n / "states.bin", position_offset(100, 0, 7, 2), std::nan(""));
  const Result initial = compare_runs(a, n);
  EXPECT_EQ(initial.exit_code, 2) << initial.err;
  EXPECT_NE(initial.err.find("frame 0"), std::string::npos) << initial.err;
}

TEST_F(CliHardeningRuns, TwoThousandThreadsRun) {
  std::vector<std::string> arguments = {
      "compare",   scene_.string(), "--solvers",    "mycloth,bullet-classic",
      "--threads", "2000",          "-o",           (dir_ / "cmp").string(),
      "-q",        "--no-refine",   "--no-pictures"};
#ifdef CLOTHCMP_SANITIZED
  const Result r = clothcmp(arguments);  // the sanitizers need more address space
#else
  // 4 GB of address space: 2000 threads of 8 MB stacks do not fit, a few do.
  arguments.insert(arguments.begin(),
                   {"-c", "ulimit -v 4000000 && exec \"$0\" \"$@\"", std::string(CLOTHCMP_BINARY)});
  const Result r = cli_process::run("/bin/sh", arguments, dir_);
#endif
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "cmp" / "summary.json"));
}

TEST(ParallelTasks, MoreThreadsThanTasksRunsEveryTask) {
  std::vector<std::atomic<int>> done(3);
  clothcmp::parallel_tasks(done.size(), 100000, [&](std::size_t k) { ++done[k]; });
  for (const std::atomic<int>& d : done) EXPECT_EQ(d.load(), 1);
}

// In a child whose address space cannot hold another thread's stack, every task still
// runs, on the calling thread.
TEST(ParallelTasks, ThreadsThatCannotStartLeaveTheWorkToTheOthers) {
#ifdef CLOTHCMP_SANITIZED
  GTEST_SKIP() << "the sanitizers need more address space than the limit leaves";
#endif
  // 2: std::system_error, a thread that could not start was not handled.
  const int code = cli_process::in_limited_child(2u << 20, [] {
    std::atomic<int> done{0};
    clothcmp::parallel_tasks(8, 8, [&](std::size_t) { ++done; });
    return done == 8 ? 0 : 1;
  });
  EXPECT_EQ(code, 0);
}

}  // namespace
