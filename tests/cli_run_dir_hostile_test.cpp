// Hostile and inconsistent run directories read back by `compare --runs`, `render` (with
// --forensics too) and `sweep --collect` (docs/hardening.md, issue 23): a summary nested
// 100 000 levels deep, a states.bin cut to fewer frames than its summary says or taken from
// another run, a FIFO where a run's file should be, a sparse states.bin declaring 50 M
// vertices, a summary naming /dev/zero or a private file as its scene, and a label holding
// escape sequences. Each is bad input: exit 2, one short line naming the file (and the JSON
// path), nothing waited on, nothing large allocated, nothing of a file's content shown.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "core/run_files.h"
#include "core/text.h"
#include "scratch_dir.h"
#include "short_drape_cli.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using cli_process::write_text;
using nlohmann::json;

// The run that blows up in its first frames (as in tests/cli_hardening_runs_test.cpp): a
// failed run with forensics.bin.
const char* const kBlowUp =
    "mycloth:steps_per_frame=1:deformation_cap=false:/cloth/ks=500000:"
    "/cloth/pinned=[[0,0],[9,0]]:label=boom";

// The bytes of a states.bin record of the short drape (100 vertices, velocities, checksum).
constexpr std::uintmax_t kRecordBytes = 16 + 100 * 48 + 4;

bool one_short_line(const std::string& text) {
  return !text.empty() && text.find('\n') == text.size() - 1 && text.size() < 600;
}

// Whether `text` holds a control character other than a line break.
bool has_control_character(const std::string& text) {
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if ((byte < 0x20 && c != '\n') || byte == 0x7f) return true;
  }
  return false;
}

// The JSON array nested `depth` levels deep.
std::string nested_array(std::size_t depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}

class CliRunDirHostile : public ShortDrapeCliTest {
 protected:
  Result compare_runs(const fs::path& a, const fs::path& b, bool quiet = true) const {
    std::vector<std::string> arguments = {
        "compare", scene_.string(),         "--runs",       a.string() + "," + b.string(),
        "-o",      (dir_ / "cmp").string(), "--no-pictures"};
    if (quiet) arguments.push_back("-q");
    return clothcmp(arguments);
  }
  Result render(const fs::path& run, bool forensics = false) const {
    std::vector<std::string> arguments = {"render", run.string(), "-o", (dir_ / "drawn").string(),
                                          "-q"};
    if (forensics) arguments.push_back("--forensics");
    return clothcmp(arguments);
  }
  // As `command`, but a child that waits on `fifo` is let go (a writer that closes at once)
  // after a minute, and the test fails: a reader must refuse a FIFO, not wait on it.
  Result without_waiting_on(const fs::path& fifo, const std::function<Result()>& command) const {
    auto running = std::async(std::launch::async, command);
    if (running.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
      for (int tries = 0;
           running.wait_for(std::chrono::seconds(1)) != std::future_status::ready && tries < 600;
           ++tries) {
        const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        if (fd >= 0) ::close(fd);
      }
      ADD_FAILURE() << "the command waited on the FIFO " << fifo;
    }
    return running.get();
  }
  // `run`'s summary.json, edited by `edit`.
  static void edit_summary(const fs::path& run, const std::function<void(json&)>& edit) {
    json summary = json::parse(read_text(run / "summary.json"));
    edit(summary);
    write_text(run / "summary.json", summary.dump(2));
  }
};

// ---- defect 4: a run directory is one consistent snapshot ----

