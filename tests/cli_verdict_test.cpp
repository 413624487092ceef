// The verdict of `clothcmp compare` through the command line: step refinement (--refine,
// --no-refine, a run's refine=N, the scene's compare.refine), --matched and its
// decomposition, and the warnings, on a short sphere drape at 16x16.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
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

class CliVerdict : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    // The canonical scene (its compare section included) at 16x16 for 1 s: the cloth
    // falls, meets the sphere at about 0.5 s and is still moving at the end.
    json scene = json::parse(read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/drape_sphere.json"));
    scene["cloth"]["num_width_points"] = 16;
    scene["cloth"]["num_height_points"] = 16;
    scene["simulation"]["duration"] = 1.0;
    scene_ = write_scene("short.json", scene);
  }

  fs::path write_scene(const std::string& name, const json& scene) const {
    const fs::path path = dir_ / name;
    cli_process::write_text(path, scene.dump(2));
    return path;
  }
  Result clothcmp(const std::vector<std::string>& arguments) const {
    return cli_process::run(CLOTHCMP_BINARY, arguments, dir_);
  }
  json summary(const fs::path& out) const { return json::parse(read_text(out / "summary.json")); }

  fs::path scene_;
};

TEST_F(CliVerdict, TheSceneRefinesEachRunWithItsOwnLevels) {
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"compare", scene_.string(), "-o", out.string(), "--no-pictures"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = summary(out);
  // drape_sphere.json: refine 2 by default, the Bullet runs 1; bullet-deformable's twin
  // (the matched run) refines twice in its place.
  for (const json& run : s.at("refinement").at("runs")) {
    const std::string label = run.at("label");
    const std::size_t levels = label == "mycloth" || label == "mycloth-matched" ? 2
                               : label == "bullet-classic"                      ? 1
                               : label == "bullet-deformable"                   ? 2
                                                                                : 0;
    EXPECT_EQ(run.at("levels").size(), levels) << run.dump();
  }
  EXPECT_TRUE(fs::exists(out / "refinement.csv"));
  const json& pair = refined_pair(s, "bullet-deformable");
  const json& rms = pair.at("figures").at("rms");
  EXPECT_EQ(rms.at("error_a").at("levels"), 2);
  EXPECT_EQ(rms.at("error_b").at("levels"), 2);
  EXPECT_EQ(rms.at("error_b").at("twin"), "mycloth-matched");
  const json& classic = refined_pair(s, "bullet-classic").at("figures").at("rms");
  EXPECT_EQ(classic.at("error_b").at("levels"), 1);
  EXPECT_TRUE(classic.at("error_b").at("order_assumed").get<bool>());
  EXPECT_FALSE(rms.at("verdict").get<std::string>().empty());
  EXPECT_FALSE(pair.at("conclusion").get<std::string>().empty());
  // The phases come from the kinetic energy: the fall comes first and ends before 1 s.
  ASSERT_FALSE(pair.at("phases").empty());
  EXPECT_EQ(pair.at("phases").front().at("phase"), "fall");
  EXPECT_LT(pair.at("phases").front().at("end_time").get<double>(), 0.9);
  // The terminal says it, and the report has the section.
  EXPECT_NE(r.out.find("verdict, mycloth vs bullet-deformable"), std::string::npos) << r.out;
  EXPECT_NE(read_text(out / "report.html").find("id=\"verdict\""), std::string::npos);
}

