// `clothcmp sweep` through the binary: a small sweep's files and verdict, a plan run through
// GNU parallel and collected back to the same error table, and bad input (exit 2, one line,
// nothing written).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_process.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kSmallScene = std::string(CLOTHCMP_SOURCE_DIR) + "/tests/data/sweep_small.json";

using cli_process::lines_of;
using cli_process::read_text;
using cli_process::Result;

// The fields of a CSV line without quoted commas (sweep.csv's failure column is empty here).
std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  for (char c : line) {
    if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(field);
  return fields;
}

class CliSweep : public ScratchDirTest {
 protected:
  // Runs `program` with an argument vector (no shell).
  Result spawn(std::vector<std::string> args) const {
    const std::string program = args.front();
    args.erase(args.begin());
    return cli_process::run(program, args, dir_);
  }
  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
};

TEST_F(CliSweep, SmallSweepWritesItsFilesAndAVerdictNamingAConfiguration) {
  const fs::path out = dir_ / "sweep";
  const Result r = clothcmp({"sweep", kSmallScene, "-o", out.string(), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"sweep.csv", "sweep.json", "sweep.html", "sweep.png"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  const std::string html = read_text(out / "sweep.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(read_text(out / "sweep.png").substr(1, 3), "PNG");

  // The verdict names a configuration of the table: a family and its steps per frame.
  std::string verdict;
  for (const std::string& line : lines_of(r.out)) {
    if (line.rfind("for ", 0) == 0) verdict = line;
  }
  ASSERT_FALSE(verdict.empty()) << r.out;
  bool named = false;
  const std::vector<std::string> rows = lines_of(read_text(out / "sweep.csv"));
  ASSERT_GT(rows.size(), 1u);
  EXPECT_EQ(fields_of(rows[0])[0], "family");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const std::vector<std::string> f = fields_of(rows[i]);
    const std::string is = "the fastest is " + f[0] + " at dt";
    const std::string steps = "(" + f[4] + " steps per frame)";
    const std::size_t at = verdict.find(is);
    if (at != std::string::npos && verdict.find(steps, at) == verdict.find('(', at)) named = true;
  }
  EXPECT_TRUE(named) << verdict;
}

// --matched adds mycloth running bullet-deformable's model over the same ladder: the two
// families follow one discrete motion, so the sweep says so and gives their cost ratio at
// equal steps (equal work, whatever converged).
TEST_F(CliSweep, MatchedFamilyFollowsBulletAndItsCostRatioIsReported) {
  const fs::path out = dir_ / "matched";
  const Result r = clothcmp({"sweep", kSmallScene, "-o", out.string(), "-q", "--matched",
                             "--solvers", "bullet-deformable:substeps_per_frame=[4,8]"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("same model: mycloth-matched follows bullet-deformable's discrete motion"),
            std::string::npos)
      << r.out;
  const json s = json::parse(read_text(out / "sweep.json"));
  ASSERT_EQ(s.at("families").size(), 2u);
  EXPECT_EQ(s.at("families").at(1).at("name"), "mycloth-matched");
  EXPECT_EQ(s.at("families").at(1).at("ladder"), s.at("families").at(0).at("ladder"));
  ASSERT_EQ(s.at("same_model").size(), 1u);
  const json& same = s.at("same_model").at(0);
  EXPECT_LT(same.at("reference_discrepancy_rms_mean").get<double>(), 1e-9);
  ASSERT_EQ(same.at("rungs").size(), 2u);
  for (const json& rung : same.at("rungs")) {
    EXPECT_LT(rung.at("rms_mean_difference").get<double>(), 1e-9);
    EXPECT_GT(rung.at("bullet_cost_over_mycloth_cost").get<double>(), 0.0);
  }
  // Without a deformable family there is nothing to match.
  const Result none = clothcmp({"sweep", kSmallScene, "-o", (dir_ / "none").string(), "-q",
                                "--matched", "--solvers", "mycloth"});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("--matched: expected a bullet-deformable family"), std::string::npos)
      << none.err;
  EXPECT_FALSE(fs::exists(dir_ / "none"));
}

// A reduced drape with a mycloth family and bullet-deformable: the matched twin (on by
// default) runs Bullet's discrete model reference_factor times finer than Bullet's own
// reference, follows Bullet's finest run, and its converged reference is Bullet's, so the
// verdict compares the two at equal error on a converged measure.
TEST_F(CliSweep, BulletQualifiesThroughItsTwinsReference) {
  const std::string scene = std::string(CLOTHCMP_SOURCE_DIR) + "/tests/data/sweep_twin.json";
  const fs::path out = dir_ / "twin";
  const Result r = clothcmp({"sweep", scene, "-o", out.string(), "-q", "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("twin: at 160 steps per frame mycloth-matched is"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("faster than the fastest Bullet run at that error"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("model discrepancy between their references"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("bullet-deformable left out"), std::string::npos) << r.out;
  const json s = json::parse(read_text(out / "sweep.json"));
  ASSERT_EQ(s.at("twins").size(), 1u);
  EXPECT_TRUE(s.at("twins").at(0).at("follows").get<bool>());
  const json& used = s.at("verdict").at("families_used");
  EXPECT_NE(std::find(used.begin(), used.end(), json("bullet-deformable")), used.end()) << used;
  for (const json& ref : s.at("references")) {
    if (ref.at("family") != "bullet-deformable") continue;
    EXPECT_EQ(ref.at("twin"), "mycloth-matched");
    EXPECT_EQ(ref.at("label"), "mycloth-matched-s1280");
    EXPECT_EQ(ref.at("steps_per_frame"), 8 * 160);
  }
}

TEST_F(CliSweep, PlanThroughGnuParallelCollectsToTheSameErrors) {
  if (!fs::exists("/usr/bin/parallel")) GTEST_SKIP() << "GNU parallel is not installed";
  const fs::path in_process = dir_ / "in_process", planned = dir_ / "planned",
                 collected = dir_ / "collected", plan = dir_ / "plan.txt";
  ASSERT_EQ(clothcmp({"sweep", kSmallScene, "-o", in_process.string(), "-q"}).exit_code, 0);
  const Result p =
      clothcmp({"sweep", kSmallScene, "-o", planned.string(), "--plan", plan.string()});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const std::vector<std::string> plan_lines = lines_of(read_text(plan));
  ASSERT_EQ(plan_lines.size(), 14u);  // 8 rungs, 3 references, 3 check runs
  const Result g = spawn(
      {"/usr/bin/parallel", "--will-cite", "--halt", "now,fail=1", "-j", "2", "-a", plan.string()});
  ASSERT_EQ(g.exit_code, 0) << g.out << g.err;
  const Result c = clothcmp(
      {"sweep", kSmallScene, "-o", collected.string(), "--collect", (planned / "runs").string()});
  ASSERT_EQ(c.exit_code, 0) << c.err;

  // Every column up to the observed orders (all but repeats, costs and the front) is equal,
  // the phase errors included (the phases come from the references' kinetic energy, read
  // back from states.bin).
  const std::vector<std::string> a = lines_of(read_text(in_process / "sweep.csv"));
  const std::vector<std::string> b = lines_of(read_text(collected / "sweep.csv"));
  ASSERT_EQ(a.size(), b.size());
  const std::vector<std::string> header = fields_of(a[0]);
  const std::size_t repeats =
      static_cast<std::size_t>(std::find(header.begin(), header.end(), "repeats") - header.begin());
  ASSERT_LT(repeats, header.size());
  ASSERT_EQ(header[repeats - 1], "order_rms_rest");
  for (const char* name : {"centre_height", "rms_fall", "rms_impact", "rms_settling", "rms_rest"}) {
    EXPECT_NE(std::find(header.begin(), header.end(), name), header.end()) << name;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::vector<std::string> fa = fields_of(a[i]), fb = fields_of(b[i]);
    for (std::size_t k = 0; k < repeats; ++k) {
      EXPECT_EQ(fa[k], fb[k]) << "row " << i << " column " << header[k];
    }
  }
}

TEST_F(CliSweep, BadInputExitsTwoWithOneLineAndWritesNothing) {
  const fs::path out = dir_ / "out";
  const auto one_line = [](const Result& r) {
    return r.err.size() > 0 && r.err.find('\n') == r.err.size() - 1;
  };
  Result r = clothcmp({"sweep", (dir_ / "missing.json").string(), "-o", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  r = clothcmp({"sweep", kSmallScene, "-o", out.string(), "--solvers", "mycloth:integratr=xpbd"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  EXPECT_NE(r.err.find("integrator"), std::string::npos) << r.err;
  r = clothcmp({"sweep", kSmallScene, "-o", out.string(), "--measure", "worst"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  fs::create_directories(dir_ / "empty");
  r = clothcmp({"sweep", kSmallScene, "-o", out.string(), "--collect", (dir_ / "empty").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  r = clothcmp({"sweep", kSmallScene, "-o", out.string(), "--plan", "p.txt", "--collect",
                (dir_ / "empty").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
