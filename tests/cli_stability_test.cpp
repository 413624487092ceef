// `clothcmp stability` through the command line: the suite on two hard cases (its CSV,
// JSON and HTML, the lead-up of each run that blew up and `render --forensics` of it), its
// independence of --threads, its refusal of bad input before anything is written, and
// --max-step on a small, fast scene.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/comparison/report.h"
#include "core/run_files.h"
#include "scratch_dir.h"
#include "tests/csv_reader.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using nlohmann::json;

fs::path source(const std::string& relative) { return fs::path(CLOTHCMP_SOURCE_DIR) / relative; }

const std::string kStiff = "scenes/hard/ks_500000.json";  // both runs blow up (energy)
const std::string kCoarse = "scenes/hard/grid_5x5.json";  // neither does
const std::string kRuns = "mycloth,bullet-deformable";

using test_csv::parse_csv;

// The index of `name` in a CSV header; fails the test when it is missing.
std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t k = 0; k < header.size(); ++k) {
    if (header[k] == name) return k;
  }
  ADD_FAILURE() << "no column " << name;
  return header.size();
}

std::size_t count(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) {
    ++n;
  }
  return n;
}

bool is_png(const fs::path& path) {
  const std::string bytes = read_text(path);
  return bytes.size() > 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

class CliStability : public ScratchDirTest {
 protected:
  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
  // `clothcmp -q stability ARGUMENTS...`. The quiet flag goes before the command: after
  // it, `stability` refuses it (see StabilityTakesQuietAfterTheCommand).
  Result stability(std::vector<std::string> arguments) const {
    arguments.insert(arguments.begin(), {"-q", "stability"});
    return clothcmp(arguments);
  }
  // The suite of the two hard cases with mycloth and bullet-deformable into `out`.
  Result two_cases(const fs::path& out, const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> arguments = {
        source(kStiff).string(), source(kCoarse).string(), "--solvers", kRuns, "-o", out.string()};
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    return stability(arguments);
  }
  fs::path write_scene(const std::string& name, const json& scene) const {
    const fs::path path = dir_ / name;
    cli_process::write_text(path, scene.dump(2));
    return path;
  }
  // The coarse case with `stability` set to `section`.
  fs::path coarse_with_stability(const std::string& name, const json& section) const {
    json scene = json::parse(read_text(source(kCoarse)));
    scene["stability"] = section;
    return write_scene(name, scene);
  }
};

TEST_F(CliStability, TwoCasesGiveOneRowPerCaseAndRunAndTheLeadUpOfEachBlowUp) {
  const fs::path out = dir_ / "out";
  const Result r = two_cases(out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");  // quiet: no table
  ASSERT_TRUE(fs::exists(out / "stability.csv"));
  ASSERT_TRUE(fs::exists(out / "stability.json"));
  ASSERT_TRUE(fs::exists(out / "stability.html"));

  // By case, then by run, in the order given.
  const json suite = json::parse(read_text(out / "stability.json"));
  const json& rows = suite.at("rows");
  ASSERT_EQ(rows.size(), 4u) << suite.dump(1);
  const std::vector<std::pair<std::string, std::string>> order = {
      {"ks_500000", "mycloth"},
      {"ks_500000", "bullet-deformable"},
      {"grid_5x5", "mycloth"},
      {"grid_5x5", "bullet-deformable"}};
  for (std::size_t k = 0; k < order.size(); ++k) {
    EXPECT_EQ(rows[k].at("case"), order[k].first) << k;
    EXPECT_EQ(rows[k].at("run"), order[k].second) << k;
  }
  const std::string stiff_comment = json::parse(read_text(source(kStiff))).at("comment");
  const std::string coarse_comment = json::parse(read_text(source(kCoarse))).at("comment");
  ASSERT_FALSE(stiff_comment.empty());
  ASSERT_FALSE(coarse_comment.empty());
  EXPECT_EQ(rows[0].at("comment"), stiff_comment);
  EXPECT_EQ(rows[2].at("comment"), coarse_comment);

  // ks 500 000: both blow up by the energy rule and leave their lead-up.
  for (std::size_t k = 0; k < 2; ++k) {
    const json& row = rows[k];
    SCOPED_TRACE(row.at("run").get<std::string>());
    EXPECT_EQ(row.at("verdict"), "blew up") << row.dump(1);
    const json& failure = row.at("failure");
    ASSERT_TRUE(failure.is_object()) << row.dump(1);
    EXPECT_EQ(failure.at("rule"), "energy");
    EXPECT_GT(failure.at("value").get<double>(), failure.at("bound").get<double>());
    ASSERT_TRUE(row.at("forensics").is_string()) << row.dump(1);
    const fs::path lead_up = row.at("forensics").get<std::string>();
    EXPECT_EQ(fs::weakly_canonical(lead_up),
              fs::weakly_canonical(out / "runs" / "ks_500000" / row.at("run").get<std::string>()));
    ASSERT_TRUE(fs::is_directory(lead_up));
    ASSERT_TRUE(fs::exists(lead_up / "forensics.bin"));
    ASSERT_TRUE(fs::exists(lead_up / "summary.json"));
    const json summary = json::parse(read_text(lead_up / "summary.json"));
    EXPECT_EQ(summary.at("status"), "failed");
    EXPECT_EQ(summary.at("failure"), failure);
    // The failing state is the ring's last.
    const std::vector<clothcmp::StoredFrame> states =
        clothcmp::read_states(lead_up / "forensics.bin");
    ASSERT_FALSE(states.empty());
    EXPECT_EQ(states.back().frame, failure.at("step").get<std::int64_t>());
    EXPECT_EQ(summary.at("forensics").at("states").get<std::size_t>(), states.size());
  }
  // The 5x5 grid: no failure, nothing written for it.
  for (std::size_t k = 2; k < 4; ++k) {
    EXPECT_TRUE(rows[k].at("failure").is_null()) << rows[k].dump(1);
    EXPECT_TRUE(rows[k].at("forensics").is_null()) << rows[k].dump(1);
    EXPECT_NE(rows[k].at("verdict"), "blew up");
  }
  EXPECT_FALSE(fs::exists(out / "runs" / "grid_5x5"));

  // The CSV: a header and the same four rows, its rule column the JSON's.
  const std::vector<std::vector<std::string>> csv = parse_csv(read_text(out / "stability.csv"));
  ASSERT_EQ(csv.size(), 5u);
  const std::vector<std::string>& header = csv.front();
  const std::size_t case_column = column(header, "case"), run_column = column(header, "run"),
                    verdict_column = column(header, "verdict"),
                    rule_column = column(header, "rule"), step_column = column(header, "step");
  for (std::size_t k = 0; k < 4; ++k) {
    const std::vector<std::string>& row = csv[k + 1];
    ASSERT_EQ(row.size(), header.size()) << k;
    EXPECT_EQ(row.at(case_column), rows[k].at("case").get<std::string>());
    EXPECT_EQ(row.at(run_column), rows[k].at("run").get<std::string>());
    EXPECT_EQ(row.at(verdict_column), rows[k].at("verdict").get<std::string>());
    const json& failure = rows[k].at("failure");
    EXPECT_EQ(row.at(rule_column), failure.is_null() ? "" : failure.at("rule").get<std::string>());
    EXPECT_EQ(row.at(step_column),
              failure.is_null() ? "" : std::to_string(failure.at("step").get<std::int64_t>()));
  }
  EXPECT_EQ(csv[1].at(rule_column), "energy");
  EXPECT_EQ(csv[2].at(rule_column), "energy");

  // The page: each case's comment, escaped, and the two blow-ups.
  const std::string html = read_text(out / "stability.html");
  EXPECT_NE(stiff_comment,
            clothcmp::html_escape(stiff_comment));  // "CS184's": the escaping is tested
  EXPECT_NE(html.find(clothcmp::html_escape(stiff_comment)), std::string::npos);
  EXPECT_NE(html.find(clothcmp::html_escape(coarse_comment)), std::string::npos);
  EXPECT_EQ(count(html, ">blew up<"), 2u);

  // The lead-up draws.
  const fs::path pictures = dir_ / "pictures";
  const Result render = clothcmp({"render", rows[0].at("forensics").get<std::string>(),
                                  "--forensics", "-o", pictures.string(), "-q"});
  ASSERT_EQ(render.exit_code, 0) << render.err;
  ASSERT_TRUE(fs::exists(pictures / "forensics.png"));
  EXPECT_TRUE(is_png(pictures / "forensics.png"));
}

// -q/--quiet is a flag of every command (docs/run.md, docs/compare.md, docs/render.md,
// docs/sweep.md); `stability` should take it after its name as run, compare, render and sweep
// do (docs/stability.md: `clothcmp stability ... [--quiet]`).
TEST_F(CliStability, StabilityTakesQuietAfterTheCommand) {
  const fs::path out = dir_ / "out";
  const Result r = clothcmp(
      {"stability", source(kCoarse).string(), "--solvers", "mycloth", "-o", out.string(), "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_TRUE(fs::exists(out / "stability.json"));
}

TEST_F(CliStability, TheVerdictsDoNotDependOnTheThreads) {
  const fs::path one = dir_ / "one", two = dir_ / "two";
  const Result r1 = two_cases(one, {"--threads", "1"});
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  const Result r2 = two_cases(two, {"--threads", "2"});
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const json a = json::parse(read_text(one / "stability.json"));
  const json b = json::parse(read_text(two / "stability.json"));
  EXPECT_EQ(a.at("threads"), 1);
  EXPECT_EQ(b.at("threads"), 2);
  ASSERT_EQ(a.at("rows").size(), 4u);
  ASSERT_EQ(b.at("rows").size(), 4u);
  std::size_t failed = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    json x = a.at("rows")[k], y = b.at("rows")[k];
    x.erase("wall_seconds");
    y.erase("wall_seconds");
    // The lead-up is in each suite's own directory: compared by where it is inside it.
    const auto inside = [](json& row, const fs::path& out) {
      if (row.at("forensics").is_string()) {
        row["forensics"] =
            fs::relative(row.at("forensics").get<std::string>(), out).generic_string();
      }
    };
    inside(x, one);
    inside(y, two);
    EXPECT_EQ(x, y) << "row " << k << "\n" << x.dump(1) << "\n" << y.dump(1);
    if (x.at("failure").is_object()) {
      ++failed;
      const std::string lead_up = x.at("forensics").get<std::string>();
      EXPECT_EQ(read_text(one / lead_up / "forensics.bin"),
                read_text(two / lead_up / "forensics.bin"))
          << lead_up;
    }
  }
  EXPECT_EQ(failed, 2u);  // the comparison covered failure times, steps and vertices
}

// Bad input: exit 2, one line on standard error containing `names`, and no output directory.
void expect_refused(const Result& r, const fs::path& out, const std::string& names) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.out, "");
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // exactly one line
  EXPECT_EQ(r.err.rfind("clothcmp: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(names), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << r.err;
}

TEST_F(CliStability, AMissingSceneIsRefused) {
  const fs::path out = dir_ / "out";
  const fs::path missing = dir_ / "no_such_scene.json";
  expect_refused(stability({missing.string(), "-o", out.string()}), out, "no_such_scene.json");
}

TEST_F(CliStability, ADirectoryWithoutScenesIsRefused) {
  const fs::path out = dir_ / "out";
  const fs::path empty = dir_ / "no_scenes";
  fs::create_directories(empty);
  cli_process::write_text(empty / "notes.txt", "{}");
  const Result r = stability({empty.string(), "-o", out.string()});
  expect_refused(r, out, "no_scenes");
  EXPECT_NE(r.err.find(".json"), std::string::npos) << r.err;
}

TEST_F(CliStability, ABadStabilityBoundIsRefusedWithItsJsonPath) {
  const fs::path out = dir_ / "out";
  const fs::path scene = coarse_with_stability("negative_strain.json", {{"max_strain", -1}});
  const Result r = stability({scene.string(), "-o", out.string()});
  expect_refused(r, out, "/stability/max_strain");
  EXPECT_NE(r.err.find("negative_strain.json"), std::string::npos) << r.err;
}

TEST_F(CliStability, AnUnknownStabilityKeyIsRefused) {
  const fs::path out = dir_ / "out";
  const fs::path scene = coarse_with_stability("misspelt.json", {{"max_strian", 1.0}});
  const Result r = stability({scene.string(), "-o", out.string()});
  expect_refused(r, out, "/stability/max_strian");
  EXPECT_NE(r.err.find("max_strain"), std::string::npos) << r.err;  // the closest known key
}

// Bad input (exit code 2) writes nothing (docs/run.md, docs/compare.md: "Nothing is written").
TEST_F(CliStability, AnUnknownSolverIsRefusedBeforeTheOutputDirectoryIsMade) {
  const fs::path out = dir_ / "out";
  expect_refused(
      stability({source(kCoarse).string(), "--solvers", "mycloth,nosuch", "-o", out.string()}), out,
      "\"nosuch\"");
}

TEST_F(CliStability, AnUnknownSolverIsRefusedByTheMaxStepStudy) {
  const fs::path out = dir_ / "out";
  expect_refused(stability({source(kCoarse).string(), "--max-step", "--solvers", "nosuch", "-o",
                            out.string()}),
                 out, "\"nosuch\"");
}

TEST_F(CliStability, ZeroThreadsIsRefused) {
  const fs::path out = dir_ / "out";
  expect_refused(stability({source(kCoarse).string(), "--solvers", "mycloth", "--threads", "0",
                            "-o", out.string()}),
                 out, "--threads");
}

// --max-step on a 10x10 cloth with ks 5000: the explicit bound scales as 1 / sqrt(ks), and
// so, roughly, does the largest stable step. 0.6 s, so the cloth reaches the sphere (at
// about 0.35 s): before that it falls freely, unstrained, and any step is stable.
TEST_F(CliStability, MaxStepBracketsTheLargestStableStepAtEachKs) {
  json scene = json::parse(read_text(source(kCoarse)));
  scene["comment"] = "a 10x10 cloth onto the sphere, for --max-step";
  scene["cloth"]["num_width_points"] = 10;
  scene["cloth"]["num_height_points"] = 10;
  scene["cloth"]["ks"] = 5000.0;
  scene["simulation"]["duration"] = 0.6;
  ASSERT_TRUE(scene.contains("sphere"));
  const fs::path path = write_scene("small_drape.json", scene);
  const fs::path out = dir_ / "out";
  const Result r = stability({path.string(), "--max-step", "--solvers", "mycloth:label=verlet",
                              "--ks", "5000,50000", "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const std::vector<std::vector<std::string>> csv = parse_csv(read_text(out / "max_step.csv"));
  ASSERT_FALSE(csv.empty());
  const std::vector<std::string>& header = csv.front();
  const std::size_t search = column(header, "search"), label = column(header, "label"),
                    ks = column(header, "ks"), dt = column(header, "dt"),
                    bound = column(header, "bound"), stable = column(header, "stable"),
                    unstable = column(header, "unstable"), bracketed = column(header, "bracketed"),
                    rule = column(header, "rule");
  std::vector<std::vector<std::string>> steps, stiffness;
  for (std::size_t k = 1; k < csv.size(); ++k) {
    ASSERT_EQ(csv[k].size(), header.size()) << k;
    (csv[k].at(search) == "step" ? steps : stiffness).push_back(csv[k]);
  }
  // One step row per ks, in the ladder's order; and the ks search at the scene's step,
  // which MaxStepSettings does by default (ks_search) and the command keeps.
  ASSERT_EQ(steps.size(), 2u);
  ASSERT_EQ(stiffness.size(), 1u);
  ASSERT_EQ(csv.size(), 4u);
  EXPECT_EQ(std::stod(steps[0].at(ks)), 5000.0);
  EXPECT_EQ(std::stod(steps[1].at(ks)), 50000.0);
  for (const std::vector<std::string>& row : steps) {
    SCOPED_TRACE("ks " + row.at(ks));
    EXPECT_EQ(row.at(label), "verlet");
    ASSERT_EQ(row.at(bracketed), "1");
    ASSERT_FALSE(row.at(unstable).empty());
    const double s = std::stod(row.at(stable)), u = std::stod(row.at(unstable));
    EXPECT_GT(s, 0.0);
    EXPECT_LT(s, u);
    EXPECT_LE(u / s, 1.02 + 1e-12);      // the default --tolerance
    EXPECT_FALSE(row.at(rule).empty());  // the rule the unstable step broke
  }
  EXPECT_LT(std::stod(steps[1].at(stable)), std::stod(steps[0].at(stable)));
  const double bound_soft = std::stod(steps[0].at(bound)),
               bound_stiff = std::stod(steps[1].at(bound));
  EXPECT_NEAR(bound_soft / bound_stiff, std::sqrt(10.0), 1e-9 * std::sqrt(10.0));
  // The ks search at the scene's step (30 steps per frame at 90 frames/s): its bound is the
  // ks at which 2 / omega_max is that step.
  const double scene_dt = 1.0 / 2700.0;
  ASSERT_FALSE(stiffness[0].at(dt).empty());
  EXPECT_NEAR(std::stod(stiffness[0].at(dt)), scene_dt, 1e-12 * scene_dt);
  const double bound_ks = 5000.0 * std::pow(bound_soft / scene_dt, 2);
  EXPECT_NEAR(std::stod(stiffness[0].at(bound)), bound_ks, 1e-9 * bound_ks);

  const json study = json::parse(read_text(out / "max_step.json"));
  ASSERT_EQ(study.size(), 1u);
  EXPECT_EQ(study[0].at("scene"), "small_drape");
  EXPECT_EQ(study[0].at("steps").size(), 2u);
  EXPECT_NE(read_text(out / "max_step.html").find("<svg"), std::string::npos);
  ASSERT_TRUE(fs::exists(out / "max_step_small_drape.png"));
  EXPECT_TRUE(is_png(out / "max_step_small_drape.png"));
}

}  // namespace
