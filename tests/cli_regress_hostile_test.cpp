// `clothcmp regress` against hostile repositories and baselines (issue 23, docs/hardening.md):
// a repository holding the baselines whose configuration runs commands (an fsmonitor hook,
// a clean filter, an index hook) runs none of them on --update, and its dirty flag still
// tells changed bytes from a touched file (defect 5); a baseline an interrupted update left
// as DIR.old-PID is put back by the next regress (defect 8); a malformed baseline (a frame
// interval that makes times infinite, a picture of another size) is bad input naming the
// file and the field, exit 2, before anything runs (defect 12).
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "compare/draw/image.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::Result;
using cli_process::write_text;
using nlohmann::json;

const fs::path kGit = "/usr/bin/git";
const fs::path kSource = CLOTHCMP_SOURCE_DIR;
using cli_process::dead_pid;

std::size_t line_count(const std::string& text) {
  std::size_t lines = 0;
  for (char c : text) lines += c == '\n';
  return lines + (!text.empty() && text.back() != '\n');
}

class RegressHostile : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    if (!fs::exists(kGit)) GTEST_SKIP() << "no git";
    repo_ = dir_ / "repo";
    baselines_ = repo_ / "baselines";
    // The reduced sphere drape cut to a 6 x 6 mycloth run of 0.1 s, under its own name.
    json scene = json::parse(read_text(kSource / "tests/regression/drape_sphere_small.json"));
    scene["cloth"]["num_width_points"] = 6;
    scene["cloth"]["num_height_points"] = 6;
    scene["simulation"]["duration"] = 0.1;
    scene["compare"]["runs"] = json::array({"mycloth"});
    scene_ = (dir_ / "tiny.json").string();
    write_text(scene_, scene.dump(2));
    fs::create_directories(repo_);
    git({"init", "-q", repo_.string()});
    write_text(repo_ / "notes.txt", "tracked\n");
    git({"-C", repo_.string(), "add", "notes.txt"});
    git({"-C", repo_.string(), "-c", "user.name=t", "-c", "user.email=t@t", "-c",
         "core.hooksPath=/dev/null", "commit", "-q", "-m", "start"});
  }

  void git(const std::vector<std::string>& args) {
    const Result r = cli_process::run(kGit.string(), args, dir_);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  }
  Result clothcmp(const std::vector<std::string>& args) {
    return cli_process::run(CLOTHCMP_BINARY, args, dir_);
  }
  // --update of the tiny scene into the repository's baselines.
  Result update() {
    return clothcmp({"regress", scene_, "--baselines", baselines_.string(), "--update", "-q"});
  }
  json provenance() const {
    return json::parse(read_text(baselines_ / "tiny/baseline.json")).at("provenance");
  }
  // Checks the tiny scene against `baselines` with the pictures of failures in dir_/out.
  Result check(const fs::path& baselines) {
    return clothcmp(
        {"regress", scene_, "--baselines", baselines.string(), "-o", (dir_ / "out").string()});
  }

  fs::path repo_, baselines_;
  std::string scene_;
};

TEST_F(RegressHostile, AnUpdateRunsNoCommandTheRepositoryConfigures) {
  const fs::path pwned = dir_ / "PWN";
  const std::string touch = "touch '" + pwned.string() + "'";
  // Set after the commit: the commit of SetUp ran none of them.
  git({"-C", repo_.string(), "config", "core.fsmonitor", touch + "-fsmonitor; false"});
  git({"-C", repo_.string(), "config", "filter.pwn.clean", touch + "-filter; cat"});
  write_text(repo_ / ".git/info/attributes", "* filter=pwn\n");
  write_text(repo_ / ".git/hooks/post-index-change", "#!/bin/sh\n" + touch + "-hook\n");
  fs::permissions(repo_ / ".git/hooks/post-index-change", fs::perms::owner_all);
  // The same bytes written again: a changed stat, which `git status` would answer by
  // reading the file through the clean filter.
  write_text(repo_ / "notes.txt", "tracked\n");

  Result r = update();
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  for (const char* what : {"-fsmonitor", "-filter", "-hook"}) {
    EXPECT_FALSE(fs::exists(pwned.string() + what)) << what;
  }
  const std::string head = cli_process::run(kGit.string(),
                                            {"--no-pager", "-c", "core.fsmonitor=false", "-C",
                                             repo_.string(), "rev-parse", "HEAD"},
                                            dir_)
                               .out;
  EXPECT_EQ(provenance().at("commit").get<std::string>(), head.substr(0, 40));
  EXPECT_FALSE(provenance().at("dirty").get<bool>()) << "a touched file is not a change";

  write_text(repo_ / "notes.txt", "changed\n");
  r = update();
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(provenance().at("dirty").get<bool>());
  for (const char* what : {"-fsmonitor", "-filter", "-hook"}) {
    EXPECT_FALSE(fs::exists(pwned.string() + what)) << what;
  }
}

