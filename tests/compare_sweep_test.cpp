// `clothcmp sweep` in process: the Pareto front (constructed data and a real small sweep),
// the verdict naming an existing configuration, the grid, plan lines that parse back, the
// stand-in stability rule, and bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "compare/sweep/plan.h"
#include "compare/sweep/sweep.h"
#include "core/text.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using namespace clothcmp;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::string kSmallScene = std::string(CLOTHCMP_SOURCE_DIR) + "/tests/data/sweep_small.json";

// Every front point is dominated by no usable point; every other usable point is dominated.
void expect_front_exact(const std::vector<double>& cost, const std::vector<double>& error,
                        const std::vector<bool>& front) {
  ASSERT_EQ(front.size(), cost.size());
  const auto usable = [&](std::size_t i) {
    return std::isfinite(cost[i]) && std::isfinite(error[i]) && cost[i] > 0 && error[i] > 0;
  };
  for (std::size_t i = 0; i < cost.size(); ++i) {
    if (!usable(i)) {
      EXPECT_FALSE(front[i]) << i;
      continue;
    }
    bool dominated = false;
    for (std::size_t j = 0; j < cost.size(); ++j) {
      if (j != i && usable(j) && cost[j] <= cost[i] && error[j] <= error[i] &&
          (cost[j] < cost[i] || error[j] < error[i])) {
        dominated = true;
      }
    }
    EXPECT_EQ(front[i], !dominated) << "point " << i;
  }
}

TEST(SweepPareto, ConstructedData) {
  //                         0    1    2    3    4     5    6    7
  const std::vector<double> cost = {1.0, 2.0, 3.0, 1.5, 4.0, kNaN, 0.5, 2.0};
  const std::vector<double> error = {5.0, 2.0, 1.0, 6.0, 0.5, 0.1, kNaN, 2.0};
  const std::vector<bool> front = pareto_front(cost, error);
  // 0, 1, 2, 4 form the front; 3 is dominated by 0; 5 and 6 are not usable; 7 ties 1 (a tie
  // dominates neither, so both stay).
  EXPECT_EQ(front, (std::vector<bool>{true, true, true, false, true, false, false, true}));
  expect_front_exact(cost, error, front);
}

TEST(SweepPareto, EmptyAndSingle) {
  EXPECT_TRUE(pareto_front(std::vector<double>{}, std::vector<double>{}).empty());
  EXPECT_EQ(pareto_front(std::vector<double>{1.0}, std::vector<double>{1.0}),
            std::vector<bool>{true});
}

class SmallSweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new SweepScene(load_sweep_scene(kSmallScene));
    settings_ = new SweepSettings(settings_from_section(*scene_));
    grid_ = new SweepGrid(make_grid(scene_->scene, *settings_));
    std::vector<RunOutcome> outcomes = run_sweep(scene_->scene, *grid_, 1, 2, false);
    result_ = new SweepResult(assemble_sweep(*scene_, *grid_, *settings_, outcomes,
                                             *grid_->prepared.front().model, false));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete grid_;
    delete settings_;
    delete scene_;
  }
  static SweepScene* scene_;
  static SweepSettings* settings_;
  static SweepGrid* grid_;
  static SweepResult* result_;
};
SweepScene* SmallSweep::scene_ = nullptr;
SweepSettings* SmallSweep::settings_ = nullptr;
SweepGrid* SmallSweep::grid_ = nullptr;
SweepResult* SmallSweep::result_ = nullptr;

TEST_F(SmallSweep, GridHasLaddersReferencesAndStepIndependentLaws) {
  ASSERT_EQ(grid_->families.size(), 3u);
  EXPECT_EQ(grid_->families[0].name, "mycloth-verlet");
  EXPECT_EQ(grid_->families[0].ladder, (std::vector<int>{4, 8, 16}));
  EXPECT_EQ(grid_->families[0].reference_steps, 8 * 16);
  EXPECT_EQ(grid_->families[0].check_steps, 4 * 16);
  EXPECT_TRUE(grid_->families[2].bullet);
  for (const SweepRun& run : grid_->runs) {
    if (run.spec.solver != "mycloth") continue;
    const std::string text = to_text(run.spec);
    EXPECT_NE(text.find("damping_model=per_second"), std::string::npos) << text;
    EXPECT_NE(text.find("friction_model=per_second"), std::string::npos) << text;
  }
  EXPECT_EQ(result_->points.size(), 8u);  // 3 + 3 + 2 ladder rungs
  EXPECT_EQ(result_->references.size(), 3u);
  EXPECT_EQ(result_->discrepancies.size(), 3u);
}

