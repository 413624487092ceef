// `clothcmp compare --runs` on damaged and failed run directories, and --threads beyond
// the machine (docs/hardening.md): a run with no frame is bad input (exit 2, one line naming the
// file); a run that failed, or whose states hold a non-finite coordinate, is reported and
// exits 3 as a run compare simulated does; a corrupt run directory (a damaged or
// mismatched states.bin, a flipped bit caught by its checksums, a mis-typed summary field)
// is bad input naming the file; `clothcmp run` under a file size limit fails naming the
// file and leaves the older run as it was, and a new run leaves no file of an older one;
// --threads 2000 runs. Also parallel_tasks when threads cannot start.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/run/parallel.h"
#include "core/run_files.h"
#include "scratch_dir.h"
#include "short_drape_cli.h"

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

class CliHardeningRuns : public ShortDrapeCliTest {
 protected:
  Result compare_runs(const fs::path& a, const fs::path& b, bool quiet = true) const {
    std::vector<std::string> arguments = {
        "compare", scene_.string(),         "--runs",       a.string() + "," + b.string(),
        "-o",      (dir_ / "cmp").string(), "--no-pictures"};
    if (quiet) arguments.push_back("-q");
    return clothcmp(arguments);
  }
};

// The bytes of a states.bin record (velocities present, checksum after them).
std::streamoff record_bytes(int vertices) { return 16 + std::streamoff{vertices} * 48 + 4; }

// The byte offset in states.bin of coordinate `axis` of vertex `vertex`'s position in
// stored frame `frame`.
std::streamoff position_offset(int vertices, int frame, int vertex, int axis) {
  return 24 + frame * record_bytes(vertices) + 16 + vertex * 24 + axis * 8;
}

// Writes `value` over the double at `offset` of `path`, a states.bin of `vertices`
// vertices, and gives its record the checksum of its new bytes: a file whose content is
// wrong but not damaged.
void patch_double(const fs::path& path, int vertices, std::streamoff offset, double value) {
  std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
  file.seekp(offset);
  file.write(reinterpret_cast<const char*>(&value), sizeof value);
  const std::streamoff record = record_bytes(vertices);
  const std::streamoff start = 24 + (offset - 24) / record * record;
  std::string bytes(static_cast<std::size_t>(record - 4), '\0');
  file.seekg(start);
  file.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  const auto crc = static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
  file.seekp(start + record - 4);
  file.write(reinterpret_cast<const char*>(&crc), sizeof crc);
  ASSERT_TRUE(file.good());
}

// Flips bit `bit` of byte `offset` of `path`.
void flip_bit(const fs::path& path, std::streamoff offset, int bit) {
  std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
  file.seekg(offset);
  char byte = 0;
  file.read(&byte, 1);
  byte = static_cast<char>(byte ^ (1 << bit));
  file.seekp(offset);
  file.write(&byte, 1);
  ASSERT_TRUE(file.good());
}

// Every file under `dir` and its bytes, but the output lock (its holder's pid).
std::map<fs::path, std::string> files_under(const fs::path& dir) {
  std::map<fs::path, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().filename() != ".clothcmp.lock") {
      files[fs::relative(entry.path(), dir)] = read_text(entry.path());
    }
  }
  return files;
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
  // Edited states with good record checksums, in a run directory from before summary.json
  // recorded its states.bin (with the record, the edit is refused as another run's).
  json older = json::parse(read_text(n / "summary.json"));
  older.erase("states_file");
  cli_process::write_text(n / "summary.json", older.dump(2));
  patch_double(n / "states.bin", 100, position_offset(100, 4, 5, 1), std::nan(""));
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
  patch_double(n / "states.bin", 100, position_offset(100, 4, 5, 1), 0.0);
  patch_double(n / "states.bin", 100, position_offset(100, 2, 0, 0),
               std::numeric_limits<double>::infinity());
  EXPECT_EQ(compare_runs(a, n).exit_code, 3);
  patch_double(n / "states.bin", 100, position_offset(100, 0, 7, 2), std::nan(""));
  const Result initial = compare_runs(a, n);
  EXPECT_EQ(initial.exit_code, 2) << initial.err;
  EXPECT_NE(initial.err.find("frame 0"), std::string::npos) << initial.err;
}

