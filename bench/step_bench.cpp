// Cost of one full step of the CS184 sphere scene at several grid sizes, for every
// solver in the same run: mycloth with and without self-collision, Bullet's classic and
// deformable paths. Each case simulates to 0.3 s (the cloth about to meet the sphere),
// then times a fixed number of steps, so every run times the same stretch of the
// simulation (the cost per step changes as the cloth meets the sphere and settles).
//
//   build/bench/clothcmp_bench            all cases, then a ratio table
//   build/bench/clothcmp_bench --benchmark_filter=mycloth
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "compare/solvers.h"
#include "core/model.h"
#include "core/scene.h"

namespace {

using clothcmp::Model;
using clothcmp::SceneDef;

struct Case {
  std::string solver;  // registry name
  bool self_collision;
  std::string label() const {
    return solver == "mycloth" ? (self_collision ? "mycloth+self" : "mycloth") : solver;
  }
};

SceneDef sphere_scene(int points, bool self_collision) {
  SceneDef scene = clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/sphere.json");
  scene.cloth.num_width_points = points;
  scene.cloth.num_height_points = points;
  scene.mycloth.self_collision = self_collision;
  return scene;
}

// Fixture data outlives the solver that refers to its Model.
struct Setup {
  SceneDef scene;
  Model model;
  std::unique_ptr<clothcmp::Solver> solver;
};

void step_benchmark(benchmark::State& state, Case c, int points) {
  Setup setup;
  setup.scene = sphere_scene(points, c.self_collision);
  setup.model = clothcmp::build_model(setup.scene);
  try {
    setup.solver = clothcmp::make_solver(c.solver, setup.model, setup.scene);
  } catch (const std::exception& error) {
    state.SkipWithError(error.what());
    return;
  }
  const int warm_up_steps = static_cast<int>(0.3 / setup.solver->dt() + 0.5);
  for (int i = 0; i < warm_up_steps; ++i) setup.solver->step();
  for (auto _ : state) {
    setup.solver->step();
    benchmark::ClobberMemory();
  }
  if (setup.solver->failure().failed) state.SkipWithError(setup.solver->failure().reason.c_str());
  state.counters["springs"] = static_cast<double>(setup.model.springs.size());
}

// Collects every case's time per step so the ratio table uses figures of this run.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      // With --benchmark_repetitions, take the median; otherwise the single run.
      if (run.error_occurred) continue;
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name != "median") continue;
      const std::string& name = run.run_name.function_name;
      seconds_per_step_[name] =
          run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
      springs_[name] = run.counters.at("springs");
    }
  }
  double seconds(const std::string& name) const {
    const auto it = seconds_per_step_.find(name);
    return it == seconds_per_step_.end() ? 0.0 : it->second;
  }
  double springs(const std::string& name) const {
    const auto it = springs_.find(name);
    return it == springs_.end() ? 0.0 : it->second;
  }

 private:
  std::map<std::string, double> seconds_per_step_;
  std::map<std::string, double> springs_;
};

const std::vector<int> kSizes = {32, 50, 64, 128, 256};
const std::vector<Case> kCases = {
    {"mycloth", false}, {"mycloth", true}, {"bullet-classic", false}, {"bullet-deformable", false}};

std::string case_name(const Case& c, int points) {
  return c.label() + "/" + std::to_string(points);
}

}  // namespace

int main(int argc, char** argv) {
  for (const Case& c : kCases) {
    for (int points : kSizes) {
      auto* b = benchmark::RegisterBenchmark(case_name(c, points).c_str(), step_benchmark, c, points);
      // 0.2 s of simulated time at CS184's step (540 steps), 0.05 s on the large grids.
      b->Unit(benchmark::kMicrosecond)->UseRealTime()->Iterations(points >= 128 ? 135 : 540);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  std::printf("\nPer step, measured in this run: us per step and ns per spring, then each other\n"
              "case's time per step divided by mycloth's (no self-collision):\n");
  std::printf("%-8s %10s %10s %14s %16s %19s\n", "grid", "mycloth us", "ns/spring", "mycloth+self",
              "bullet-classic", "bullet-deformable");
  for (int points : kSizes) {
    const std::string base_name = case_name(kCases[0], points);
    const double base = reporter.seconds(base_name);
    if (base <= 0.0) continue;
    const std::string grid = std::to_string(points) + "x" + std::to_string(points);
    std::printf("%-8s %10.1f %10.2f", grid.c_str(), base * 1e6,
                base * 1e9 / reporter.springs(base_name));
    const int widths[] = {14, 16, 19};
    for (std::size_t i = 1; i < kCases.size(); ++i) {
      const double t = reporter.seconds(case_name(kCases[i], points));
      if (t > 0.0) {
        std::printf(" %*.2fx", widths[i - 1] - 1, t / base);
      } else {
        std::printf(" %*s", widths[i - 1], "-");
      }
    }
    std::printf("\n");
  }
  return 0;
}