// A states.bin cut to its first 5 records with a header saying 5 is well formed, but its
// summary says 10 frames and a run to 0.1 s: it is short, and the message says which
// file is. Without the summary's record of states.bin (an older run directory), its
// "frames_stored" and then its "simulated_seconds" still tell.
TEST_F(CliRunDirHostile, ACutStatesFileIsShortNotOk) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path x = make_run("X", "mycloth");
  const fs::path states = x / "states.bin";
  ASSERT_EQ(json::parse(read_text(x / "summary.json")).at("frames_stored"), 10);
  ASSERT_EQ(fs::file_size(states), 24 + 10 * kRecordBytes);
  fs::resize_file(states, 24 + 5 * kRecordBytes);
  {
    std::fstream file(states, std::ios::binary | std::ios::in | std::ios::out);
    const std::uint32_t five = 5;
    file.seekp(16);
    file.write(reinterpret_cast<const char*>(&five), sizeof five);
  }
  const auto refused = [&](const std::string& key) {
    for (const Result& r : {compare_runs(a, x), render(x)}) {
      EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
      EXPECT_TRUE(one_short_line(r.err)) << r.err;
      EXPECT_NE(r.err.find(states.string() + ": "), std::string::npos) << r.err;
      EXPECT_NE(r.err.find((x / "summary.json").string()), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("states.bin is short"), std::string::npos) << r.err;
    }
  };
  refused("/frames_stored 10");
  edit_summary(x, [](json& s) { s.erase("states_file"); });
  refused("/frames_stored 10");
  edit_summary(x, [](json& s) { s.erase("frames_stored"); });
  refused("/simulated_seconds");
  EXPECT_FALSE(fs::exists(dir_ / "cmp" / "metrics.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "drawn"));
}

// A states.bin of another run (Bullet's, the same size) beside mycloth's summary, as a
// reader sees when a run replaces the directory between its reading the summary and the
// states: refused naming both files. A run directory written before summary.json recorded
// its states.bin still loads.
TEST_F(CliRunDirHostile, AStatesFileOfAnotherRunIsRefusedNamingBothFiles) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path x = make_run("X", "mycloth");
  const fs::path b = make_run("B", "bullet-classic");
  const json recorded = json::parse(read_text(x / "summary.json")).at("states_file");
  EXPECT_EQ(recorded.at("bytes"), fs::file_size(x / "states.bin"));
  fs::copy_file(b / "states.bin", x / "states.bin", fs::copy_options::overwrite_existing);
  ASSERT_EQ(fs::file_size(x / "states.bin"), recorded.at("bytes").get<std::uintmax_t>());
  for (const Result& r : {compare_runs(a, x), render(x)}) {
    EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
    EXPECT_TRUE(one_short_line(r.err)) << r.err;
    EXPECT_NE(r.err.find((x / "states.bin").string() + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find((x / "summary.json").string() + " says /states_file/crc32"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("not of the same run"), std::string::npos) << r.err;
  }
  // An older run directory: no record of its states.bin, read as before.
  edit_summary(a, [](json& s) { s.erase("states_file"); });
  const Result old = compare_runs(a, b);
  EXPECT_EQ(old.exit_code, 0) << old.err;
}

// forensics.bin is checked against the summary too: the states it says it holds.
TEST_F(CliRunDirHostile, AForensicsFileOfOtherStatesThanItsSummarySaysIsRefused) {
  const fs::path boom = make_run("boom", kBlowUp, 3);
  const Result drawn = render(boom, true);
  ASSERT_EQ(drawn.exit_code, 0) << drawn.err;
  std::int64_t states = 0;
  edit_summary(boom, [&states](json& s) {
    states = s.at("forensics").at("states").get<std::int64_t>() + 1;
    s["forensics"]["states"] = states;
  });
  const Result r = render(boom, true);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(one_short_line(r.err)) << r.err;
  EXPECT_NE(r.err.find((boom / "forensics.bin").string() + ": holds " + std::to_string(states - 1) +
                       " states, but " + (boom / "summary.json").string() +
                       " says /forensics/states " + std::to_string(states)),
            std::string::npos)
      << r.err;
}

// ---- defect 9: nothing waited on, nothing read or allocated beyond what the run needs ----

TEST_F(CliRunDirHostile, ASummaryNamingADeviceAsItsSceneIsRefusedUnread) {
  const fs::path x = make_run("X", "mycloth");
  edit_summary(x, [](json& s) { s["scene"] = "/dev/zero"; });
  const Result r = render(x);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(one_short_line(r.err)) << r.err;
  EXPECT_EQ(r.err, "clothcmp: error: " + (x / "summary.json").string() +
                       ": /scene: the scene it names: /dev/zero: expected a regular file, got a "
                       "character device\n");
  EXPECT_LT(r.peak_resident_kib, 512 * 1024);  // it read nothing
}

TEST_F(CliRunDirHostile, AFifoAsARunsFileIsRefusedWithoutWaiting) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path x = make_run("X", "mycloth");
  fs::remove(x / "states.bin");
  ASSERT_EQ(::mkfifo((x / "states.bin").c_str(), 0600), 0);
  for (const bool compare : {true, false}) {
    const Result r = without_waiting_on(x / "states.bin",
                                        [&] { return compare ? compare_runs(a, x) : render(x); });
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(one_short_line(r.err)) << r.err;
    EXPECT_NE(r.err.find((x / "states.bin").string() + ": expected a regular file, got a FIFO"),
              std::string::npos)
        << r.err;
  }
  const fs::path boom = make_run("boom", kBlowUp, 3);
  ASSERT_TRUE(fs::exists(boom / "forensics.bin"));
  fs::remove(boom / "forensics.bin");
  ASSERT_EQ(::mkfifo((boom / "forensics.bin").c_str(), 0600), 0);
  const Result r = without_waiting_on(boom / "forensics.bin", [&] { return render(boom, true); });
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find((boom / "forensics.bin").string() + ": expected a regular file, got a FIFO"),
            std::string::npos)
      << r.err;
}

