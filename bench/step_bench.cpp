// Cost of one step of the CS184 sphere scene (scenes/cs184/sphere.json), for every solver
// in the same run, built through the solver registry at its default settings. Each case
// simulates to the start of its window, then times a fixed number of steps, so every run
// times the same stretch of the simulation:
//   fall: from 0.3 s, the cloth about to meet the sphere; the deformation cap is idle.
//   cap:  from 2.5 s, the cloth draped; the cap shortens about 250 springs a step.
//   whole: the whole 3 s drape (8100 steps) at 50x50, run 5 times; the figure is the mean
//          over steps of each step's fastest time, which keeps this shared machine's other
//          programs out of it.
// Self-collision is off except in the "+self" cases (Bullet has none). The tables after
// the Google Benchmark lines give every figure as a ratio to mycloth verlet's, or per
// vertex, from this same run, and the share that verlet reaches of its arithmetic limit.
//
//   build/clothcmp_bench                     all cases (about 1-2 minutes), then the tables
//   build/clothcmp_bench --large             also Bullet at 256x256 (minutes more)
//   build/clothcmp_bench --benchmark_filter=verlet
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench/throughput.h"
#include "compare/run/solvers.h"
#include "compare/verdict/matched.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"

namespace {

using clothcmp::Model;
using clothcmp::SceneDef;

constexpr double kFallFrom = 0.3;  // s
constexpr double kCapFrom = 2.5;   // s
constexpr int kWholeRuns = 5;

// compare --matched's run, as a spec without its label.
std::string matched_spec() {
  clothcmp::RunSpec spec = clothcmp::matched_specs(0).front();
  spec.label.clear();
  return clothcmp::to_text(spec);
}

// One solver as a run spec (command-line form), with its label in the tables.
struct Solver {
  std::string label;
  std::string spec;
  bool mycloth_explicit;  // cheap enough to repeat
};

const std::vector<Solver> kSolvers = {
    {"verlet", "mycloth:integrator=verlet:self_collision=false", true},
    {"verlet+self", "mycloth:integrator=verlet:self_collision=true", true},
    {"symplectic_euler", "mycloth:integrator=symplectic_euler:self_collision=false", true},
    {"implicit_euler", "mycloth:integrator=implicit_euler:self_collision=false", false},
    {"xpbd", "mycloth:integrator=xpbd:self_collision=false", false},
    {"bullet-classic", "bullet-classic", false},
    {"bullet-deformable", "bullet-deformable", false},
    // Bullet's deformable model in mycloth (what compare --matched runs): it follows
    // bullet-deformable's trajectory to rounding, so the two costs compare equal work.
    {"matched", matched_spec(), true},
};
const Solver& solver_named(const std::string& label) {
  return *std::find_if(kSolvers.begin(), kSolvers.end(),
                       [&](const Solver& s) { return s.label == label; });
}

const std::vector<int> kSizes = {32, 50, 64, 128, 256};
const std::vector<std::string> kSweep = {"verlet", "verlet+self", "bullet-classic",
                                         "bullet-deformable"};

SceneDef sphere_scene(int points) {
  SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/sphere.json");
  scene.cloth.num_width_points = points;
  scene.cloth.num_height_points = points;
  return scene;
}

// A solver and the run that owns its model.
struct Fixture {
  clothcmp::PreparedRun run;
  std::unique_ptr<clothcmp::Solver> solver;
};

// Builds the solver; the reason when it cannot be built.
std::optional<std::string> build(const Solver& s, int points, Fixture& f) {
  try {
    f.run = clothcmp::prepare_run(clothcmp::parse_run_spec(s.spec, "bench"), sphere_scene(points));
    f.solver = clothcmp::make_solver(f.run);
  } catch (const std::exception& error) {
    return std::string(error.what());
  }
  return std::nullopt;
}

double cap_corrections(const clothcmp::Solver& solver) {
  const nlohmann::json c = solver.counters();
  return c.contains("cap_corrections") ? c["cap_corrections"].get<double>() : 0.0;
}

// Steps until `time`; the failure's reason when the solver stops.
std::optional<std::string> advance(clothcmp::Solver& solver, double time) {
  const int steps = static_cast<int>(std::lround(time / solver.dt()));
  for (int i = 0; i < steps && !solver.failure().failed; ++i) solver.step();
  if (solver.failure().failed) return solver.failure().reason;
  return std::nullopt;
}

void window_benchmark(benchmark::State& state, const Solver& s, int points, double from) {
  Fixture f;
  std::optional<std::string> error = build(s, points, f);
  if (!error) error = advance(*f.solver, from);
  if (error) {
    state.SkipWithError(error->c_str());
    return;
  }
  const double corrections = cap_corrections(*f.solver);
  for (auto _ : state) {
    f.solver->step();
    benchmark::ClobberMemory();
  }
  if (f.solver->failure().failed) {
    state.SkipWithError(f.solver->failure().reason.c_str());
    return;
  }
  state.counters["dt_us"] = f.solver->dt() * 1e6;
  state.counters["vertices"] = f.run.model->vertex_count();
  state.counters["cap_corrections"] =
      (cap_corrections(*f.solver) - corrections) / static_cast<double>(state.iterations());
}

// The whole drape kWholeRuns times; the time reported is the sum over steps of each
// step's fastest time (see the file comment).
void whole_benchmark(benchmark::State& state, const Solver& s, int points) {
  for (auto _ : state) {
    std::vector<double> fastest;
    double corrections = 0.0, dt = 0.0;
    for (int r = 0; r < kWholeRuns; ++r) {
      Fixture f;
      if (const std::optional<std::string> error = build(s, points, f)) {
        state.SkipWithError(error->c_str());
        return;
      }
      const int steps =
          static_cast<int>(std::lround(f.run.scene.simulation.duration / f.solver->dt()));
      fastest.resize(steps, 1e300);
      for (int i = 0; i < steps; ++i) {
        const auto start = std::chrono::steady_clock::now();
        f.solver->step();
        const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
        fastest[i] = std::min(fastest[i], took.count());
      }
      if (f.solver->failure().failed) {
        state.SkipWithError(f.solver->failure().reason.c_str());
        return;
      }
      corrections = cap_corrections(*f.solver) / steps;
      dt = f.solver->dt();
    }
    double total = 0.0;
    for (const double t : fastest) total += t;
    state.SetIterationTime(total);
    state.counters["us_per_step"] = total / static_cast<double>(fastest.size()) * 1e6;
    state.counters["dt_us"] = dt * 1e6;
    state.counters["cap_corrections"] = corrections;
  }
}

std::string case_name(const std::string& window, const std::string& label, int points) {
  return window + "/" + label + "/" + std::to_string(points);
}

// What the tables need of each case, collected as Google Benchmark reports it.
struct Result {
  double seconds_per_step = 0.0;
  double dt = 0.0;
  double vertices = 0.0;
  double corrections = 0.0;
  std::string error;
};

class TableReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      const std::string name = run.run_name.function_name;
      if (run.error_occurred) {
        results_[name].error = run.error_message;
        continue;
      }
      // With repetitions, the median; otherwise the single run.
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name != "median") continue;
      if (run.run_type == Run::RT_Iteration && run.repetitions > 1) continue;
      Result& r = results_[name];
      const auto counter = [&](const char* key) {
        const auto it = run.counters.find(key);
        return it == run.counters.end() ? 0.0 : static_cast<double>(it->second);
      };
      r.seconds_per_step =
          counter("us_per_step") > 0.0
              ? counter("us_per_step") * 1e-6
              : run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
      r.dt = counter("dt_us") * 1e-6;
      r.vertices = counter("vertices");
      r.corrections = counter("cap_corrections");
    }
  }
  const Result* find(const std::string& name) const {
    const auto it = results_.find(name);
    return it == results_.end() || it->second.seconds_per_step <= 0.0 ? nullptr : &it->second;
  }
  std::string error(const std::string& name) const {
    const auto it = results_.find(name);
    return it == results_.end() ? "not run" : it->second.error;
  }

 private:
  std::map<std::string, Result> results_;
};