TEST_F(SmallSweep, ParetoFrontPointsAreNonDominated) {
  std::vector<double> cost, error;
  for (const SweepPoint& p : result_->points) {
    cost.push_back(p.cost);
    error.push_back(p.failed ? kNaN : p.errors.value(result_->verdict.measure));
  }
  std::vector<bool> front;
  for (const SweepPoint& p : result_->points) front.push_back(p.pareto);
  expect_front_exact(cost, error, front);
  EXPECT_GT(std::count(front.begin(), front.end(), true), 0);
}

TEST_F(SmallSweep, VerdictNamesAnExistingConfiguration) {
  const SweepVerdict& v = result_->verdict;
  ASSERT_GE(v.fastest, 0) << v.text;
  const SweepPoint& fastest = result_->points[v.fastest];
  EXPECT_FALSE(fastest.failed);
  EXPECT_LE(fastest.errors.value(v.measure), v.threshold);
  // Named from a family that qualifies; every other family is named as left out.
  EXPECT_NE(std::find(v.families_used.begin(), v.families_used.end(), fastest.family),
            v.families_used.end());
  for (std::size_t f = 0; f < result_->families.size(); ++f) {
    const bool used = std::find(v.families_used.begin(), v.families_used.end(),
                                static_cast<int>(f)) != v.families_used.end();
    EXPECT_EQ(v.text.find(result_->families[f].name + " left out") != std::string::npos, !used)
        << v.text;
  }
  EXPECT_NE(v.text.find(result_->families[fastest.family].name), std::string::npos) << v.text;
  EXPECT_NE(v.text.find("(" + std::to_string(fastest.steps) + " steps per frame)"),
            std::string::npos)
      << v.text;
  EXPECT_GE(grid_->find(fastest.family, fastest.steps), 0);
  for (const SweepPoint& p : result_->points) {  // nothing faster qualifies
    const bool used = std::find(v.families_used.begin(), v.families_used.end(), p.family) !=
                      v.families_used.end();
    if (used && !p.failed && p.errors.value(v.measure) <= v.threshold) {
      EXPECT_GE(p.cost, fastest.cost) << p.label;
    }
  }
}

TEST_F(SmallSweep, ErrorsShrinkWithTheStepAndDoNotDependOnThreads) {
  // verlet before contact: first order, so each halving roughly halves the error.
  EXPECT_GT(result_->points[0].errors.rms_mean, result_->points[1].errors.rms_mean);
  EXPECT_GT(result_->points[1].errors.rms_mean, result_->points[2].errors.rms_mean);
  std::vector<RunOutcome> again = run_sweep(scene_->scene, *grid_, 1, 1, false);
  const SweepResult one =
      assemble_sweep(*scene_, *grid_, *settings_, again, *grid_->prepared.front().model, false);
  ASSERT_EQ(one.points.size(), result_->points.size());
  for (std::size_t i = 0; i < one.points.size(); ++i) {
    for (ErrorMeasure m : kAllMeasures) {
      const double a = one.points[i].errors.value(m), b = result_->points[i].errors.value(m);
      EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << measure_name(m) << " " << i;
    }
  }
  EXPECT_EQ(one.verdict.text.substr(0, one.verdict.text.find(" the fastest")),
            result_->verdict.text.substr(0, result_->verdict.text.find(" the fastest")));
}

TEST_F(SmallSweep, PhasesOrdersAndColumns) {
  // Every reference has phases covering its frames, a fall first.
  for (const SweepReference& r : result_->references) {
    ASSERT_FALSE(r.failed) << r.label;
    EXPECT_EQ(r.phases.fall.begin, 0) << r.label;
    EXPECT_FALSE(r.phases.fall.empty()) << r.label;
  }
  // Phase figures of a ladder point: the RMS at the phase's last frame, NaN without it.
  for (const SweepPoint& p : result_->points) {
    const SweepReference& r = result_->references[p.family];
    EXPECT_TRUE(std::isfinite(p.errors.rms_fall)) << p.label;
    EXPECT_EQ(std::isfinite(p.errors.rms_rest), !r.phases.rest.empty()) << p.label;
    if (!r.phases.rest.empty()) {
      EXPECT_EQ(p.errors.rms_rest, p.errors.rms_last) << p.label;
    }
    EXPECT_TRUE(std::isfinite(p.errors.centre_height)) << p.label;
  }
  ASSERT_EQ(result_->orders.size(), result_->families.size());
  const nlohmann::json json = sweep_json(*result_);
  ASSERT_EQ(json["observed_orders"].size(), result_->families.size());
  for (ErrorMeasure m : kAllMeasures) {
    EXPECT_TRUE(json["observed_orders"][0]["measures"].contains(measure_name(m)));
  }
  EXPECT_NE(sweep_html(*result_).find("Observed order of convergence"), std::string::npos);
  EXPECT_NE(sweep_table(*result_).find("observed order per family"), std::string::npos);
  const std::string csv = sweep_csv(*result_);
  const std::string header = csv.substr(0, csv.find('\n'));
  for (const char* column : {"centre_height", "rms_fall", "rms_impact", "rms_settling", "rms_rest",
                             "order_centre_height", "order_rms_rest"}) {
    EXPECT_NE(header.find(std::string(",") + column + ","), std::string::npos) << column;
  }
}

