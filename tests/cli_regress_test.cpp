// `clothcmp regress` through the command line, on the reduced canonical scenes and their
// stored baselines (tests/regression, tests/baselines): an unchanged tree passes with one
// line; ks 5 % higher in a copy of a scene fails on the figures that moved, naming each,
// one line per figure, with a picture, a page and a JUnit file; the single-precision Bullet build
// passes the measured class and fails the exact one; --update refuses without a commit, and in a
// repository of its own records one and says what changed (-q: in one line); bad input is refused
// before anything runs.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using cli_process::lines_of;
using cli_process::read_text;
using cli_process::Result;
using nlohmann::json;

const fs::path kSource = CLOTHCMP_SOURCE_DIR;
const std::string kSphere = (kSource / "tests/regression/drape_sphere_small.json").string();
const std::string kPlane = (kSource / "tests/regression/drape_plane_small.json").string();
const std::string kBaselines = (kSource / "tests/baselines").string();

class RegressCli : public ScratchDirTest {
 protected:
  Result clothcmp(const std::vector<std::string>& args,
                  const std::string& binary = CLOTHCMP_BINARY) {
    return cli_process::run(binary, args, dir_);
  }
  // A copy of a reduced scene with `edit` applied, under the same name (so it is checked
  // against that scene's baseline).
  std::string edited_copy(const std::string& scene, const std::function<void(json&)>& edit,
                          const std::string& folder = "scenes") {
    json j = json::parse(read_text(scene));
    edit(j);
    const fs::path copy = dir_ / folder / fs::path(scene).filename();
    fs::create_directories(copy.parent_path());
    cli_process::write_text(copy, j.dump(2));
    return copy.string();
  }
};

bool has_line(const std::string& text, const std::string& a, const std::string& b = "") {
  for (const std::string& line : lines_of(text)) {
    if (line.find(a) != std::string::npos && line.find(b) != std::string::npos) return true;
  }
  return false;
}