// Operations of one mycloth verlet step without self-collision, counted from the
// algorithm (not from the vectorised code, which also computes padding lanes):
//   forces, per force-carrying spring: 1 sqrt, 1 division, 12 additions (3 for d, 2 for
//     |d|^2, 1 for |d| - L, 6 for adding +-g into both ends' totals), 7 multiplications
//     (3 for |d|^2, 1 by k, 3 for c d); per vertex 3 multiplications (m g).
//   integration, per vertex and axis: 1 division (F / m), 3 additions, 2 multiplications.
//   sphere collision test, per vertex and sphere: 6 additions (offset, its squared norm,
//     the comparison), 3 multiplications; contacts are not counted (a lower bound).
//   deformation cap, per spring of every kind: 6 additions (d, |d|^2, the comparison), 3
//     multiplications; per correction 1 sqrt, 3 divisions (d / |d|), 7 additions, 6
//     multiplications.
// The limit on this machine divides each count by its measured throughput: the divider
// (square roots and divisions share it) and the adders and the multipliers are separate
// units, so the step cannot be faster than the busiest one ("overlapped"), and would take
// the sum if they never worked at the same time ("one at a time").
struct OpCount {
  double sqrt = 0.0, div = 0.0, add = 0.0, mul = 0.0;
};

OpCount verlet_step_ops(const Model& model, double corrections) {
  double force_springs = 0.0;
  for (const clothcmp::Spring& s : model.springs) force_springs += model.stiffness(s) != 0.0;
  const double springs = static_cast<double>(model.springs.size());
  const double n = model.vertex_count();
  const double spheres = static_cast<double>(model.spheres.size());
  OpCount ops;
  ops.sqrt = force_springs + corrections;
  ops.div = force_springs + 3 * n + 3 * corrections;
  ops.add = 12 * force_springs + 9 * n + 6 * n * spheres + 6 * springs + 7 * corrections;
  ops.mul = 7 * force_springs + 3 * n + 6 * n + 3 * n * spheres + 3 * springs + 6 * corrections;
  return ops;
}