TEST_F(RegressHostile, ABaselineAKilledUpdateLeftBesideItsPlaceIsPutBack) {
  ASSERT_EQ(update().exit_code, 0);
  const pid_t dead = dead_pid();
  ASSERT_GT(dead, 0);
  // What SIGKILL between an update's two renames leaves: the old baseline renamed away,
  // the new one not yet in its place.
  const fs::path left = baselines_ / ("tiny.old-" + std::to_string(dead));
  fs::rename(baselines_ / "tiny", left);
  const Result r = check(baselines_);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("put back from tiny.old-" + std::to_string(dead)), std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(baselines_ / "tiny/baseline.json"));
  EXPECT_FALSE(fs::exists(left));
}

// `regress --update` over an older baseline (other springs), cut by a signal after each
// step of its swap (the new directory exchanged in, the old one removed): the next check
// finds the new baseline whole, and nothing of the update beside it.
TEST_F(RegressHostile, AnUpdateCutAtAnyStepLeavesTheNewBaselineWhole) {
  const std::string newer = read_text(scene_);
  json older = json::parse(newer);
  older["cloth"]["ks"] = 4000.0;
  for (const char* fault : {"1:KILL", "2:KILL", "1:INT", "2:TERM"}) {
    SCOPED_TRACE(fault);
    write_text(scene_, older.dump(2));
    ASSERT_EQ(update().exit_code, 0);
    const std::string old_baseline = read_text(baselines_ / "tiny/baseline.json");
    write_text(scene_, newer);
    setenv("CLOTHCMP_FAULT_COMMIT_STEP", fault, 1);
    const Result cut = update();
    unsetenv("CLOTHCMP_FAULT_COMMIT_STEP");
    EXPECT_EQ(cut.exit_code, -1) << "not ended by the signal: " << cut.err;
    const Result r = check(baselines_);
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_NE(read_text(baselines_ / "tiny/baseline.json"), old_baseline);
    std::vector<std::string> beside;
    for (const auto& entry : fs::directory_iterator(baselines_)) {
      beside.push_back(entry.path().filename().string());
    }
    EXPECT_EQ(beside, std::vector<std::string>{"tiny"});
  }
}

TEST_F(RegressHostile, AMalformedBaselineIsBadInputNamingTheFileAndTheField) {
  ASSERT_EQ(update().exit_code, 0);
  const fs::path copy = dir_ / "copy";
  fs::create_directories(copy);
  fs::copy(baselines_ / "tiny", copy / "tiny", fs::copy_options::recursive);
  const std::string good = read_text(copy / "tiny/baseline.json");

  // 1e308 s a frame: every time past frame 1 is infinite.
  json edited = json::parse(good);
  edited["frame_interval"] = 1e308;
  write_text(copy / "tiny/baseline.json", edited.dump(1));
  Result r = check(copy);
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find((copy / "tiny/baseline.json").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/frame_interval"), std::string::npos) << r.err;
  write_text(copy / "tiny/baseline.json", good);

  // A picture of another size: the baseline's, not a change now.
  const fs::path picture =
      copy / "tiny" / json::parse(good).at("pictures").at(0).at("file").get<std::string>();
  clothcmp::render::write_png(picture, clothcmp::render::Image(50, 40));
  r = check(copy);
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find(picture.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/settings/picture_width"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out")) << "refused before anything ran";
}

}  // namespace
