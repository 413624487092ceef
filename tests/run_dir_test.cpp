// A run directory's summary.json (compare/run/run_dir.h): written and read back to the
// same summary and the same bytes; a missing key, a mis-typed one, a hostile nesting, an
// oversized file, a FIFO and a device are each refused with one short line naming the
// file and the JSON path, as BadInput, and promptly.
#include "compare/run/run_dir.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <string>

#include "core/text.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_files::read_text;
using test_files::write_text;

// A failed run's summary holding every key.
RunSummary failed_run() {
  RunSummary s;
  s.keys.set();
  s.scene = "../scenes/drape_sphere.json";
  s.label = "boom";
  s.solver = "mycloth";
  s.spec = "mycloth:steps_per_frame=1:label=boom";
  s.scene_overrides = {{"cloth", {{"ks", 500000}}}};
  s.settings = {{"dt", 1.0 / 90.0}, {"integrator", "verlet"}};
  s.counters = {{"cap_corrections", 0}};
  s.vertices = 100;
  s.frames_stored = 3;
  s.steps = 3;
  s.simulated_seconds = 2.0 / 90.0;
  s.wall_seconds = 0.0125;
  s.microseconds_per_step = 1e6 * 0.0125 / 3;
  s.failure = Failure::at(1.0 / 30.0, 8, "total energy above its bound", "energy");
  s.failure.step = 3;
  s.failure.value = 11940.5;
  s.failure.bound = NAN;  // written as null
  s.forensics = SavedForensics{"forensics.bin", 4};
  return s;
}

