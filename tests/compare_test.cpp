// clothcmp compare: a solver against itself gives zero differences on a real scene; a
// solver step that does not divide the frame interval is refused; saved runs compare
// like fresh ones.
#include "compare/comparison/compare.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "compare/run/run.h"
#include "compare/run/solvers.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace {

namespace fs = std::filesystem;
using namespace clothcmp;

// A short version of the canonical sphere drape: 20x20, 0.3 s.
SceneDef short_sphere_scene() {
  SceneDef scene = load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/drape_sphere.json");
  scene.cloth.num_width_points = 20;
  scene.cloth.num_height_points = 20;
  scene.simulation.duration = 0.3;
  return scene;
}

// The same solver twice, the second labelled "copy" (labels name runs, so must differ).
std::vector<PreparedRun> mycloth_twice(const SceneDef& scene) {
  return prepare_runs(
      {parse_run_spec("mycloth", "test"), parse_run_spec("mycloth:label=copy", "test")}, scene);
}

TEST(Compare, SolverAgainstItselfIsZeroEverywhere) {
  const SceneDef scene = short_sphere_scene();
  const std::vector<PreparedRun> prepared = mycloth_twice(scene);
  const Model& model = *prepared.front().model;
  const std::vector<SampledRun> runs = run_solvers(prepared, 2, false);
  ASSERT_EQ(runs.size(), 2u);
  const PairSeries pair = compare_runs(model, runs, 2).at(0);
  ASSERT_EQ(pair.metrics.size(), static_cast<std::size_t>(model.frame_count + 1));
  for (const PairMetrics& m : pair.metrics) {
    EXPECT_EQ(m.vertex.rms, 0.0);
    EXPECT_EQ(m.vertex.max, 0.0);
    EXPECT_EQ(m.surface.chamfer, 0.0);
    EXPECT_EQ(m.surface.hausdorff, 0.0);
    EXPECT_EQ(m.centre_offset, 0.0);
    EXPECT_EQ(m.a.energies.total(), m.b.energies.total());
  }
  // The cloth did move, so zero is not just an empty comparison.
  EXPECT_GT((runs[0].positions.back()[0] - runs[0].positions.front()[0]).norm(), 0.1);
}

TEST(Compare, MetricsDoNotDependOnTheThreadCount) {
  const SceneDef scene = short_sphere_scene();
  const std::vector<PreparedRun> prepared = mycloth_twice(scene);
  const Model& model = *prepared.front().model;
  std::vector<SampledRun> runs = run_solvers(prepared, 1, false);
  // Make the second run differ, vertex by vertex and frame by frame.
  FrameStore moved;
  for (std::size_t k = 0; k < runs[1].positions.size(); ++k) {
    std::vector<Vec3> x(runs[1].positions[k].begin(), runs[1].positions[k].end());
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i].y() += 1e-3 * std::sin(0.1 * static_cast<double>(i + 7 * k));
    }
    moved.push_back(x);
  }
  runs[1].positions = moved;
  runs.push_back(runs[1]);
  const std::string one = metrics_csv(compare_runs(model, runs, 1));
  const std::string three = metrics_csv(compare_runs(model, runs, 3));
  EXPECT_EQ(one, three);
  EXPECT_NE(one.find(",mycloth,copy,"), std::string::npos);
}

// A solver with a 1 ms step, which does not divide the 1/90 s frame interval.
class OddStepSolver final : public Solver {
 public:
  explicit OddStepSolver(const Model& model) : x_(model.initial_positions) {}
  std::string name() const override { return "odd-step"; }
  nlohmann::json settings() const override { return nlohmann::json::object(); }
  double dt() const override { return 1.0 / 1000.0; }
  void step() override { time_ += dt(); }
  double time() const override { return time_; }
  std::span<const Vec3> positions() const override { return x_; }
  void velocities(std::span<Vec3> out) const override {
    for (Vec3& v : out) v.setZero();
  }
  const Failure& failure() const override { return failure_; }

 private:
  std::vector<Vec3> x_;
  double time_ = 0.0;
  Failure failure_;
};

TEST(Compare, StepThatDoesNotDivideTheFrameIntervalIsRefused) {
  const SceneDef scene = short_sphere_scene();
  const Model model = build_model(scene);
  OddStepSolver solver(model);
  try {
    steps_per_output_frame(scene, model, solver);
    FAIL() << "a 1 ms step does not divide 1/90 s and must be refused";
  } catch (const SceneError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("drape_sphere.json"), std::string::npos) << message;
    EXPECT_NE(message.find("odd-step"), std::string::npos) << message;
    EXPECT_NE(message.find("divides the frame interval"), std::string::npos) << message;
  }
  EXPECT_THROW(simulate(scene, model, solver, {}), SceneError);
}

using test_files::read_text;

int run_cli(const std::string& arguments) {
  const std::string command = std::string(CLOTHCMP_BINARY) + " " + arguments + " >/dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class CompareCli : public ScratchDirTest {};

TEST_F(CompareCli, SavedRunsOfTheSameSolverCompareToZeroAndWriteEveryOutput) {
  const fs::path& dir = dir_;
  const fs::path scene = dir / "scene.json";
  std::ofstream(scene) << R"({"cloth": {"num_width_points": 12, "num_height_points": 12},
    "sphere": {"origin": [0.5, 0.2, 0.5], "radius": 0.2, "friction": 0.3},
    "simulation": {"duration": 0.2}, "mycloth": {"self_collision": false}})";
  ASSERT_EQ(run_cli("run " + scene.string() + " -q -o " + (dir / "a").string()), 0);
  ASSERT_EQ(run_cli("run " + scene.string() + " -q --solver mycloth:label=copy -o " +
                    (dir / "b").string()),
            0);
  ASSERT_EQ(run_cli("compare " + scene.string() + " -q --runs " + (dir / "a").string() + "," +
                    (dir / "b").string() + " -o " + (dir / "cmp").string()),
            0);
  for (const char* file : {"metrics.csv", "summary.json", "report.html", "side_by_side_0000.png",
                           "side_by_side_0009.png", "side_by_side_0018.png"}) {
    EXPECT_TRUE(fs::exists(dir / "cmp" / file)) << file;
  }
  const nlohmann::json summary = nlohmann::json::parse(read_text(dir / "cmp" / "summary.json"));
  const nlohmann::json& figures = summary["pairs"][0]["figures"];
  for (const char* name : {"rms", "max", "chamfer", "hausdorff", "centre_offset", "total_diff"}) {
    EXPECT_EQ(figures[name]["max"].get<double>(), 0.0) << name;
  }
  // A fresh comparison of the same solver twice gives the same metrics file, bit for bit.
  ASSERT_EQ(run_cli("compare " + scene.string() +
                    " -q --no-pictures --solvers mycloth,mycloth:label=copy -o " +
                    (dir / "fresh").string()),
            0);
  EXPECT_EQ(read_text(dir / "fresh" / "metrics.csv"), read_text(dir / "cmp" / "metrics.csv"));
}

TEST_F(CompareCli, UnknownSolverIsBadInputAndWritesNothing) {
  const fs::path out = dir_ / "out";
  EXPECT_EQ(run_cli("compare " + std::string(CLOTHCMP_SOURCE_DIR) +
                    "/scenes/drape_sphere.json -q --solvers mycloth,nosuch -o " + out.string()),
            2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