struct Limit {
  double divider = 0.0, adders = 0.0, multipliers = 0.0;  // s
  double overlapped() const { return std::max({divider, adders, multipliers}); }
  double one_at_a_time() const { return divider + adders + multipliers; }
};

Limit limit_of(const OpCount& ops, const clothcmp_bench::Throughput& t) {
  return {(ops.sqrt / t.sqrt + ops.div / t.div) * 1e-9, ops.add / t.add * 1e-9,
          ops.mul / t.mul * 1e-9};
}

// The grid sweep: verlet per grid size, the other cases as multiples of it.
void print_grid_table(const TableReporter& r) {
  std::printf(
      "\nGrid sweep, window from %.1f s. verlet: us per step and ns per vertex; each "
      "other case:\nits time per step as a multiple of verlet's, and its ns per vertex.\n",
      kFallFrom);
  std::printf("%-8s %10s %10s", "grid", "verlet us", "ns/vertex");
  for (std::size_t i = 1; i < kSweep.size(); ++i) std::printf(" %26s", kSweep[i].c_str());
  std::printf("\n");
  for (const int points : kSizes) {
    const Result* base = r.find(case_name("fall", "verlet", points));
    if (base == nullptr) continue;
    const std::string grid = std::to_string(points) + "x" + std::to_string(points);
    std::printf("%-8s %10.1f %10.2f", grid.c_str(), base->seconds_per_step * 1e6,
                base->seconds_per_step * 1e9 / base->vertices);
    for (std::size_t i = 1; i < kSweep.size(); ++i) {
      const Result* other = r.find(case_name("fall", kSweep[i], points));
      if (other == nullptr) {
        std::printf(" %26s", "-");
      } else {
        std::printf(" %13.2fx %9.1f ns", other->seconds_per_step / base->seconds_per_step,
                    other->seconds_per_step * 1e9 / other->vertices);
      }
    }
    std::printf("\n");
  }
}