// A scene named on the command line is read as a regular file too: a FIFO is refused
// without waiting for a writer, a device without reading it.
TEST_F(CliRunDirHostile, ASceneThatIsAFifoOrADeviceIsRefusedUnread) {
  const fs::path fifo = dir_ / "scene.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const Result r = without_waiting_on(fifo, [&] {
    return clothcmp({"run", fifo.string(), "-o", (dir_ / "out").string(), "-q"});
  });
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(one_short_line(r.err)) << r.err;
  EXPECT_NE(r.err.find(fifo.string() + ": expected a regular file, got a FIFO"), std::string::npos)
      << r.err;
  const Result device = clothcmp({"run", "/dev/zero", "-o", (dir_ / "out").string(), "-q"});
  EXPECT_EQ(device.exit_code, 2) << device.err;
  EXPECT_NE(device.err.find("/dev/zero: expected a regular file, got a character device"),
            std::string::npos)
      << device.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// A sparse states.bin whose size matches a header of millions of vertices, one record:
// refused before a record is read or allocated (50 M took 2.4 GB and 97 s before), for more
// vertices than any scene has, or for the scene's 100.
TEST_F(CliRunDirHostile, ASparseStatesFileOfMillionsOfVerticesIsRefusedBeforeReading) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path x = make_run("X", "mycloth");
  const fs::path states = x / "states.bin";
  const std::string header = read_text(states).substr(0, 24);
  const auto refused = [&](std::uint32_t n, const std::string& why) {
    std::string hostile = header;
    const std::uint32_t fields[3] = {n, 1, 1};  // vertices, frames, flags
    hostile.replace(12, sizeof fields, reinterpret_cast<const char*>(fields), sizeof fields);
    write_text(states, hostile);
    fs::resize_file(states, 24 + 16 + std::uintmax_t{n} * 48 + 4);  // a hole: no disk used
    for (const Result& r : {compare_runs(a, x), render(x)}) {
      EXPECT_EQ(r.exit_code, 2) << r.err;
      EXPECT_TRUE(one_short_line(r.err)) << r.err;
      EXPECT_NE(r.err.find(states.string() + ": its header declares " + why), std::string::npos)
          << r.err;
      EXPECT_LT(r.peak_resident_kib, 512 * 1024);
    }
  };
  refused(50'000'000, "1 frames of 50000000 vertices, more vertices than any scene has");
  refused(10'000'000, "10000000 vertices, but the scene has 100 vertices");
}

// ---- defect 2: a value nested 100 000 levels deep is refused in one short line ----

TEST_F(CliRunDirHostile, ADeeplyNestedSummaryValueIsOneShortLineEverywhere) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path boom = make_run("boom", kBlowUp, 3);
  const std::string saved = read_text(boom / "summary.json");
  const std::string deep = nested_array(100000);
  // Each hostile summary: the key replaced by the nesting, in the text (json would recurse).
  const auto with_nesting = [&](const std::string& key) {
    json summary = json::parse(saved);
    std::string marker = "\"@@nested@@\"";
    if (key == "rule") {
      summary["failure"]["rule"] = "@@nested@@";
    } else {
      summary[key] = "@@nested@@";
    }
    std::string text = summary.dump();
    text.replace(text.find(marker), marker.size(), deep);
    return text;
  };
  for (const char* key : {"status", "failure", "rule"}) {
    write_text(boom / "summary.json", with_nesting(key));
    const std::vector<std::pair<std::string, Result>> commands = {
        {"compare", compare_runs(a, boom)},
        {"render", render(boom)},
        {"render --forensics", render(boom, true)},
        {"sweep --collect", clothcmp({"sweep", scene_.string(), "-o", (dir_ / "swept").string(),
                                      "--collect", boom.string()})}};
    for (const auto& command : commands) {
      const Result& r = command.second;
      EXPECT_EQ(r.exit_code, 2) << key << ", " << command.first << ": " << r.err.substr(0, 300);
      EXPECT_TRUE(one_short_line(r.err)) << key << ", " << command.first << ": " << r.err.size()
                                         << " bytes: " << r.err.substr(0, 300);
      EXPECT_NE(r.err.find((boom / "summary.json").string() + ": /"), std::string::npos)
          << r.err.substr(0, 300);
    }
  }
}

