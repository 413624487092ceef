// Runs as named specifications through the command line: `clothcmp solvers`, the
// SOLVER:KEY=VALUE form of --solver/--solvers, labels in every output, the scene form
// (compare.runs), scene overrides, and bad specifications (exit 2, one line naming the
// option, the allowed values and the closest known name, nothing written).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/run/solvers.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;

using cli_process::read_text;
using cli_process::Result;
using cli_process::write_text;

class CliRunSpec : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    // The canonical sphere drape for 2 frames at 16x16: quick, with contact ahead.
    nlohmann::json scene = nlohmann::json::parse(
        read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/drape_sphere.json"));
    scene["cloth"]["num_width_points"] = 16;
    scene["cloth"]["num_height_points"] = 16;
    scene["simulation"]["duration"] = 2.0 / 90.0;
    scene_ = dir_ / "small.json";
    write_text(scene_, scene.dump(2));
  }

  // Runs clothcmp with an argument vector (no shell); captures its output.
  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }

  fs::path scene_;
};

int line_count(const std::string& text) {
  int lines = 0;
  for (const char c : text) lines += c == '\n';
  return lines;
}

TEST_F(CliRunSpec, SolversListsEveryOptionWithDefaultRangeAndUnit) {
  const Result r = clothcmp({"solvers", scene_.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const clothcmp::SolverEntry& entry : clothcmp::solver_registry()) {
    EXPECT_NE(r.out.find(entry.name + ": "), std::string::npos) << entry.name;
    for (const clothcmp::OptionSpec& option : entry.options) {
      EXPECT_NE(r.out.find("  " + option.name + " "), std::string::npos) << option.name;
    }
  }
  // Units and ranges are shown, and defaults come from the scene.
  EXPECT_NE(r.out.find("1/s"), std::string::npos);
  EXPECT_NE(r.out.find("one of verlet, symplectic_euler, implicit_euler, xpbd"), std::string::npos);
  EXPECT_NE(r.out.find("default verlet"), std::string::npos);
}

TEST_F(CliRunSpec, UnknownOptionNamesTheClosestAndWritesNothing) {
  const fs::path out = dir_ / "out";
  const Result r =
      clothcmp({"run", scene_.string(), "-o", out.string(), "--solver", "mycloth:integratr=xpbd"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("unknown option \"integratr\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean \"integrator\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("steps_per_frame"), std::string::npos) << r.err;  // the known ones
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliRunSpec, BadValuesNameTheAllowedValues) {
  const struct {
    const char* spec;
    const char* expected;
  } cases[] = {
      {"mycloth:integrator=xpdb",
       "one of verlet, symplectic_euler, implicit_euler, xpbd, got \"xpdb\"; did you mean "
       "\"xpbd\""},
      {"mycloth:steps_per_frame=0", "an integer in [1, 10000000], got 0"},
      {"mycloth:steps_per_frame=2.5", "an integer in [1, 10000000], got 2.5"},
      {"mycloth:dt=0.001", "dividing the frame interval"},
      {"mycloth:dt=0.005555555555555556:steps_per_frame=3", "disagree"},
      {"mycloth:deformation_cap=yes", "true or false, got \"yes\""},
      {"mycloth:damping=101", "a number in [0, 100], got 101"},
      {"bullet-deformable:position_iterations=3", "unknown option \"position_iterations\""},
      {"bulet-classic", "did you mean \"bullet-classic\""},
      {"mycloth:label=a,b", "unknown solver \"b\""},  // the comma splits runs
      {"mycloth:label=bad/label", "label \"bad/label\""},
      {"mycloth:/cloth/ks=-5", "/cloth/ks: expected a number > 0, got -5"},
      {"mycloth:integrator=verlet:integrator=xpbd", "given twice"},
  };
  for (const auto& c : cases) {
    const fs::path out = dir_ / "out";
    const Result r = clothcmp({"compare", scene_.string(), "-o", out.string(), "--no-pictures",
                               "--solvers", std::string("mycloth,") + c.spec});
    EXPECT_EQ(r.exit_code, 2) << c.spec << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1) << c.spec << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.spec << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.spec;
  }
}

TEST_F(CliRunSpec, LabelsNameTheRunInEveryOutput) {
  const fs::path out = dir_ / "cmp";
  const Result r =
      clothcmp({"-q", "compare", scene_.string(), "-o", out.string(), "--no-pictures", "--solvers",
                "mycloth,mycloth:integrator=symplectic_euler:damping_model=per_second,"
                "mycloth:/sphere/origin=[0.5,0.1,0.5]:label=low-sphere"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = read_text(out / "metrics.csv");
  EXPECT_NE(csv.find(",mycloth,mycloth:integrator=symplectic_euler:damping_model=per_second,"),
            std::string::npos);
  EXPECT_NE(csv.find(",mycloth,low-sphere,"), std::string::npos);
  const nlohmann::json summary = nlohmann::json::parse(read_text(out / "summary.json"));
  ASSERT_EQ(summary["runs"].size(), 3u);
  EXPECT_EQ(summary["runs"][1]["label"],
            "mycloth:integrator=symplectic_euler:damping_model=per_second");
  EXPECT_EQ(summary["runs"][1]["settings"]["integrator"], "symplectic_euler");
  EXPECT_EQ(summary["runs"][1]["settings"]["damping_model"], "per_second");
  EXPECT_EQ(summary["runs"][2]["label"], "low-sphere");
  EXPECT_EQ(summary["runs"][2]["spec"], "mycloth:/sphere/origin=[0.5,0.1,0.5]:label=low-sphere");
  EXPECT_EQ(summary["pairs"][1]["b"], "low-sphere");
  // The report names the runs by label too.
  const std::string report = read_text(out / "report.html");
  EXPECT_NE(report.find("low-sphere"), std::string::npos);
}

TEST_F(CliRunSpec, RunDirectoryIsNamedByTheLabel) {
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const Result r = clothcmp(
      {"-q", "run", scene_.string(), "--solver", "mycloth:integrator=symplectic_euler:label=semi"});
  fs::current_path(cwd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path run_dir = dir_ / "out" / "small" / "semi";
  ASSERT_TRUE(fs::is_regular_file(run_dir / "summary.json"));
  const nlohmann::json summary = nlohmann::json::parse(read_text(run_dir / "summary.json"));
  EXPECT_EQ(summary["label"], "semi");
  EXPECT_EQ(summary["solver"], "mycloth");
  EXPECT_EQ(summary["options"]["integrator"], "symplectic_euler");
}

// The scene form and the command-line form of the same run give bit-identical states.
TEST_F(CliRunSpec, SceneFormEqualsCommandLineForm) {
  nlohmann::json scene = nlohmann::json::parse(read_text(scene_));
  scene["compare"]["runs"] = {
      "mycloth",
      {{"solver", "mycloth"},
       {"label", "stiff"},
       {"options", {{"integrator", "symplectic_euler"}, {"steps_per_frame", 60}}},
       {"scene", {{"cloth", {{"ks", 20000}}}}}}};
  const fs::path with_runs = dir_ / "with_runs.json";
  write_text(with_runs, scene.dump(2));
  const Result from_scene =
      clothcmp({"-q", "compare", with_runs.string(), "-o", (dir_ / "a").string(), "--no-pictures"});
  ASSERT_EQ(from_scene.exit_code, 0) << from_scene.err;
  const Result from_flags = clothcmp({"-q", "compare", scene_.string(), "-o", (dir_ / "b").string(),
                                      "--no-pictures", "--solvers",
                                      "mycloth,mycloth:integrator=symplectic_euler:steps_per_frame="
                                      "60:/cloth/ks=20000:label=stiff"});
  ASSERT_EQ(from_flags.exit_code, 0) << from_flags.err;
  const std::string a = read_text(dir_ / "a" / "metrics.csv");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, read_text(dir_ / "b" / "metrics.csv"));
  // The override took effect: the stiff run is not the default one.
  const nlohmann::json summary = nlohmann::json::parse(read_text(dir_ / "a" / "summary.json"));
  EXPECT_GT(summary["pairs"][0]["figures"]["rms"]["last"].get<double>(), 0.0);
}

// The values of one CSV column, by header name.
std::vector<std::string> csv_column(const std::string& csv, const std::string& name) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream cells(line);
  for (std::string cell; std::getline(cells, cell, ',');) header.push_back(cell);
  const auto column = std::find(header.begin(), header.end(), name) - header.begin();
  std::vector<std::string> values;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (long c = 0; c <= column && std::getline(row, cell, ','); ++c) {
    }
    values.push_back(cell);
  }
  return values;
}

// A run with its own stiffness is measured with its own springs in the comparison, as
// `clothcmp run` measures it.
TEST_F(CliRunSpec, OverriddenRunIsMeasuredWithItsOwnModel) {
  // Pinned at two corners, so the springs stretch from the first frame on.
  nlohmann::json scene = nlohmann::json::parse(read_text(scene_));
  scene["cloth"]["pinned"] = {{0, 0}, {15, 0}};
  const fs::path pinned = dir_ / "pinned.json";
  write_text(pinned, scene.dump(2));
  const std::string stiff = "mycloth:/cloth/ks=20000";
  ASSERT_EQ(clothcmp({"-q", "compare", pinned.string(), "-o", (dir_ / "cmp").string(),
                      "--no-pictures", "--solvers", "mycloth," + stiff})
                .exit_code,
            0);
  ASSERT_EQ(
      clothcmp({"-q", "run", pinned.string(), "-o", (dir_ / "run").string(), "--solver", stiff})
          .exit_code,
      0);
  const std::vector<std::string> compared =
      csv_column(read_text(dir_ / "cmp" / "metrics.csv"), "elastic_b");
  const std::vector<std::string> alone =
      csv_column(read_text(dir_ / "run" / "frames.csv"), "elastic");
  ASSERT_EQ(compared.size(), 3u);
  EXPECT_EQ(compared, alone);
  EXPECT_NE(compared.back(),
            csv_column(read_text(dir_ / "cmp" / "metrics.csv"), "elastic_a").back());
}

TEST_F(CliRunSpec, RunsThatChangeTheGridAreNotCompared) {
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"compare", scene_.string(), "-o", out.string(), "--solvers",
                             "mycloth,mycloth:/cloth/num_width_points=20"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("same 16 x 16 grid"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliRunSpec, DuplicateLabelsAreRefused) {
  const Result r = clothcmp({"compare", scene_.string(), "-o", (dir_ / "o").string(), "--solvers",
                             "mycloth,mycloth:label=mycloth"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("two runs are labelled \"mycloth\""), std::string::npos) << r.err;
}

}  // namespace