// Every solver at 50x50 in both windows.
void print_solver_table(const TableReporter& r) {
  std::printf(
      "\n50x50, every solver at its default settings. Per step, then per simulated "
      "second as a\nmultiple of verlet's (the solvers' steps differ), in both "
      "windows; cap: springs shortened per step.\n");
  std::printf("%-18s %8s %12s %12s %10s %10s %8s\n", "solver", "dt us", "fall us/step",
              "cap us/step", "fall x", "cap x", "cap/step");
  const Result* fall_base = r.find(case_name("fall", "verlet", 50));
  const Result* cap_base = r.find(case_name("cap", "verlet", 50));
  for (const Solver& s : kSolvers) {
    const Result* fall = r.find(case_name("fall", s.label, 50));
    const Result* cap = r.find(case_name("cap", s.label, 50));
    if (fall == nullptr && cap == nullptr) {
      std::string why = r.error(case_name("fall", s.label, 50));
      if (why.size() > 60) why = why.substr(0, 57) + "...";
      std::printf("%-18s skipped: %s\n", s.label.c_str(), why.c_str());
      continue;
    }
    const Result* any = fall != nullptr ? fall : cap;
    std::printf("%-18s %8.1f", s.label.c_str(), any->dt * 1e6);
    for (const Result* w : {fall, cap}) {
      if (w == nullptr) {
        std::printf(" %12s", "-");
      } else {
        std::printf(" %12.1f", w->seconds_per_step * 1e6);
      }
    }
    const auto per_second = [](const Result* w) { return w->seconds_per_step / w->dt; };
    for (const auto& [w, base] : {std::pair{fall, fall_base}, std::pair{cap, cap_base}}) {
      if (w == nullptr || base == nullptr) {
        std::printf(" %10s", "-");
      } else {
        std::printf(" %9.2fx", per_second(w) / per_second(base));
      }
    }
    std::printf(" %8.0f\n", cap != nullptr ? cap->corrections : 0.0);
  }
}

// bullet-deformable against the matched model, the same trajectory.
void print_matched_line(const TableReporter& r) {
  const Result* bullet_fall = r.find(case_name("fall", "bullet-deformable", 50));
  const Result* bullet_cap = r.find(case_name("cap", "bullet-deformable", 50));
  const Result* matched_fall = r.find(case_name("fall", "matched", 50));
  const Result* matched_cap = r.find(case_name("cap", "matched", 50));
  if (bullet_fall && bullet_cap && matched_fall && matched_cap) {
    std::printf(
        "\nThe same model and step, the same trajectory (compare --matched): bullet-deformable "
        "costs %.1fx matched in the fall window, %.1fx in the cap window.\n",
        bullet_fall->seconds_per_step / matched_fall->seconds_per_step,
        bullet_cap->seconds_per_step / matched_cap->seconds_per_step);
  }
}

// The whole drape.
void print_whole_table(const TableReporter& r) {
  std::printf(
      "\nWhole %.0f s drape at 50x50, mean over steps of each step's fastest time in "
      "%d runs:\n",
      3.0, kWholeRuns);
  const Result* whole_base = r.find(case_name("whole", "verlet", 50));
  for (const char* label : {"verlet", "verlet+self", "symplectic_euler"}) {
    const Result* w = r.find(case_name("whole", label, 50));
    if (w == nullptr) continue;
    std::printf("  %-18s %8.1f us/step", label, w->seconds_per_step * 1e6);
    if (whole_base != nullptr)
      std::printf("  %5.2fx verlet", w->seconds_per_step / whole_base->seconds_per_step);
    std::printf("  (%.0f cap corrections per step)\n", w->corrections);
  }
}