TEST_F(SmallSweep, PlanLinesParseBack) {
  const std::string text =
      plan_text("/opt/my tools/clothcmp", "/tmp/a b/scene.json", *grid_, "/tmp/it's/runs");
  std::vector<std::string> lines;
  std::string line;
  for (char c : text) {
    if (c == '\n') {
      lines.push_back(line);
      line.clear();
    } else {
      line += c;
    }
  }
  ASSERT_EQ(lines.size(), grid_->runs.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::vector<std::string> words = shell_split(lines[i]);
    ASSERT_EQ(words.size(), 8u) << lines[i];
    EXPECT_EQ(words[0], "/opt/my tools/clothcmp");
    EXPECT_EQ(words[1], "run");
    EXPECT_EQ(words[2], "/tmp/a b/scene.json");
    EXPECT_EQ(words[3], "--solver");
    EXPECT_EQ(words[4], to_text(grid_->runs[i].spec));
    const RunSpec back = parse_run_spec(words[4], "plan");
    EXPECT_EQ(to_text(back), to_text(grid_->runs[i].spec));
    EXPECT_EQ(words[5], "-o");
    EXPECT_EQ(words[6], "/tmp/it's/runs/" + grid_->runs[i].spec.label);
    EXPECT_EQ(words[7], "-q");
  }
}