class RunDir : public ScratchDirTest {
 protected:
  fs::path summary_path() const { return dir_ / "summary.json"; }
  // The message of the BadInput that reading dir_'s summary throws ("" when none).
  std::string refusal() const {
    try {
      read_run_summary(dir_);
    } catch (const BadInput& error) {
      return error.what();
    }
    return "";
  }
  // refusal() of a summary that is `base` with `key` set to `value`.
  std::string refusal_with(const std::string& key, const json& value) {
    json summary = json::parse(summary_text(failed_run(), json::object()));
    summary[key] = value;
    write_text(summary_path(), summary.dump());
    return refusal();
  }
  // A refusal is one line naming the file, short whatever the file held.
  void expect_one_short_line(const std::string& message) const {
    EXPECT_EQ(message.rfind(summary_path().string() + ": ", 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_LT(message.size(), summary_path().string().size() + 300) << message;
  }
};

TEST_F(RunDir, ASummaryReadsBackToTheSameSummaryAndTheSameBytes) {
  const RunSummary written = failed_run();
  const json unread = {{"stability", {{"peak_strain", 0.25}}}, {"frames", 2}};
  const std::string text = summary_text(written, unread);
  write_text(summary_path(), text);
  const RunSummary read = read_run_summary(dir_);
  EXPECT_EQ(read.keys, written.keys);
  EXPECT_EQ(read.file, summary_path().string());
  EXPECT_EQ(read.scene, written.scene);
  EXPECT_EQ(read.label, written.label);
  EXPECT_EQ(read.solver, written.solver);
  EXPECT_EQ(read.spec, written.spec);
  EXPECT_EQ(read.scene_overrides, written.scene_overrides);
  EXPECT_EQ(read.settings, written.settings);
  EXPECT_EQ(read.counters, written.counters);
  EXPECT_EQ(read.vertices, 100);
  EXPECT_EQ(read.frames_stored, 3);
  EXPECT_EQ(read.steps, 3);
  EXPECT_EQ(read.simulated_seconds, written.simulated_seconds);
  EXPECT_EQ(read.wall_seconds, written.wall_seconds);
  EXPECT_EQ(read.microseconds_per_step, written.microseconds_per_step);
  EXPECT_TRUE(read.failure.failed);
  EXPECT_EQ(read.failure.time, written.failure.time);
  EXPECT_EQ(read.failure.step, 3);
  EXPECT_EQ(read.failure.vertex, 8);
  EXPECT_EQ(read.failure.rule, "energy");
  EXPECT_EQ(read.failure.reason, written.failure.reason);
  EXPECT_EQ(read.failure.value, 11940.5);
  EXPECT_TRUE(std::isnan(read.failure.bound));
  ASSERT_TRUE(read.forensics);
  EXPECT_EQ(read.forensics->file, "forensics.bin");
  EXPECT_EQ(read.forensics->states, 4);
  // Written again with what was not read back, the same bytes.
  EXPECT_EQ(summary_text(read, unread), text);
  EXPECT_EQ(json::parse(text).at("forensics").at("index"), "step");
}

TEST_F(RunDir, ASummaryWithSomeKeysWritesAndReadsOnlyThose) {
  RunSummary written = failed_run();
  written.keys.reset();
  written.add({SummaryKey::label, SummaryKey::status});
  written.failure = {};  // ok
  const std::string text = summary_text(written, json::object());
  EXPECT_EQ(json::parse(text),
            json::parse(R"({"label": "boom", "status": "ok", "failure": null})"));
  write_text(summary_path(), text);
  const RunSummary read = read_run_summary(dir_);
  EXPECT_EQ(read.keys, written.keys);
  EXPECT_FALSE(read.failure.failed);
  EXPECT_FALSE(read.has(SummaryKey::steps));
  EXPECT_NO_THROW(read.require({SummaryKey::label, SummaryKey::status}));
}

TEST_F(RunDir, AMissingKeyIsRefusedByTheReaderThatNeedsIt) {
  json summary = json::parse(summary_text(failed_run(), json::object()));
  summary.erase("steps");
  write_text(summary_path(), summary.dump());
  const RunSummary read = read_run_summary(dir_);  // a lead-up has no steps
  try {
    read.require({SummaryKey::label, SummaryKey::steps});
    ADD_FAILURE() << "expected BadInput";
  } catch (const BadInput& error) {
    EXPECT_EQ(std::string(error.what()),
              summary_path().string() +
                  ": /steps: expected an integer >= 0, got nothing (the key is missing)");
  }
  // A failed run's failure must be there.
  summary.erase("failure");
  write_text(summary_path(), summary.dump());
  EXPECT_EQ(refusal(), summary_path().string() +
                           ": /failure: expected an object, got nothing (the key is missing)");
  summary["failure"] = {{"time", 0.5}};
  write_text(summary_path(), summary.dump());
  EXPECT_NE(refusal().find(": /failure/step: expected an integer, got nothing"), std::string::npos);
}

TEST_F(RunDir, AMistypedKeyIsRefusedNamingItsPath) {
  EXPECT_EQ(refusal_with("steps", "many"),
            summary_path().string() + ": /steps: expected an integer >= 0, got \"many\"");
  EXPECT_EQ(refusal_with("wall_seconds", -1),
            summary_path().string() + ": /wall_seconds: expected a number >= 0, got -1");
  EXPECT_EQ(refusal_with("settings", json::array({1, 2})),
            summary_path().string() + ": /settings: expected an object, got [1, 2]");
  EXPECT_EQ(refusal_with("status", 3),
            summary_path().string() + ": /status: expected one of \"ok\", \"failed\", got 3");
  EXPECT_EQ(refusal_with("status", "ok"),
            summary_path().string() +
                ": /failure: expected null for a run whose status is \"ok\", got an object");
  EXPECT_EQ(refusal_with("forensics", {{"file", "../../etc/passwd"}, {"states", 4}}),
            summary_path().string() +
                ": /forensics/file: expected a file name in the run directory, got "
                "\"../../etc/passwd\"");
  // A vertex is checked against the model it is read back for.
  write_text(summary_path(), summary_text(failed_run(), json::object()));
  const RunSummary read = read_run_summary(dir_);
  EXPECT_NO_THROW(read.check_failure_vertex(9));
  EXPECT_THROW(read.check_failure_vertex(8), BadInput);
}

TEST_F(RunDir, ADeeplyNestedStatusIsRefusedInOneShortLine) {
  const std::size_t depth = 100000;
  const std::string status = std::string(depth, '[') + std::string(depth, ']');
  write_text(summary_path(), R"({"label": "x", "status": )" + status + "}");
  const std::string message = refusal();
  expect_one_short_line(message);
  EXPECT_NE(message.find(": /status/0/0"), std::string::npos) << message;
  EXPECT_NE(
      message.find("expected at most " + std::to_string(kMaxSummaryNesting) + " nested levels"),
      std::string::npos)
      << message;
}

TEST_F(RunDir, AFileOverTheCapIsRefusedBeforeItIsRead) {
  std::string text = summary_text(failed_run(), json::object());
  text.resize(kMaxSummaryBytes + 1, ' ');  // still valid JSON, one byte too long
  write_text(summary_path(), text);
  const std::string message = refusal();
  expect_one_short_line(message);
  EXPECT_EQ(message, summary_path().string() + ": expected at most " +
                         std::to_string(kMaxSummaryBytes) + " bytes (a run summary), got " +
                         std::to_string(kMaxSummaryBytes + 1));
  text.resize(kMaxSummaryBytes);  // at the cap: read
  write_text(summary_path(), text);
  EXPECT_EQ(refusal(), "");
}

TEST_F(RunDir, AFifoIsRefusedWithoutWaitingForAWriter) {
  ASSERT_EQ(::mkfifo(summary_path().c_str(), 0600), 0);
  auto reading = std::async(std::launch::async, [this] { return refusal(); });
  if (reading.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    // Let the reader go (a writer that closes at once) before failing.
    const int fd = ::open(summary_path().c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    ADD_FAILURE() << "reading a FIFO as summary.json waited for a writer";
  }
  const std::string message = reading.get();
  EXPECT_EQ(message, summary_path().string() + ": expected a regular file, got a FIFO");
}

TEST_F(RunDir, ASymlinkToADeviceOrADirectoryIsRefused) {
  fs::create_symlink("/dev/zero", summary_path());
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(refusal(),
            summary_path().string() + ": expected a regular file, got a character device");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  fs::remove(summary_path());
  fs::create_directory(summary_path());
  EXPECT_EQ(refusal(), summary_path().string() + ": expected a regular file, got a directory");
  fs::remove(summary_path());
  EXPECT_EQ(refusal(), summary_path().string() + ": cannot open: No such file or directory");
}

TEST_F(RunDir, TextThatIsNotJsonIsRefusedWithItsPosition) {
  write_text(summary_path(), "{\"solver\": ");
  const std::string message = refusal();
  expect_one_short_line(message);
  EXPECT_NE(message.find(": /: expected valid JSON, got an error at line 1"), std::string::npos)
      << message;
  write_text(summary_path(), "[1]");
  EXPECT_EQ(refusal(), summary_path().string() + ": /: expected an object, got [1]");
}

TEST_F(RunDir, RunDirectoriesAreFoundInADirectoryOfThem) {
  for (const char* label : {"b", "a"}) {
    RunSummary s = failed_run();
    s.label = label;
    fs::create_directories(dir_ / "runs" / label);
    write_text(dir_ / "runs" / label / "summary.json", summary_text(s, json::object()));
  }
  fs::create_directories(dir_ / "runs" / "not_a_run");
  const std::vector<RunDirectory> found = read_run_directories(dir_ / "runs");
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].dir, dir_ / "runs" / "a");
  EXPECT_EQ(found[0].summary.label, "a");
  EXPECT_EQ(found[1].summary.label, "b");
  EXPECT_EQ(read_run_directories(dir_ / "runs" / "b").size(), 1u);
  EXPECT_THROW(read_run_directories(dir_ / "runs" / "not_a_run"), BadInput);
  EXPECT_THROW(read_run_directories(dir_ / "nowhere"), BadInput);
}

}  // namespace
}  // namespace clothcmp