// ---- defect 13: text from a run directory reaches the terminal escaped ----

TEST_F(CliRunDirHostile, EscapeSequencesInALabelArePrintedEscaped) {
  const fs::path a = make_run("A", "mycloth");
  const fs::path x = make_run("X", "mycloth");
  edit_summary(x, [](json& s) {
    s["label"] =
        "evil\x1b]0;owned\x07\x1b[2J\xc2\x9b"
        "31m";
  });
  const Result r = compare_runs(a, x, false);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(has_control_character(r.out)) << r.out;
  EXPECT_FALSE(has_control_character(r.err)) << r.err;
  EXPECT_EQ(r.out.find("\xc2\x9b"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("evil\\x1b]0;owned\\x07\\x1b[2J\\xc2\\x9b31m"), std::string::npos) << r.out;
}

// A summary may name any file as its scene; what the file holds is never shown.
TEST_F(CliRunDirHostile, AnErrorAboutTheSceneASummaryNamesDoesNotShowTheFile) {
  const fs::path x = make_run("X", "mycloth");
  const fs::path secret = dir_ / "private.txt";
  write_text(secret, "hunter2-secret-token\x1b[2J\n");
  edit_summary(x, [&](json& s) { s["scene"] = secret.string(); });
  Result r = render(x);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(one_short_line(r.err)) << r.err;
  EXPECT_NE(r.err.find((x / "summary.json").string() + ": /scene: the scene it names, " +
                       secret.string() + ", is not a scene clothcmp reads"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("hunter"), std::string::npos) << r.err;
  write_text(secret, R"({"cloth": {"width": "hunter2-secret-token"}})");  // JSON, not a scene
  r = render(x);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.find("hunter"), std::string::npos) << r.err;
}

// The identity a writer records is what a reader computes of the file, and another
// content of the same size has another (a CRC of every byte, records' checksums included,
// would not: it is the same for every file of one size).
TEST(StatesIdentity, AReaderComputesTheWritersIdentityAndContentChangesIt) {
  const ScratchDir dir("states_identity");
  const auto written = [&](const std::string& name, double x) {
    clothcmp::StatesWriter writer(dir.path() / name, 2, true);
    const std::vector<clothcmp::Vec3> positions = {{0.0, 0.0, 0.0}, {x, 1.0, 0.0}};
    const std::vector<clothcmp::Vec3> velocities(2, clothcmp::Vec3::Zero());
    writer.append(0, 0.0, positions, velocities);
    writer.append(1, 0.1, positions, velocities);
    writer.commit();
    return writer.identity();
  };
  const clothcmp::StatesIdentity a = written("a.bin", 1.0), b = written("b.bin", 2.0);
  EXPECT_EQ(a.bytes, fs::file_size(dir.path() / "a.bin"));
  EXPECT_EQ(a.bytes, b.bytes);
  EXPECT_NE(a.crc32, b.crc32);
  clothcmp::StatesChecks checks;
  clothcmp::StatesIdentity read;
  checks.identity = [&read](const clothcmp::StatesIdentity& identity) { read = identity; };
  EXPECT_EQ(clothcmp::read_states(dir.path() / "a.bin", checks).size(), 2u);
  EXPECT_EQ(read, a);
}

TEST(Printable, ControlCharactersAndInvalidUtf8AreShownEscaped) {
  using clothcmp::printable;
  EXPECT_EQ(printable("plain text, été, 雪, 🧵"), "plain text, été, 雪, 🧵");
  EXPECT_EQ(printable("a\x1b[31mb"), "a\\x1b[31mb");
  EXPECT_EQ(printable("line\nbreak\ttab\rreturn"), "line\\nbreak\\ttab\\rreturn");
  EXPECT_EQ(printable(std::string("nul\0del\x7f", 8)), "nul\\x00del\\x7f");
  EXPECT_EQ(printable("c1 \xc2\x9b csi, \xc2\xa0 kept"), "c1 \\xc2\\x9b csi, \xc2\xa0 kept");
  EXPECT_EQ(printable("stray \x80, cut \xe2\x82, overlong \xc0\xaf, surrogate \xed\xa0\x80"),
            "stray \\x80, cut \\xe2\\x82, overlong \\xc0\\xaf, surrogate \\xed\\xa0\\x80");
  EXPECT_EQ(printable("above U+10FFFF \xf4\x90\x80\x80"), "above U+10FFFF \\xf4\\x90\\x80\\x80");
}

}  // namespace