// Issue 23, defect 3: GNU parallel reads one job per line, so a control character in any
// word of a plan (a line break above all) is refused, naming where the word came from.
TEST_F(SmallSweep, PlanRefusesAControlCharacterInAnyWord) {
  const auto refusal = [](const std::function<void()>& make) -> std::string {
    try {
      make();
    } catch (const BadInput& error) {
      return error.what();
    }
    return "";
  };
  for (const std::string bad : {"\n", "\r", "\x1b", "\x7f", "\t"}) {
    char code[8];
    std::snprintf(code, sizeof code, "0x%02x", static_cast<unsigned char>(bad[0]));
    SCOPED_TRACE(code);
    std::string message = refusal([&bad] {
      plan_text("clothcmp", "/tmp/scene.json", *grid_, "/tmp/a" + bad + "touch PWN #/runs");
    });
    EXPECT_TRUE(message.starts_with("-o: ")) << message;
    EXPECT_NE(message.find(code), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    message = refusal([&bad] {
      plan_text("/opt/a" + bad + "b/clothcmp", "/tmp/scene.json", *grid_, "/tmp/runs");
    });
    EXPECT_TRUE(message.starts_with("the clothcmp binary's path: ")) << message;
    SweepGrid grid;
    grid.runs = grid_->runs;
    grid.runs.back().spec.options.emplace_back("note", "x" + bad + "y");
    message = refusal([&grid] { plan_text("clothcmp", "/tmp/scene.json", grid, "/tmp/runs"); });
    EXPECT_NE(message.find("run " + grid.runs.back().spec.label), std::string::npos) << message;
    EXPECT_NE(message.find(code), std::string::npos) << message;
  }
}

TEST(SweepShell, QuoteRoundTrips) {
  for (const std::string word : {"plain", "a b", "it's", "''", "$HOME", "x;rm -rf /", "[1,2]",
                                 "back\\slash", "\"q\"", "tab\there", "*"}) {
    const std::vector<std::string> words = shell_split(shell_quote(word) + " next");
    ASSERT_EQ(words.size(), 2u) << word;
    EXPECT_EQ(words[0], word);
  }
  EXPECT_THROW(shell_split("a 'unterminated"), BadInput);
  EXPECT_THROW(shell_split("a $(evil)"), BadInput);
}

// Two families, mycloth and Bullet, with converged references.
SweepResult constructed_result() {
  SweepResult r;
  r.scene_name = "made_up";
  r.frames_per_second = 90;
  SweepFamily mine, bullet;
  mine.name = "mycloth-implicit_euler";
  bullet.name = "bullet-deformable";
  bullet.bullet = true;
  r.families = {mine, bullet};
  const auto point = [](int family, int steps, double cost, double error, bool failed = false) {
    SweepPoint p;
    p.family = family;
    p.steps = steps;
    p.cost = cost;
    p.errors = {error, error, error, error};
    p.failed = failed;
    return p;
  };
  r.points = {point(0, 1, 0.05, 0.004),  point(0, 2, 0.1, 0.0015),  point(0, 4, 0.2, 0.0007),
              point(1, 10, 2.0, 0.0016), point(1, 20, 4.0, 0.0009), point(1, 5, 0.01, 0, true)};
  for (int f = 0; f < 2; ++f) {
    SweepReference ref;
    ref.family = f;
    ref.change = {1e-6, 1e-6, 1e-6, 1e-6};
    ref.smallest = {0.0007, 0.0007, 0.0007, 0.0007};
    r.references.push_back(ref);
  }
  return r;
}

// The verdict on constructed points: threshold from the data, the fastest named, the ratio.
TEST(SweepVerdictTest, ConstructedResult) {
  SweepResult r = constructed_result();
  SweepVerdict v = sweep_verdict(r);
  EXPECT_TRUE(v.left_out.empty()) << v.text;
  EXPECT_DOUBLE_EQ(v.threshold, 0.001);  // both reach 0.9 mm -> 1 mm
  ASSERT_EQ(v.fastest, 2);
  ASSERT_EQ(v.fastest_other, 4);
  EXPECT_DOUBLE_EQ(v.ratio, 20.0);
  EXPECT_NE(v.text.find("mycloth-implicit_euler at dt 1/360 s (4 steps per frame)"),
            std::string::npos)
      << v.text;
  EXPECT_NE(v.text.find("20x faster than the fastest Bullet run"), std::string::npos) << v.text;
  EXPECT_EQ(v.text.find("left out"), std::string::npos) << v.text;
  r.settings.error = 5.0;  // mm
  v = sweep_verdict(r);
  EXPECT_EQ(v.fastest, 0);  // the failed Bullet run does not count, however cheap
  EXPECT_EQ(v.fastest_other, 3);
  r.settings.error = 0.1;
  v = sweep_verdict(r);
  EXPECT_EQ(v.fastest, -1);
  EXPECT_NE(v.text.find("no configuration qualifies"), std::string::npos) << v.text;
}

TEST(SweepVerdictTest, SkipsAFamilyWhoseReferenceDidNotConverge) {
  SweepResult r = constructed_result();
  r.references[1].change.rms_mean = 0.001;  // more than 0.2 x its smallest error (0.7 mm)
  r.settings.measure_given = true;          // --measure rms_mean: no switch to a measure both pass
  SweepVerdict v = sweep_verdict(r);
  EXPECT_EQ(v.families_used, std::vector<int>{0});
  ASSERT_EQ(v.left_out.size(), 1u);
  EXPECT_EQ(v.left_out[0].rfind("bullet-deformable left out: its reference did not converge", 0),
            0u)
      << v.left_out[0];
  EXPECT_NE(v.text.find("bullet-deformable left out: its reference did not converge"),
            std::string::npos)
      << v.text;
  // The Bullet points, cheaper at 1.6 mm than mycloth at 4 mm, no longer count.
  r.settings.error = 5.0;
  v = sweep_verdict(r);
  EXPECT_EQ(v.fastest, 0);
  EXPECT_EQ(v.fastest_other, -1);
  EXPECT_NE(v.text.find("mycloth-implicit_euler"), std::string::npos) << v.text;
  // A phase measure of a reference without that phase (constructed: no phases at all).
  SweepResult no_rest = constructed_result();
  no_rest.settings.measure = ErrorMeasure::rms_rest;
  no_rest.settings.measure_given = true;
  EXPECT_NE(sweep_verdict(no_rest).text.find(
                "bullet-deformable left out: its reference run has no rest phase"),
            std::string::npos);
  // A failed reference is left out too; with neither family left, no configuration is named.
  r.references[0].failed = true;
  r.references[0].failure = "stopped";
  v = sweep_verdict(r);
  EXPECT_EQ(v.fastest, -1);
  EXPECT_TRUE(v.families_used.empty());
  EXPECT_NE(v.text.find("no family qualifies"), std::string::npos) << v.text;
  EXPECT_NE(v.text.find("mycloth-implicit_euler left out: its reference failed"), std::string::npos)
      << v.text;
}

TEST(SweepVerdictTest, MeasureThatDoesNotConvergeIsLeftOutOrReplaced) {
  SweepResult r = constructed_result();
  // mycloth's RMS does not converge (order 0), its centre height halves with the step.
  r.points[0].errors.rms_mean = r.points[1].errors.rms_mean = r.points[2].errors.rms_mean = 0.004;
  r.points[0].errors.centre_height = 0.004;
  r.points[1].errors.centre_height = 0.002;
  r.points[2].errors.centre_height = 0.001;
  r.references[0].smallest.rms_mean = 0.004;
  SweepVerdict v = sweep_verdict(r);
  EXPECT_EQ(v.measure, ErrorMeasure::centre_height);
  EXPECT_TRUE(v.measure_automatic);
  EXPECT_NE(v.text.find("measure chosen automatically"), std::string::npos) << v.text;
  EXPECT_NE(v.text.find("time-averaged centre-of-mass height difference"), std::string::npos)
      << v.text;
  r.settings.measure_given = true;  // --measure rms_mean: kept, mycloth left out
  v = sweep_verdict(r);
  EXPECT_EQ(v.measure, ErrorMeasure::rms_mean);
  EXPECT_FALSE(v.measure_automatic);
  EXPECT_EQ(v.families_used, std::vector<int>{1});
  EXPECT_NE(v.text.find("mycloth-implicit_euler left out: its rms_mean does not converge"),
            std::string::npos)
      << v.text;
}

// The verdict compares mycloth with Bullet: without --measure it prefers the first
// fold-insensitive measure on which both kinds qualify, shown in that measure's unit.
TEST(SweepVerdictTest, PrefersAMeasureOnWhichMyclothAndBulletBothQualify) {
  SweepResult r = constructed_result();
  // Bullet's RMS and centre height do not converge along its ladder (order 0); its drape
  // coefficient and mycloth's halve with the step.
  for (int k : {3, 4}) {
    r.points[k].errors.rms_mean = 0.002;
    r.points[k].errors.centre_height = 0.002;
  }
  r.references[1].smallest.rms_mean = r.references[1].smallest.centre_height = 0.002;
  const double drape[] = {0.04, 0.02, 0.01, 0.008, 0.004};  // fractions: 4 % ... 0.4 %
  for (int k = 0; k < 5; ++k) r.points[k].errors.drape_last = drape[k];
  for (SweepReference& ref : r.references) {
    ref.change.drape_last = 1e-5;
    ref.smallest.drape_last = ref.family == 0 ? 0.01 : 0.004;
  }
  SweepVerdict v = sweep_verdict(r);
  EXPECT_EQ(v.measure, ErrorMeasure::drape_last) << v.text;
  EXPECT_TRUE(v.measure_automatic);
  EXPECT_EQ(v.families_used, (std::vector<int>{0, 1}));
  EXPECT_DOUBLE_EQ(v.threshold, 0.01);  // both reach 1 percentage point
  EXPECT_EQ(v.fastest, 2);
  EXPECT_EQ(v.fastest_other, 3);
  EXPECT_NE(v.text.find("drape coefficient difference at the last frame <= 1 %"), std::string::npos)
      << v.text;
  EXPECT_NE(v.text.find("qualifies no mycloth and Bullet family together"), std::string::npos)
      << v.text;
  // A threshold given in mm keeps the measures in mm: drape_last is skipped, and the
  // Chamfer distance (converging for both: the constructed errors) is taken.
  r.settings.error = 5.0;
  v = sweep_verdict(r);
  EXPECT_EQ(v.measure, ErrorMeasure::chamfer_last) << v.text;
  EXPECT_EQ(v.families_used, (std::vector<int>{0, 1}));
  // With no mm measure qualifying both, it keeps rms_mean, which qualifies mycloth.
  for (int k : {3, 4}) r.points[k].errors.chamfer_last = 0.002;
  v = sweep_verdict(r);
  EXPECT_EQ(v.measure, ErrorMeasure::rms_mean) << v.text;
  EXPECT_EQ(v.families_used, std::vector<int>{0});
  // --measure drape_last with --error in percentage points.
  r.settings.measure = ErrorMeasure::drape_last;
  r.settings.measure_given = true;
  r.settings.error = 2.0;
  v = sweep_verdict(r);
  EXPECT_DOUBLE_EQ(v.threshold, 0.02);
  EXPECT_EQ(v.fastest, 1);
  const nlohmann::json json = sweep_json([&] {
    SweepResult shown = r;
    shown.verdict = v;
    return shown;
  }());
  EXPECT_EQ(json["verdict"]["unit_shown"], "%");
  EXPECT_DOUBLE_EQ(json["verdict"]["threshold_shown"].get<double>(), 2.0);
}

// Two families whose references lie within 1 % of the smaller ladder error follow one
// discrete motion: their cost ratio at equal steps is reported; farther apart, nothing.
TEST(SweepSameModel, OnlyFamiliesThatFollowOneMotionArePaired) {
  SweepResult r = constructed_result();
  r.points[3].steps = 2;  // Bullet's rungs at 2 and 4 steps, as mycloth's second and third
  r.points[4].steps = 4;
  SweepDiscrepancy d;
  d.a = 0;
  d.b = 1;
  d.figures.rms_mean = 0.005 * 0.0007;  // 0.5 % of the smaller smallest error (0.7 mm)
  r.discrepancies = {d};
  std::vector<SameModel> same = same_models(r);
  ASSERT_EQ(same.size(), 1u);
  EXPECT_EQ(same[0].mycloth, 0);
  EXPECT_EQ(same[0].bullet, 1);
  EXPECT_EQ(same[0].steps, (std::vector<int>{2, 4}));
  EXPECT_DOUBLE_EQ(same[0].ratio[0], 2.0 / 0.1);
  EXPECT_DOUBLE_EQ(same[0].ratio[1], 4.0 / 0.2);
  const std::string text = same_model_text(r, same[0]);
  EXPECT_NE(text.find("mycloth-implicit_euler follows bullet-deformable's discrete motion"),
            std::string::npos)
      << text;
  r.discrepancies[0].figures.rms_mean = 0.02 * 0.0007;  // 2 %: two models
  EXPECT_TRUE(same_models(r).empty());
}

TEST(SweepErrors, DrapeCoefficientDifferenceAtTheLastFrame) {
  const SceneDef scene = parse_scene(
      R"({"cloth": {"num_width_points": 9, "num_height_points": 9, "orientation": 0},
          "simulation": {"duration": 0.0111}})",
      "drape.json");
  const Model model = build_model(scene);
  ASSERT_EQ(model.frame_count, 1);
  const std::vector<Vec3> flat = model.initial_positions;
  std::vector<Vec3> folded = flat;  // the far half folded straight down: half the shadow
  for (Vec3& x : folded) {
    if (x.x() > 0.5) x = Vec3(0.5, x.y() - (x.x() - 0.5), x.z());
  }
  FrameStore reference;
  reference.push_back(flat);
  reference.push_back(flat);
  ErrorAccumulator same(model, &reference);
  same.add(0, flat);
  same.add(1, flat);
  EXPECT_EQ(same.finish().drape_last, 0.0);
  ErrorAccumulator half(model, &reference);
  half.add(0, flat);
  half.add(1, folded);
  const double expected =
      drape_figures(model, flat).coefficient - drape_figures(model, folded).coefficient;
  EXPECT_GT(expected, 0.3);
  EXPECT_DOUBLE_EQ(half.finish().drape_last, expected);
  EXPECT_STREQ(measure_unit(ErrorMeasure::drape_last), "%");
  EXPECT_TRUE(fold_insensitive(ErrorMeasure::drape_last));
}