// The arithmetic limit of a verlet step against its measured time.
void print_limit_table(const TableReporter& r, const clothcmp_bench::Throughput& throughput) {
  std::printf(
      "\nArithmetic limit of a verlet step at 50x50 (operation count in "
      "bench/step_bench.cpp), from\nthis machine's measured throughput per ns: "
      "sqrt %.2f, division %.2f, addition %.1f, multiplication %.1f.\n",
      throughput.sqrt, throughput.div, throughput.add, throughput.mul);
  std::printf("%-6s %8s %8s %8s %8s %9s %9s %9s %11s %11s %9s %9s\n", "window", "sqrt", "div",
              "add", "mul", "divider", "adders", "mults", "overlapped", "one/time", "measured",
              "achieved");
  Fixture f;
  if (build(solver_named("verlet"), 50, f)) return;
  for (const char* window : {"fall", "cap", "whole"}) {
    const Result* w = r.find(case_name(window, "verlet", 50));
    if (w == nullptr) continue;
    const OpCount ops = verlet_step_ops(*f.run.model, w->corrections);
    const Limit limit = limit_of(ops, throughput);
    std::printf(
        "%-6s %8.0f %8.0f %8.0f %8.0f %7.2fus %7.2fus %7.2fus %9.2fus %9.2fus %7.2fus %8.0f%%\n",
        window, ops.sqrt, ops.div, ops.add, ops.mul, limit.divider * 1e6, limit.adders * 1e6,
        limit.multipliers * 1e6, limit.overlapped() * 1e6, limit.one_at_a_time() * 1e6,
        w->seconds_per_step * 1e6, 100.0 * limit.overlapped() / w->seconds_per_step);
  }
  std::printf("achieved = overlapped limit / measured time.\n");
}

void print_tables(const TableReporter& r, const clothcmp_bench::Throughput& throughput) {
  print_grid_table(r);
  print_solver_table(r);
  print_matched_line(r);
  print_whole_table(r);
  print_limit_table(r, throughput);
}

}  // namespace

int main(int argc, char** argv) {
  bool large = false;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--large") == 0) {
      large = true;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;

  // Steps per window: 0.2 s of simulated time at CS184's step, 0.05 s on the large grids.
  const auto window_steps = [](int points) { return points >= 128 ? 135 : 540; };
  for (const int points : kSizes) {
    for (const std::string& label : kSweep) {
      const Solver& s = solver_named(label);
      if (!s.mycloth_explicit && points >= 256 && !large) continue;
      auto* b = benchmark::RegisterBenchmark(case_name("fall", label, points).c_str(),
                                             window_benchmark, s, points, kFallFrom);
      b->Unit(benchmark::kMicrosecond)->UseRealTime()->Iterations(window_steps(points));
      if (s.mycloth_explicit && points == 50) b->Repetitions(5)->ReportAggregatesOnly(true);
    }
  }
  for (const Solver& s : kSolvers) {
    for (const double from : {kFallFrom, kCapFrom}) {
      if (from == kFallFrom && std::find(kSweep.begin(), kSweep.end(), s.label) != kSweep.end()) {
        continue;  // in the sweep already
      }
      auto* b = benchmark::RegisterBenchmark(
          case_name(from == kFallFrom ? "fall" : "cap", s.label, 50).c_str(), window_benchmark, s,
          50, from);
      b->Unit(benchmark::kMicrosecond)->UseRealTime()->Iterations(window_steps(50));
      if (s.mycloth_explicit) b->Repetitions(5)->ReportAggregatesOnly(true);
    }
  }
  for (const char* label : {"verlet", "verlet+self", "symplectic_euler"}) {
    auto* b = benchmark::RegisterBenchmark(case_name("whole", label, 50).c_str(), whole_benchmark,
                                           solver_named(label), 50);
    b->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1);
  }

  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const clothcmp_bench::Throughput throughput = clothcmp_bench::measure_throughput();
  TableReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  print_tables(reporter, throughput);
  return 0;
}
