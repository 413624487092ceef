// clothcmp regress in process: a rerun of the reduced canonical scene passes against
// itself and against its stored baseline; mycloth's spring force changed by 1e-6 relative
// (through the SolverFactory test seam, not in the product) is caught by the tight class
// while the Bullet runs stay inside theirs (and only mycloth is pictured); a Bullet run and a
// mycloth run are each held to their own figures and to the distance between them.
#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <memory>
#include <string>

#include "compare/regress/baseline.h"
#include "compare/regress/failure_report.h"
#include "compare/regress/regress.h"
#include "compare/run/solvers.h"

namespace {

namespace fs = std::filesystem;
using namespace clothcmp;

const std::string kScene =
    std::string(CLOTHCMP_SOURCE_DIR) + "/tests/regression/drape_sphere_small.json";
const fs::path kBaselines = fs::path(CLOTHCMP_SOURCE_DIR) / "tests" / "baselines";

// Builds mycloth's solver on a copy of its model whose springs are `1 + relative` times
// as stiff: the spring force changes by that much, nothing else (the figures are still
// measured with the scene's springs). The copies live as long as the factory.
struct StifferMycloth {
  double relative = 0.0;
  std::shared_ptr<std::deque<PreparedRun>> kept = std::make_shared<std::deque<PreparedRun>>();
  std::unique_ptr<Solver> operator()(const PreparedRun& run) const {
    if (run.spec.solver != "mycloth") return make_solver(run);
    PreparedRun& copy = kept->emplace_back(run);
    auto model = std::make_shared<Model>(*run.model);
    for (double& k : model->kind_stiffness) k *= 1.0 + relative;
    copy.model = model;
    return make_solver(copy);
  }
};

MeasuredScene measure(const SolverFactory& factory = {}) {
  MeasureOptions options;
  options.threads = 2;
  options.factory = factory;
  return measure_scene(kScene, options);
}

std::vector<const FigureCheck*> failed(const SceneCheck& check) {
  std::vector<const FigureCheck*> out;
  for (const FigureCheck& c : check.checks) {
    if (c.failed()) out.push_back(&c);
  }
  return out;
}

std::string listed(const SceneCheck& check) {
  std::string text;
  for (const std::string& line : failure_lines(check)) text += line + "\n";
  return text;
}

class RegressTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { reference_ = std::make_unique<MeasuredScene>(measure()); }
  static void TearDownTestSuite() { reference_.reset(); }
  static const RegressResult& reference() { return reference_->result; }

 private:
  static std::unique_ptr<MeasuredScene> reference_;
};
std::unique_ptr<MeasuredScene> RegressTest::reference_;

TEST_F(RegressTest, AnUnchangedRerunPassesEveryCheckAtTheExactClass) {
  const MeasuredScene again = measure();
  const SceneCheck check = check_against_baseline(reference(), again.result);
  EXPECT_EQ(check.failures(), 0u) << listed(check);
  // Every run's hash, status and figures were checked, none skipped.
  std::size_t hashes = 0;
  for (const FigureCheck& c : check.checks) {
    EXPECT_TRUE(c.checked) << c.name();
    hashes += c.figure == "final_state" ? 1 : 0;
  }
  EXPECT_EQ(hashes, reference().runs.size());
}

TEST_F(RegressTest, TheStoredBaselineOfTheReducedSceneHoldsForThisBuild) {
  const RegressResult stored = read_baseline(baseline_dir(kBaselines, "drape_sphere_small"));
  // Another build (float Bullet, another compiler) is held only to the measured class.
  const bool same_build = build_id(stored.provenance) == build_id(reference().provenance);
  const SceneCheck check = check_against_baseline(
      stored, reference(), same_build ? ToleranceClass::exact : ToleranceClass::measured);
  EXPECT_EQ(check.failures(), 0u) << listed(check);
}