TEST_F(CliVerdict, NoRefineAndBadLevels) {
  const fs::path out = dir_ / "out";
  Result r = clothcmp({"compare", scene_.string(), "-o", out.string(), "--no-pictures",
                       "--no-refine", "--solvers", "mycloth,mycloth:integrator=symplectic_euler"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(summary(out).contains("refinement"));
  EXPECT_FALSE(fs::exists(out / "refinement.csv"));

  const fs::path bad = dir_ / "bad";
  r = clothcmp({"compare", scene_.string(), "-o", bad.string(), "--refine", "9"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = clothcmp({"compare", scene_.string(), "-o", bad.string(), "--solvers",
                "mycloth:refine=two,bullet-deformable"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("refine"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(bad));
}

TEST_F(CliVerdict, MatchedIsCloserAndEachTermMovesTheGapAsItShould) {
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"compare", scene_.string(), "-o", out.string(), "--no-pictures",
                             "--no-refine", "--matched", "--solvers", "mycloth,bullet-deformable"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = summary(out);
  const json& matched = s.at("matched");
  const json& rms = matched.at("figures").at("rms");
  const double default_gap = s.at("pairs").at(0).at("figures").at("rms").at("last").get<double>();
  const double matched_gap = rms.at("matched_gap").back().get<double>();
  EXPECT_LT(matched_gap, default_gap);

  const auto contribution = [&](const std::string& term, std::size_t time) {
    return rms.at("terms").at(term).at("contribution").at(time).get<double>();
  };
  // At the scene's own step the per-step laws are the per-second ones: no effect beyond
  // rounding.
  for (std::size_t t = 0; t < matched.at("times").size(); ++t) {
    EXPECT_LT(std::abs(contribution("per_step_damping", t)), 1e-9);
    EXPECT_LT(std::abs(contribution("per_step_friction", t)), 1e-9);
  }
  // The first time is the end of the fall: before contact the matched model is Bullet's
  // recurrence (the same springs, integrator and drag), and the cap has nothing to do.
  ASSERT_EQ(matched.at("times").size(), 2u);  // the end of the fall, and 1 s (the last frame)
  EXPECT_LT(matched.at("times").at(0).get<double>(), 0.6);
  EXPECT_LT(rms.at("matched_gap").at(0).get<double>(), 1e-6);
  EXPECT_LT(std::abs(contribution("cap", 0)), 1e-9);
  // With Bullet's contact rule and its sparse signed distance field the matched run stays
  // on Bullet's discrete motion through the contact too: well under a micrometre at 1 s,
  // where CS184's rule alone is millimetres away.
  EXPECT_LT(matched_gap, 1e-6);
  // After contact the cap is the largest term: switched on, it moves the cloth by
  // millimetres; CS184's collision rule moves it by millimetres too.
  EXPECT_GT(std::abs(contribution("cap", 1)), 1e-3);
  EXPECT_GT(std::abs(contribution("cs184_contact", 1)), 1e-3);
  // Verlet against symplectic Euler (both with CS184's rule) differs only in whether the
  // drag takes its share of the step's gravity: a small term.
  EXPECT_LT(std::abs(contribution("verlet", 1)), std::abs(contribution("cap", 1)));
  EXPECT_NE(matched.at("summary").get<std::string>().find("Before contact"), std::string::npos);
  EXPECT_NE(r.out.find("matched model:"), std::string::npos);
  EXPECT_NE(read_text(out / "report.html").find("id=\"matched\""), std::string::npos);

  const fs::path bad = dir_ / "bad";
  const Result no_bullet = clothcmp({"compare", scene_.string(), "-o", bad.string(), "--matched",
                                     "--solvers", "mycloth,bullet-classic"});
  EXPECT_EQ(no_bullet.exit_code, 2);
  EXPECT_NE(no_bullet.err.find("bullet-deformable"), std::string::npos) << no_bullet.err;
}

TEST_F(CliVerdict, WarningsSayWhatTheNumbersHide) {
  json scene = json::parse(read_text(scene_));
  scene["bullet"]["contact_hardness"] = 0.5;
  const fs::path hard = write_scene("hard.json", scene);
  const fs::path out = dir_ / "out";
  const Result r = clothcmp({"compare", hard.string(), "-o", out.string(), "--no-pictures",
                             "--no-refine", "--solvers", "mycloth,bullet-deformable"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = summary(out);
  std::string all;
  for (const json& w : s.at("warnings")) all += w.get<std::string>() + "\n";
  EXPECT_NE(all.find("mycloth is not at rest at the end"), std::string::npos) << all;
  EXPECT_NE(all.find("deformation cap acted"), std::string::npos) << all;
  EXPECT_NE(all.find("contact_hardness = 0.5 has no effect on bullet-deformable"),
            std::string::npos)
      << all;
  EXPECT_NE(r.out.find("warning: "), std::string::npos);
}

}  // namespace