TEST(SweepOrder, HalvingErrorsGiveOrderOne) {
  const std::vector<int> steps = {1, 2, 4, 8, 16};
  const std::vector<double> errors = {0.08, 0.04, 0.02, 0.01, 0.005};
  const MeasureOrder o = observed_order(steps, errors, 1);
  EXPECT_NEAR(o.order, 1.0, 1e-9);
  EXPECT_NEAR(o.lowest, 1.0, 1e-9);
  EXPECT_NEAR(o.highest, 1.0, 1e-9);
  EXPECT_EQ(o.rungs, 5);
  EXPECT_TRUE(o.converges) << o.why;
  // Quartering: order 2, too far from 1 but positive and consistent over >= 3 rungs.
  const MeasureOrder two =
      observed_order(steps, std::vector<double>{0.16, 0.04, 0.01, 0.0025, 0.000625}, 1);
  EXPECT_NEAR(two.order, 2.0, 1e-9);
  EXPECT_TRUE(two.converges) << two.why;
  // Flat: order 0, no convergence; a failed rung (NaN) is skipped; one rung gives none.
  EXPECT_FALSE(
      observed_order(steps, std::vector<double>{0.01, 0.011, 0.0095, 0.0102, 0.01}, 1).converges);
  EXPECT_NEAR(observed_order(steps, std::vector<double>{kNaN, 0.04, 0.02, 0.01, 0.005}, 1).order,
              1.0, 1e-9);
  const MeasureOrder one =
      observed_order(steps, std::vector<double>{kNaN, kNaN, kNaN, kNaN, 0.005}, 1);
  EXPECT_TRUE(std::isnan(one.order));
  EXPECT_FALSE(one.converges);
  // Order 2 over only 2 rungs, expected 1: neither part of the rule holds.
  EXPECT_FALSE(
      observed_order(std::vector<int>{1, 2}, std::vector<double>{0.04, 0.01}, 1).converges);
  // The family orders read the points the same way.
  SweepResult r = constructed_result();
  for (int k = 0; k < 3; ++k) r.points[k].errors.centre_height = 0.004 / (1 << k);
  const std::vector<FamilyOrders> orders = family_orders(r);
  EXPECT_NEAR(orders[0].of(ErrorMeasure::centre_height).order, 1.0, 1e-9);
}