// A bit flipped in a record of the first run's states.bin: its checksum catches it.
TEST_F(CliHardeningRuns, AFlippedBitInStatesIsBadInputNamingTheFile) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path b = make_run("B", "mycloth");
  flip_bit(a / "states.bin", position_offset(100, 3, 42, 0) + 5, 2);
  const Result r = compare_runs(a, b);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find((a / "states.bin").string() + ": record 3 (frame 3): checksum mismatch"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "cmp" / "metrics.csv"));
}

// Run directories damaged each one way, compared with a good one: each is bad input, one
// line naming the file and what was wrong. (No frames and non-finite states: above.)
TEST_F(CliHardeningRuns, ACorruptRunIsBadInputNamingTheFileAndTheDefect) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path good = make_run("good", "mycloth");
  const auto states = [](const fs::path& x) { return x / "states.bin"; };
  const auto patch_u32 = [](const fs::path& path, std::streamoff offset, std::uint32_t value) {
    std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
    file.seekp(offset);
    file.write(reinterpret_cast<const char*>(&value), sizeof value);
  };
  struct Case {
    std::string name;
    std::function<void(const fs::path&)> damage;
    std::string file;  // named in the message
    std::string what;  // also in it
  };
  const std::vector<Case> cases = {
      {"truncated", [&](const fs::path& x) { fs::resize_file(states(x), 30000); }, "states.bin",
       "truncated: 30000 bytes"},
      {"magic", [&](const fs::path& x) { patch_u32(states(x), 0, 0x4b4e554a); }, "states.bin",
       "bad magic"},
      {"version", [&](const fs::path& x) { patch_u32(states(x), 8, 3); }, "states.bin",
       "unsupported states version 3"},
      {"flags", [&](const fs::path& x) { patch_u32(states(x), 20, 5); }, "states.bin",
       "unknown flags 5"},
      {"header_vertices", [&](const fs::path& x) { patch_u32(states(x), 12, 99); }, "states.bin",
       "extra bytes"},
      {"other_mesh",
       [&](const fs::path& x) {
         clothcmp::StatesWriter writer(states(x), 4, true);
         const std::vector<clothcmp::Vec3> zero(4, clothcmp::Vec3::Zero());
         for (int k = 0; k <= 9; ++k) writer.append(k, k / 90.0, zero, zero);
         writer.commit();
       },
       "states.bin", "100 vertices"},
      {"trailing",
       [&](const fs::path& x) { std::ofstream(states(x), std::ios::app) << "12345678"; },
       "states.bin", "extra bytes"},
      {"flipped_time",
       [&](const fs::path& x) { flip_bit(states(x), 24 + 5 * record_bytes(100) + 8, 0); },
       "states.bin", "record 5 (frame 5): checksum mismatch"},
      {"flipped_checksum",
       [&](const fs::path& x) { flip_bit(states(x), 24 + 10 * record_bytes(100) - 1, 7); },
       "states.bin", "record 9 (frame 9): checksum mismatch"},
      {"summary_not_json",
       [&](const fs::path& x) { cli_process::write_text(x / "summary.json", "{\"solver\": "); },
       "summary.json", "/: expected valid JSON"},
  };
  for (const Case& c : cases) {
    const fs::path x = dir_ / c.name;
    fs::copy(good, x, fs::copy_options::recursive);
    c.damage(x);
    const Result r = compare_runs(a, x);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1u) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find((x / c.file).string() + ": "), std::string::npos)
        << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.what), std::string::npos) << c.name << ": " << r.err;
  }
}

// A mis-typed field of summary.json that load_run reads (compare/comparison/compare.cpp) is bad
// input naming the file and the field. (/status and /failure: above.)
TEST_F(CliHardeningRuns, AMistypedSummaryFieldIsBadInputNamingTheField) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path x = make_run("X", "mycloth");
  const json saved = json::parse(read_text(x / "summary.json"));
  for (const char* field : {"solver", "label", "spec", "steps", "wall_seconds"}) {
    json s = saved;
    s[field] = json::array({1, 2});
    cli_process::write_text(x / "summary.json", s.dump(2));
    const Result r = compare_runs(a, x);
    EXPECT_EQ(r.exit_code, 2) << field << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find((x / "summary.json").string() + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << field << ": " << r.err;
  }
}