TEST_F(RegressCli, AnUnchangedTreePassesQuietlyWithOneLine) {
  const Result r = clothcmp(
      {"regress", kSphere, kPlane, "--baselines", kBaselines, "-o", (dir_ / "out").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::vector<std::string> lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 1u) << r.out;
  EXPECT_TRUE(lines[0].starts_with("regress: 2 scenes, ")) << lines[0];
  EXPECT_NE(lines[0].find("checks passed"), std::string::npos) << lines[0];
  EXPECT_FALSE(fs::exists(dir_ / "out")) << "a pass writes no picture";
}

TEST_F(RegressCli, KsFivePercentHigherFailsOnTheFiguresThatMovedAndSaysWhere) {
  const std::string scene = edited_copy(
      kSphere, [](json& j) { j["cloth"]["ks"] = j["cloth"]["ks"].get<double>() * 1.05; });
  const fs::path junit = dir_ / "regress.xml";
  const fs::path out = dir_ / "out";
  const Result r = clothcmp(
      {"regress", scene, "--baselines", kBaselines, "-o", out.string(), "--junit", junit.string()});
  ASSERT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_EQ(lines_of(r.out).front(),
            "drape_sphere_small: the scene file changed since the baseline: failures expected")
      << r.out;
  // Every run's exact final state moved, and mycloth's figures left their measured bands
  // (mycloth does not depend on Bullet's precision: its band is the tight level).
  for (const char* run : {"mycloth", "bullet-classic", "bullet-deformable"}) {
    EXPECT_TRUE(has_line(r.out, std::string(run) + ": final_state [exact]", "SHA-256")) << r.out;
  }
  // One line per figure, its classes merged, with its deviation in band widths.
  for (const char* figure : {"elastic", "com_y", "kinetic", "max_strain"}) {
    const std::string start = std::string("drape_sphere_small: mycloth: ") + figure + " [";
    EXPECT_TRUE(has_line(r.out, start, "measured] out of band from frame")) << figure << r.out;
    EXPECT_TRUE(has_line(r.out, start, " band widths (")) << figure << r.out;
    int lines = 0;
    for (const std::string& line : lines_of(r.out)) lines += line.starts_with(start) ? 1 : 0;
    EXPECT_EQ(lines, 1) << figure << "\n" << r.out;
  }
  // The sag of a stiffer cloth is a real change for the Bullet paths too: their height
  // leaves the band measured across float and double builds.
  EXPECT_TRUE(has_line(r.out, "bullet-deformable: com_y [", "measured] out of band")) << r.out;
  // A picture of the first frame out of band for each run whose own figures moved, beside
  // the page of the failed curves.
  EXPECT_TRUE(has_line(r.out, "picture of the first frame out of band:", "mycloth")) << r.out;
  EXPECT_TRUE(fs::is_regular_file(out / "failures.html"));
  int pictures = 0;
  for (const auto& entry : fs::directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    if (name == "failures.html") continue;
    EXPECT_EQ(entry.path().extension(), ".png");
    const std::string run = name.substr(0, name.find("-frame")).substr(name.find('-') + 1);
    EXPECT_TRUE(has_line(r.out, "drape_sphere_small: " + run + ": ", "out of band from frame"))
        << name << " pictures a run none of whose own figures moved\n"
        << r.out;
    ++pictures;
  }
  const json sphere = json::parse(read_text(kSphere));
  EXPECT_EQ(pictures, static_cast<int>(sphere["compare"]["regress"]["runs"].size()));
  const std::string xml = read_text(junit);
  EXPECT_NE(xml.find("<testcase classname=\"drape_sphere_small.mycloth\" name=\"elastic "
                     "[measured]\"><failure"),
            std::string::npos);
  EXPECT_TRUE(lines_of(r.out).back().starts_with("regress: ")) << r.out;
  EXPECT_NE(lines_of(r.out).back().find("checks failed in 1 of 1 scenes"), std::string::npos);
}

TEST_F(RegressCli, TheFloatBuildPassesTheMeasuredClassAndFailsTheExactOne) {
#ifndef CLOTHCMP_FLOAT_BINARY
  GTEST_SKIP() << "built without CLOTHCMP_FLOAT_TWIN";
#else
  const std::vector<std::string> args = {
      "regress", kSphere, kPlane, "--baselines", kBaselines, "-o", (dir_ / "out").string()};
  std::vector<std::string> measured = args;
  measured.insert(measured.end(), {"--tolerance", "measured"});
  const Result pass = clothcmp(measured, CLOTHCMP_FLOAT_BINARY);
  EXPECT_EQ(pass.exit_code, 0) << pass.out << pass.err;
  EXPECT_NE(pass.out.find("not checked at --tolerance measured"), std::string::npos) << pass.out;

  const Result fail = clothcmp(args, CLOTHCMP_FLOAT_BINARY);
  ASSERT_EQ(fail.exit_code, 1) << fail.out << fail.err;
  EXPECT_TRUE(has_line(fail.out, "note:", "another build")) << fail.out;
  EXPECT_TRUE(has_line(fail.out, "bullet-classic: final_state [exact]",
                       "holds the hash of a double build only"))
      << fail.out;
  // Nothing of the measured class fails: what the float build changes is inside the bands
  // measured from it.
  for (const std::string& line : lines_of(fail.out)) {
    EXPECT_EQ(line.find("measured]"), std::string::npos)
        << line;  // [measured] or [tight, measured]
  }
#endif
}

TEST_F(RegressCli, UpdateRefusesWithoutACommitAndWritesNothing) {
  const fs::path baselines = dir_ / "baselines";  // the temp dir is not in a git work tree
  const Result r = clothcmp({"regress", kSphere, "--baselines", baselines.string(), "--update"});
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("commit"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(baselines));
}

TEST_F(RegressCli, UpdateInARepositoryRecordsTheCommitAndSaysWhatChanged) {
  const fs::path git = "/usr/bin/git";
  if (!fs::exists(git)) GTEST_SKIP() << "no git";
  const std::string repo = (dir_ / "repo").string();
  fs::create_directories(repo);
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"init", "-q", repo},
           {"-C", repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q",
            "--allow-empty", "-m", "start"}}) {
    ASSERT_EQ(cli_process::run(git.string(), args, dir_).exit_code, 0);
  }
  const std::string baselines = repo + "/baselines";
  const std::string scene = edited_copy(kSphere, [](json& j) {
    j["cloth"]["num_width_points"] = 8;
    j["cloth"]["num_height_points"] = 8;
    j["simulation"]["duration"] = 0.8;  // the cloth meets the sphere at about 0.5 s
    j["compare"]["runs"] = json::array({"mycloth"});
    j["compare"]["regress"].erase("runs");  // regress guards compare's one run
  });
  const Result made = clothcmp({"regress", scene, "--baselines", baselines, "--update"});
  ASSERT_EQ(made.exit_code, 0) << made.out << made.err;
  EXPECT_TRUE(has_line(made.out, "drape_sphere_small: new baseline")) << made.out;
  const json baseline =
      json::parse(read_text(fs::path(baselines) / "drape_sphere_small/baseline.json"));
  const std::string head =
      cli_process::run(git.string(), {"-C", repo, "rev-parse", "HEAD"}, dir_).out;
  EXPECT_EQ(baseline["provenance"]["commit"].get<std::string>(), head.substr(0, 40));
  EXPECT_EQ(clothcmp({"regress", scene, "--baselines", baselines, "-q"}).exit_code, 0);

  // 5 % stiffer: the update names the figures that moved and by how much.
  const std::string stiffer = edited_copy(
      scene, [](json& j) { j["cloth"]["ks"] = 5250.0; }, "stiffer");
  const Result updated = clothcmp({"regress", stiffer, "--baselines", baselines, "--update"});
  ASSERT_EQ(updated.exit_code, 0) << updated.out << updated.err;
  EXPECT_TRUE(has_line(updated.out, "mycloth/elastic: moved by up to", "at frame")) << updated.out;
  EXPECT_TRUE(has_line(updated.out, "mycloth: final state hash")) << updated.out;
  EXPECT_TRUE(has_line(updated.out, "figures unchanged")) << updated.out;
  EXPECT_EQ(clothcmp({"regress", stiffer, "--baselines", baselines, "-q"}).exit_code, 0);
  EXPECT_EQ(clothcmp({"regress", scene, "--baselines", baselines, "-q"}).exit_code, 1);

  // -q shortens what an update prints to a line per scene; it still says what moved.
  const Result quiet = clothcmp({"regress", scene, "--baselines", baselines, "--update", "-q"});
  ASSERT_EQ(quiet.exit_code, 0) << quiet.out << quiet.err;
  const std::vector<std::string> lines = lines_of(quiet.out);
  ASSERT_EQ(lines.size(), 1u) << quiet.out;
  EXPECT_TRUE(lines[0].starts_with("drape_sphere_small: ")) << lines[0];
  EXPECT_TRUE(has_line(lines[0], "figures moved, largest mycloth/", "% of its scale at frame"))
      << lines[0];
  EXPECT_TRUE(has_line(lines[0], "; 1 hash changed")) << lines[0];
}

TEST_F(RegressCli, BadInputIsRefusedBeforeAnythingRuns) {
  const fs::path out = dir_ / "out";
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"regress", kSphere, "--baselines", (dir_ / "none").string()}, "no baseline"},
      {{"regress", kSphere, "--baselines", kBaselines, "--tolerance", "loose"}, "--tolerance"},
      {{"regress", kSphere, "--baselines", kBaselines, "--spread-from", kBaselines},
       "--spread-from"},
      {{"regress", kSphere, kSphere, "--baselines", kBaselines}, "a second scene named"},
      {{"regress", (dir_ / "missing.json").string(), "--baselines", kBaselines}, "missing.json"},
      {{"regress", kSphere, "--baselines", kBaselines, "--junit", dir_.string()}, "--junit"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"-o", out.string()});
    const Result r = clothcmp(args);
    EXPECT_EQ(r.exit_code, 2) << c.message << "\n" << r.out << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

}  // namespace