TEST(SweepPhases, PhaseColumnsAreNaNForAMissingPhase) {
  RunPhases phases;
  phases.fall = {0, 3};
  phases.impact = {3, 5};
  phases.settling = {5, 10};
  phases.rest = {10, 10};  // still moving at the end: no rest
  const std::vector<double> rms = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  ErrorFigures e;
  e.rms_mean = 1.0;
  set_phase_errors(e, rms, phases);
  EXPECT_EQ(e.rms_fall, 2.0);
  EXPECT_EQ(e.rms_impact, 4.0);
  EXPECT_EQ(e.rms_settling, 9.0);
  EXPECT_TRUE(std::isnan(e.rms_rest));
  ErrorFigures unknown;  // a failed run: every phase unknown
  set_phase_errors(unknown, rms, phases);
  EXPECT_TRUE(std::isnan(unknown.rms_fall));

  // In sweep.csv the columns exist and a missing phase is an empty field.
  SweepResult r = constructed_result();
  r.points[0].errors.rms_fall = 0.003;
  r.points[0].errors.rms_rest = kNaN;
  r.verdict = sweep_verdict(r);
  const std::string csv = sweep_csv(r);
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  for (char c : csv) {
    if (c == ',' || c == '\n') {
      row.push_back(field);
      field.clear();
      if (c == '\n') {
        rows.push_back(row);
        row.clear();
      }
    } else {
      field += c;
    }
  }
  ASSERT_GE(rows.size(), 2u);
  const auto column = [&](const std::string& name) {
    const auto at = std::find(rows[0].begin(), rows[0].end(), name);
    EXPECT_NE(at, rows[0].end()) << name;
    return static_cast<std::size_t>(at - rows[0].begin());
  };
  for (const char* name : {"rms_fall", "rms_impact", "rms_settling", "rms_rest"}) column(name);
  EXPECT_EQ(rows[1][column("rms_fall")], "0.003");
  EXPECT_EQ(rows[1][column("rms_rest")], "");
  EXPECT_TRUE(sweep_json(r)["points"][0]["error"]["rms_rest"].is_null());
}

