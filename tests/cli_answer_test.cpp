// What `clothcmp compare` tells a user by default: the conclusion first (a headline per
// pair on the terminal, the summary card first in the report), every difference named
// (energies included), agreements only with bars narrower than the figure's tolerance,
// bullet-deformable's bars from its twin, and the model gap explained.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_process.h"
#include "scratch_dir.h"
#include "summary_json.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using nlohmann::json;
using summary_json::refined_pair;

class CliAnswer : public ScratchDirTest {
 protected:
  fs::path write_scene(const std::string& name, const json& scene) const {
    const fs::path path = dir_ / name;
    cli_process::write_text(path, scene.dump(2));
    return path;
  }
  // The canonical drape at 16x16 for `duration` seconds.
  fs::path short_drape(const std::string& name, double duration) const {
    json scene = json::parse(read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/drape_sphere.json"));
    scene["cloth"]["num_width_points"] = 16;
    scene["cloth"]["num_height_points"] = 16;
    scene["simulation"]["duration"] = duration;
    return write_scene(name, scene);
  }
  // A cloth pinned at two corners swinging freely: no contact and no cap, so its step error
  // is smooth and refinement shows the integrator's order.
  fs::path swinging_cloth() const {
    return write_scene("swing.json", json::parse(R"({
      "cloth": {"width": 0.5, "height": 0.5, "num_width_points": 8, "num_height_points": 8,
                "damping": 0.0, "pinned": [[0, 0], [7, 0]]},
      "simulation": {"duration": 0.3},
      "mycloth": {"deformation_cap": false, "self_collision": false}})"));
  }
  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
};

// The line of the terminal's headline block that starts with `start` (after its indent),
// within the block of the pair titled `title`.
std::string headline_line(const std::string& out, const std::string& title,
                          const std::string& start) {
  std::istringstream lines(out);
  std::string line;
  bool in_pair = false;
  while (std::getline(lines, line)) {
    if (line.rfind(title, 0) == 0) {
      in_pair = true;
    } else if (in_pair && line.rfind("  ", 0) != 0) {
      break;
    } else if (in_pair && line.rfind("  " + start, 0) == 0) {
      return line;
    }
  }
  return {};
}

// A stiffer cloth swings differently: the bars are microns, the gap millimetres, so the
// headline's differ line names the distances and the energies, and the verdict table says
// "differ" for them.
TEST_F(CliAnswer, AFigureBeyondItsBarsIsNamedOnTheTerminalEnergiesIncluded) {
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"compare", swinging_cloth().string(), "-o", out.string(),
                             "--no-pictures", "--solvers",
                             "mycloth:integrator=symplectic_euler,"
                             "mycloth:integrator=symplectic_euler:/cloth/ks=6000:label=stiffer"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The conclusion comes first.
  EXPECT_EQ(r.out.rfind("mycloth:integrator=symplectic_euler vs stiffer at t = 0.300 s:", 0), 0u)
      << r.out;
  const std::string differ =
      headline_line(r.out, "mycloth:integrator=symplectic_euler vs stiffer", "differ:");
  EXPECT_NE(differ.find("rms "), std::string::npos) << r.out;
  EXPECT_NE(differ.find("elastic_diff "), std::string::npos) << differ;
  EXPECT_NE(differ.find(" J (bars +-"), std::string::npos) << differ;
  // The verdict table shows the energy figure too, not only the headline figures.
  const std::size_t row = r.out.find("  elastic_diff J ");
  ASSERT_NE(row, std::string::npos) << r.out;
  EXPECT_NE(r.out.substr(row, r.out.find('\n', row) - row).find("differ"), std::string::npos);
  const json s = json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(refined_pair(s, "stiffer").at("figures").at("elastic_diff").at("verdict"), "differ");
  EXPECT_NE(refined_pair(s, "stiffer").at("conclusion").get<std::string>().find("elastic_diff"),
            std::string::npos);
}

// The same run twice agrees within bars far below the default tolerances; a scene that
// asks for a tolerance below those bars gets "unresolved", not "within error".
TEST_F(CliAnswer, BarsWiderThanTheToleranceAreUnresolved) {
  json scene = json::parse(read_text(swinging_cloth()));
  const std::string runs =
      "mycloth:integrator=symplectic_euler,mycloth:integrator=symplectic_euler:label=again";
  const fs::path out = dir_ / "out";
  Result r = clothcmp({"compare", write_scene("a.json", scene).string(), "-o", out.string(),
                       "--no-pictures", "--solvers", runs});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json rms =
      refined_pair(json::parse(read_text(out / "summary.json")), "again").at("figures").at("rms");
  ASSERT_EQ(rms.at("verdict"), "within error") << rms.dump();
  const double resolution = rms.at("resolution").get<double>();
  ASSERT_GT(resolution, 0.0);

  scene["compare"]["tolerance"]["rms"] = resolution / 10.0;
  const fs::path tight = dir_ / "tight";
  r = clothcmp({"compare", write_scene("b.json", scene).string(), "-o", tight.string(),
                "--no-pictures", "--solvers", runs});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  rms =
      refined_pair(json::parse(read_text(tight / "summary.json")), "again").at("figures").at("rms");
  EXPECT_EQ(rms.at("verdict"), "unresolved") << rms.dump();
  EXPECT_NE(r.out.find("unresolved (bars +-"), std::string::npos) << r.out;
  EXPECT_NE(headline_line(r.out, "mycloth:integrator=symplectic_euler vs again", "unresolved:")
                .find("rms"),
            std::string::npos)
      << r.out;

  // A tolerance for a figure the comparison does not have is bad input, before any run.
  scene["compare"]["tolerance"] = {{"rmss", 0.001}};
  const fs::path bad = dir_ / "bad";
  r = clothcmp({"compare", write_scene("c.json", scene).string(), "-o", bad.string(),
                "--no-pictures", "--solvers", runs});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("c.json: /compare/tolerance/rmss: expected a figure"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(bad));
}

// Before the cloth meets the sphere bullet-deformable's own refinement converges; its twin
// (the matched run) gives the same bar within 5 %, at a fraction of the cost.
TEST_F(CliAnswer, TheTwinsBarAgreesWithBulletsOwn) {
  const fs::path scene = short_drape("fall.json", 0.4);
  const std::string runs = "mycloth,bullet-deformable:refine=2";
  const fs::path twin = dir_ / "twin";
  const Result r = clothcmp(
      {"compare", scene.string(), "-o", twin.string(), "--no-pictures", "--solvers", runs});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path own = dir_ / "own";
  const Result by_itself = clothcmp({"compare", scene.string(), "-o", own.string(), "--no-pictures",
                                     "--no-twin", "--solvers", runs});
  ASSERT_EQ(by_itself.exit_code, 0) << by_itself.err;

  const json with_twin = json::parse(read_text(twin / "summary.json"));
  const json without = json::parse(read_text(own / "summary.json"));
  const json& bar_twin =
      refined_pair(with_twin, "bullet-deformable").at("figures").at("rms").at("error_b");
  const json& bar_own =
      refined_pair(without, "bullet-deformable").at("figures").at("rms").at("error_b");
  ASSERT_EQ(bar_twin.at("twin"), "mycloth-matched") << bar_twin.dump();
  ASSERT_TRUE(bar_own.at("twin").is_null()) << bar_own.dump();
  ASSERT_TRUE(bar_own.at("asymptotic").get<bool>()) << bar_own.dump();
  ASSERT_TRUE(bar_twin.at("asymptotic").get<bool>()) << bar_twin.dump();
  const double e_twin = bar_twin.at("estimate").get<double>();
  const double e_own = bar_own.at("estimate").get<double>();
  EXPECT_LT(std::abs(e_twin / e_own - 1.0), 0.05) << e_twin << " against " << e_own;
  // The twin replaced Bullet's refinement runs: none was simulated.
  for (const json& run : with_twin.at("refinement").at("runs")) {
    if (run.at("label") == "bullet-deformable") {
      EXPECT_EQ(run.at("twin"), "mycloth-matched");
    }
  }
  EXPECT_EQ(read_text(twin / "refinement.csv").find("bullet-deformable-x2"), std::string::npos);
  EXPECT_NE(read_text(own / "refinement.csv").find("bullet-deformable-x2"), std::string::npos);
  EXPECT_NE(headline_line(r.out, "mycloth vs bullet-deformable", "bars:").find("twin"),
            std::string::npos);
}

// By default compare runs the matched model: the conclusion names the cap as the largest
// term of the gap, and the same model in our code follows Bullet to under a micrometre.
// The report opens with the same conclusion.
TEST_F(CliAnswer, TheDefaultConclusionExplainsTheGap) {
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"compare", short_drape("drape.json", 1.0).string(), "-o", out.string(),
                             "--solvers", "mycloth,bullet-deformable"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string model = headline_line(r.out, "mycloth vs bullet-deformable", "model:");
  ASSERT_FALSE(model.empty()) << r.out;
  const std::size_t terms = model.find("): ");
  ASSERT_NE(terms, std::string::npos) << model;
  EXPECT_EQ(model.compare(terms + 3, 4, "cap "), 0) << model;
  const json s = json::parse(read_text(out / "summary.json"));
  EXPECT_LT(s.at("matched").at("figures").at("rms").at("matched_gap").back().get<double>(), 1e-6);
  EXPECT_NE(model.find("follows bullet-deformable to"), std::string::npos) << model;

  const std::string html = read_text(out / "report.html");
  const std::size_t first_section = html.find("<section");
  ASSERT_NE(first_section, std::string::npos);
  EXPECT_EQ(html.substr(first_section, 26), "<section id=\"summary-card\"")
      << html.substr(first_section, 80);
  EXPECT_NE(html.find("<details"), std::string::npos);  // the settings, collapsed
}

// A scene without a compare section still gets error bars: two levels by default.
TEST_F(CliAnswer, ASceneWithoutACompareSectionIsRefined) {
  const fs::path out = dir_ / "out";
  const Result r =
      clothcmp({"compare", swinging_cloth().string(), "-o", out.string(), "--no-pictures",
                "--solvers", "mycloth,mycloth:integrator=symplectic_euler"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(read_text(out / "summary.json"));
  for (const json& run : s.at("refinement").at("runs")) EXPECT_EQ(run.at("levels").size(), 2u);
  EXPECT_NE(r.out.find("verdict, mycloth vs"), std::string::npos);
}

}  // namespace

namespace {

// On a plane the refined mycloth runs keep a resting point in contact, which CS184's own
// rule does not: the verdict says that the run's d1 mixes in that change of rule.
TEST_F(CliAnswer, APlaneRunsRefinementSaysWhatItsBarsMix) {
  json scene = json::parse(read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/drape_plane.json"));
  scene["cloth"]["num_width_points"] = 12;
  scene["cloth"]["num_height_points"] = 12;
  scene["simulation"]["duration"] = 0.5;
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"compare", write_scene("plane.json", scene).string(), "-o",
                             out.string(), "--no-pictures", "--solvers",
                             "mycloth,mycloth:integrator=symplectic_euler:label=euler"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("refinement of mycloth: its refined runs keep a point resting on the plane"),
            std::string::npos)
      << r.out;
  const json s = json::parse(read_text(out / "summary.json"));
  for (const json& run : s.at("refinement").at("runs"))
    EXPECT_FALSE(run.at("plane_note").is_null());
}

}  // namespace