// `clothcmp run` over an older complete run, with a file size limit too small for
// states.bin but not for the other files: it fails naming states.bin and why, and every
// file of the older run is as it was, with no temporary left. (It used to write frames.csv
// and final.obj first, then die of SIGXFSZ or leave them beside the old states.)
TEST_F(CliHardeningRuns, AFileSizeLimitLeavesTheOlderRunAsItWas) {
  const fs::path a = dir_ / "A";
  const Result first = clothcmp(
      {"run", scene_.string(), "--solver", kBlowUp, "-o", a.string(), "-q", "--obj-sequence"});
  ASSERT_EQ(first.exit_code, 3) << first.err;
  ASSERT_TRUE(fs::exists(a / "forensics.bin"));
  const std::map<fs::path, std::string> before = files_under(a);
  const std::vector<std::string> arguments = {
      "run", scene_.string(), "--solver", "mycloth:label=new",
      "-o",  a.string(),      "-q",       "--obj-sequence"};
  const Result r = cli_process::run_with_file_size_limit(CLOTHCMP_BINARY, arguments, dir_, 16384);
  EXPECT_EQ(r.exit_code, 1) << "-1: killed (SIGXFSZ); " << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find((a / "states.bin").string() + ": cannot write: File too large"),
            std::string::npos)
      << r.err;
  const std::map<fs::path, std::string> after = files_under(a);
  EXPECT_EQ(after.size(), before.size());
  for (const auto& [name, bytes] : before) {
    const auto now = after.find(name);
    EXPECT_TRUE(now != after.end() && now->second == bytes) << name << " changed";
  }
  for (const auto& [name, bytes] : after) {
    EXPECT_EQ(name.string().find(".tmp-"), std::string::npos) << name << " left";
  }
  // Without the limit the same run replaces it; only its states.bin (10 frames of 100
  // vertices, 48 kB) outgrows the limit.
  const Result unlimited = clothcmp(arguments);
  EXPECT_EQ(unlimited.exit_code, 0) << unlimited.err;
  EXPECT_EQ(json::parse(read_text(a / "summary.json")).at("label"), "new");
  for (const auto& [name, bytes] : files_under(a)) {
    EXPECT_EQ(bytes.size() > 16384, name == "states.bin") << name << ": " << bytes.size();
  }
}

// A new run in an older run's directory leaves none of the older run's files it does not
// write itself: obj/ frames past its own, forensics.bin.
TEST_F(CliHardeningRuns, ANewRunLeavesNoFileOfTheOlderOne) {
  const fs::path a = dir_ / "A";
  const auto run = [&](const std::string& solver, bool sequence, int expected_exit) {
    std::vector<std::string> arguments = {"run", scene_.string(), "--solver", solver,
                                          "-o",  a.string(),      "-q"};
    if (sequence) arguments.push_back("--obj-sequence");
    const Result r = clothcmp(arguments);
    EXPECT_EQ(r.exit_code, expected_exit) << r.err;
    std::vector<std::string> names;
    for (const auto& [name, bytes] : files_under(a)) names.push_back(name.string());
    return names;
  };
  const std::vector<std::string> files = {"final.obj", "frames.csv", "states.bin", "summary.json"};
  std::vector<std::string> all = files;
  for (int k = 0; k <= 9; ++k) all.push_back("obj/frame_000" + std::to_string(k) + ".obj");
  std::sort(all.begin(), all.end());
  EXPECT_EQ(run("mycloth", true, 0), all);
  // The blow-up stops at frame 3: the older frames after it go, forensics.bin comes.
  std::vector<std::string> failed = files;
  failed.push_back("forensics.bin");
  for (int k = 0; k <= 2; ++k) failed.push_back("obj/frame_000" + std::to_string(k) + ".obj");
  std::sort(failed.begin(), failed.end());
  EXPECT_EQ(run(kBlowUp, true, 3), failed);
  EXPECT_EQ(run("mycloth", false, 0), files);
  EXPECT_FALSE(fs::exists(a / "obj"));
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