class SweepBadInput : public ScratchDirTest {
 protected:
  // The small scene with its sweep section replaced.
  std::string scene_with(const std::string& sweep) {
    const fs::path path = dir_ / "scene.json";
    std::ofstream(path) << R"({"cloth": {"num_width_points": 4, "num_height_points": 4},
      "simulation": {"duration": 0.05}, "sweep": )"
                        << sweep << "}";
    return path.string();
  }
  // The one-line message of the BadInput `body` throws.
  template <typename F>
  std::string message(F body) {
    try {
      body();
    } catch (const BadInput& error) {
      const std::string text = error.what();
      EXPECT_EQ(text.find('\n'), std::string::npos) << text;
      return text;
    }
    ADD_FAILURE() << "expected BadInput";
    return "";
  }
  std::string grid_message(const std::string& sweep) {
    return message([&] {
      const SweepScene s = load_sweep_scene(scene_with(sweep));
      make_grid(s.scene, settings_from_section(s));
    });
  }
};

TEST_F(SweepBadInput, SectionAndLadders) {
  EXPECT_NE(
      grid_message(R"({"step": [1]})").find("/sweep/step: unknown key; did you mean \"steps\"?"),
      std::string::npos);
  EXPECT_NE(grid_message(R"({"steps": [0, 1]})").find("/sweep/steps"), std::string::npos);
  EXPECT_NE(grid_message(R"({"steps": "1,2"})").find("/sweep/steps"), std::string::npos);
  EXPECT_NE(grid_message(R"({"repeats": 0})").find("/sweep/repeats"), std::string::npos);
  EXPECT_NE(grid_message(R"({"measure": "max"})").find("rms_mean"), std::string::npos);
  EXPECT_NE(grid_message(R"({"runs": ["mycloth:steps_per_frame=[1,x]"]})").find("steps"),
            std::string::npos);
  EXPECT_NE(grid_message(R"({"runs": ["mycloth:damping_model=per_step"]})").find("per_second"),
            std::string::npos);
  EXPECT_NE(grid_message(R"({"runs": ["mycloth:dt=0.001"]})").find("not dt"), std::string::npos);
  EXPECT_NE(grid_message(R"({"runs": ["mycloth", "mycloth"]})").find("twice"), std::string::npos);
  EXPECT_NE(grid_message(R"({"runs": ["mycloht"]})").find("mycloth"), std::string::npos);
  EXPECT_NE(grid_message(R"({"runs": ["mycloth:integrater=xpbd"]})").find("integrator"),
            std::string::npos);
  EXPECT_NE(grid_message(R"([1])").find("/sweep: expected an object"), std::string::npos);
  // A threshold's unit must be its measure's.
  EXPECT_NE(grid_message(R"({"measure": "drape_last", "error_mm": 2})")
                .find("/sweep/error_mm: the measure drape_last is in percentage points"),
            std::string::npos);
  EXPECT_NE(grid_message(R"({"error_percent": 2})").find("/sweep/error_percent"),
            std::string::npos);
  EXPECT_NE(grid_message(R"({"error_mm": 1, "error_percent": 2})").find("not both"),
            std::string::npos);
  EXPECT_NE(grid_message(R"({"matched": 1})").find("/sweep/matched: expected true or false"),
            std::string::npos);
  EXPECT_NE(grid_message(R"({"matched": true, "runs": ["mycloth"]})")
                .find("--matched: expected a bullet-deformable family"),
            std::string::npos);
}