TEST_F(RegressTest, ASpringForceOneMillionthStifferIsCaughtByTheTightClass) {
  const MeasuredScene changed = measure(StifferMycloth{1e-6});
  const SceneCheck check = check_against_baseline(reference(), changed.result);
  bool tight_mycloth = false, tight_elastic = false;
  for (const FigureCheck* c : failed(check)) {
    // Only mycloth changed: no Bullet run's own figure moves.
    EXPECT_TRUE(c->owner.starts_with("mycloth")) << c->name();
    if (c->tolerance == ToleranceClass::tight && c->owner == "mycloth") tight_mycloth = true;
    if (c->tolerance == ToleranceClass::tight && c->name() == "mycloth/elastic") {
      tight_elastic = true;
      // The first frame out of band is in the short horizon, after the cloth meets the
      // sphere (springs carry no load in a free fall, so a stiffer spring changes nothing
      // before).
      EXPECT_LE(c->time, reference().settings.short_horizon + 1e-12);
      EXPECT_GT(c->time, 0.3);
      EXPECT_NE(c->got, c->expected);
    }
  }
  EXPECT_TRUE(tight_mycloth) << listed(check);
  EXPECT_TRUE(tight_elastic) << listed(check);
  // The cross-solver distances move with mycloth: a pair is checked too.
  bool pair_failed = false;
  for (const FigureCheck* c : failed(check))
    pair_failed |= c->owner == "mycloth vs bullet-deformable";
  EXPECT_TRUE(pair_failed) << listed(check);
  // Only the mycloth runs' own figures moved: they alone are pictured, not a pair's second
  // run (a Bullet path).
  const std::vector<PictureOfRun> pictured = runs_to_picture(check);
  ASSERT_FALSE(pictured.empty()) << listed(check);
  EXPECT_EQ(pictured[0].run, "mycloth");
  for (const PictureOfRun& p : pictured) EXPECT_TRUE(p.run.starts_with("mycloth")) << p.run;
}

TEST_F(RegressTest, ASpringForceChangeBelowTheTightToleranceOfItsFiguresPasses) {
  // 1e-13 relative moves the states by rounding only: far below 1e-9 of any figure's scale,
  // though the hash of the exact final state sees it.
  // The distance between two mycloth runs (two integrators, 2 mm apart) moves by the
  // rounding of both, which can exceed the tight level of so small a figure: not checked.
  const auto between_mycloth_runs = [](const FigureCheck& c) {
    return c.owner.starts_with("mycloth") && c.owner.find(" vs mycloth") != std::string::npos;
  };
  const MeasuredScene changed = measure(StifferMycloth{1e-13});
  const SceneCheck check = check_against_baseline(reference(), changed.result);
  bool hash_moved = false;
  for (const FigureCheck* c : failed(check)) {
    if (between_mycloth_runs(*c)) continue;
    EXPECT_EQ(c->tolerance, ToleranceClass::exact) << c->name() << ": " << c->detail;
    hash_moved |= c->name() == "mycloth/final_state";
  }
  EXPECT_TRUE(hash_moved) << "the change reached the state";
  const SceneCheck measured_only =
      check_against_baseline(reference(), changed.result, ToleranceClass::tight);
  for (const FigureCheck& c : measured_only.checks) {
    EXPECT_TRUE(!c.failed() || between_mycloth_runs(c)) << c.name() << ": " << c.detail;
  }
}

TEST_F(RegressTest, EachRunAndTheDistanceBetweenThemHaveTheirOwnFigures) {
  for (const RunResult& run : reference().runs) {
    for (const FigureId id : kRegressRunFigures) {
      const std::string_view figure = clothcmp::figure(id).name;
      EXPECT_NE(reference().find(run.label + "/" + std::string(figure)), nullptr)
          << run.label << "/" << figure;
    }
  }
  for (const char* pair : {"mycloth vs bullet-classic", "mycloth vs bullet-deformable"}) {
    for (const FigureId id : kRegressPairFigures) {
      const std::string_view figure = clothcmp::figure(id).name;
      const FigureSeries* s = reference().find(std::string(pair) + "/" + std::string(figure));
      ASSERT_NE(s, nullptr) << pair << "/" << figure;
      EXPECT_EQ(s->values.size(), reference().frames.size());
    }
  }
  // The distance at the last frame is not zero: the two solvers differ, and the stored
  // band is what holds that difference in place.
  EXPECT_GT(reference().find("mycloth vs bullet-deformable/rms")->values.back(), 1e-4);
}

}  // namespace