TEST_F(SweepBadInput, SceneErrorsStillNamedByTheLoader) {
  const fs::path path = dir_ / "bad.json";
  std::ofstream(path) << R"({"cloth": {"ks": 0}, "sweep": {}})";
  EXPECT_NE(message([&] { load_sweep_scene(path.string()); }).find("/cloth/ks"), std::string::npos);
  std::ofstream(dir_ / "broken.json") << "{";
  EXPECT_NE(message([&] { load_sweep_scene((dir_ / "broken.json").string()); }).find("line"),
            std::string::npos);
  EXPECT_NE(
      message([&] { load_sweep_scene((dir_ / "missing.json").string()); }).find("cannot open"),
      std::string::npos);
}

TEST_F(SweepBadInput, CollectedRunDirectories) {
  const SweepScene s = load_sweep_scene(scene_with(R"({"runs": ["mycloth:steps_per_frame=[1]"]})"));
  const SweepGrid grid = make_grid(s.scene, settings_from_section(s));
  // Nothing there.
  fs::create_directories(dir_ / "empty");
  EXPECT_NE(message([&] { collect_sweep(s.scene, grid, {dir_ / "empty"}); }).find("expected run"),
            std::string::npos);
  // A summary that is not JSON.
  fs::create_directories(dir_ / "runs" / "x");
  std::ofstream(dir_ / "runs" / "x" / "summary.json") << "not json";
  EXPECT_NE(message([&] { collect_sweep(s.scene, grid, {dir_ / "runs"}); }).find("summary.json"),
            std::string::npos);
  // A well-formed summary of a run the plan does not have, and the plan's runs missing.
  std::ofstream(dir_ / "runs" / "x" / "summary.json") << R"({"label": "other"})";
  EXPECT_NE(
      message([&] { collect_sweep(s.scene, grid, {dir_ / "runs"}); }).find("no run directory"),
      std::string::npos);
  // The right label with a mis-typed field.
  fs::create_directories(dir_ / "runs" / "y");
  for (const SweepRun& run : grid.runs) {
    fs::create_directories(dir_ / "runs" / run.spec.label);
    std::ofstream(dir_ / "runs" / run.spec.label / "summary.json")
        << R"({"label": ")" << run.spec.label << R"(", "spec": ")" << to_text(run.spec)
        << R"(", "status": 3})";
  }
  EXPECT_NE(message([&] { collect_sweep(s.scene, grid, {dir_ / "runs"}); }).find("summary.json"),
            std::string::npos);
}

}  // namespace
