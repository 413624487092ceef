#include "compare/sweep/execute.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <utility>

#include "compare/comparison/compare.h"
#include "compare/run/parallel.h"
#include "compare/run/progress.h"
#include "compare/run/run.h"
#include "core/run_files.h"
#include "core/text.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;

// Why a run stopped, as the tables show it.
std::string failure_text(const std::string& rule, double time, int vertex,
                         const std::string& reason) {
  return format_text("stopped by rule %s at t = %.6f s: vertex %d: %s", rule.c_str(), time, vertex,
                     reason.c_str());
}

bool is_reference(const SweepGrid& grid, std::size_t r) {
  return grid.runs[r].steps == grid.families[grid.runs[r].family].reference_steps;
}

// The frames of run r's family's reference.
const FrameStore* reference_frames(const SweepGrid& grid, const std::vector<RunOutcome>& outcomes,
                                   std::size_t r) {
  const SweepRun& run = grid.runs[r];
  return &outcomes[grid.find(run.family, grid.families[run.family].reference_steps)].frames;
}

// What an outcome takes from its run's frames, simulated or read back: the times and
// kinetic energies, and the errors against the reference when there is one.
void add_samples(const std::vector<FrameSample>& samples, const ErrorAccumulator& acc,
                 bool against_reference, RunOutcome& outcome) {
  for (const FrameSample& s : samples) {
    outcome.times.push_back(s.time);
    outcome.kinetic.push_back(s.energies.kinetic);
  }
  outcome.errors = against_reference ? acc.finish() : ErrorFigures{};
  if (against_reference) outcome.rms_series = acc.rms_series();
}

// One run in process. `keep`: keep every frame's positions; `reference`: accumulate errors
// against it (null for references).
RunOutcome simulate_outcome(const PreparedRun& run, bool keep, const FrameStore* reference,
                            std::atomic<std::int64_t>& frames_done) {
  RunOutcome outcome;
  const std::unique_ptr<Solver> solver = make_solver(run);
  ErrorAccumulator acc(*run.model, reference);
  SimulateOptions options;
  options.label = run.label();
  options.observer = [&](std::int64_t frame, double, std::span<const Vec3> x,
                         std::span<const Vec3>) {
    acc.add(frame, x);
    if (keep) outcome.frames.push_back(x);
    frames_done.fetch_add(1, std::memory_order_relaxed);
  };
  const RunRecord record = simulate(run.scene, *run.model, *solver, options);
  outcome.failed = record.failure.failed;
  if (outcome.failed) {
    outcome.failure = failure_text(record.failure.rule, record.failure.time, record.failure.vertex,
                                   record.failure.reason);
  }
  outcome.wall_seconds.push_back(record.wall_seconds);
  outcome.steps = record.steps;
  outcome.simulated_seconds = record.samples.empty() ? 0.0 : record.samples.back().time;
  add_samples(record.samples, acc, reference != nullptr, outcome);
  return outcome;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The run directories under `dirs` by label: each DIR a run directory (with summary.json)
// or a directory of them.
std::map<std::string, fs::path> find_run_directories(const std::vector<fs::path>& dirs) {
  std::map<std::string, fs::path> found;
  const auto add = [&](const fs::path& dir) {
    const fs::path summary_path = dir / "summary.json";
    const nlohmann::json summary = nlohmann::json::parse(read_text(summary_path), nullptr, false);
    if (summary.is_discarded() || !summary.is_object() || !summary.contains("label") ||
        !summary["label"].is_string()) {
      throw BadInput(summary_path.string() + ": expected a clothcmp run summary with a label");
    }
    const std::string label = summary["label"].get<std::string>();
    const auto [at, inserted] = found.emplace(label, dir);
    if (!inserted) {
      throw BadInput(summary_path.string() + ": run " + label + " also found in " +
                     at->second.string());
    }
  };
  for (const fs::path& dir : dirs) {
    std::error_code error;
    if (!fs::is_directory(dir, error)) throw BadInput(dir.string() + ": expected a run directory");
    if (fs::exists(dir / "summary.json", error)) {
      add(dir);
      continue;
    }
    std::vector<fs::path> children;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, error)) {
      if (e.is_directory() && fs::exists(e.path() / "summary.json")) children.push_back(e.path());
    }
    std::sort(children.begin(), children.end());
    if (children.empty())
      throw BadInput(dir.string() + ": expected run directories (with summary.json)");
    for (const fs::path& child : children) add(child);
  }
  return found;
}

// What a run directory's summary.json says of the run (spec checked against `run`): its
// status, failure, steps, simulated time and cost.
void read_summary(const fs::path& summary_path, const SweepRun& run, RunOutcome& o) {
  const nlohmann::json summary = nlohmann::json::parse(read_text(summary_path), nullptr, false);
  try {
    const std::string spec = summary.at("spec").get<std::string>();
    const std::string expected = to_text(run.spec);
    if (spec != expected) {
      throw BadInput(summary_path.string() + ": expected the run " + expected + ", got " + spec);
    }
    const std::string status = summary.at("status").get<std::string>();
    if (status != "ok" && status != "failed") {
      throw BadInput(summary_path.string() + ": /status: expected \"ok\" or \"failed\", got \"" +
                     status + "\"");
    }
    o.failed = status == "failed";
    if (o.failed) {
      const nlohmann::json& f = summary.at("failure");
      o.failure = failure_text(f.value("rule", std::string("?")), f.value("time", 0.0),
                               f.value("vertex", -1), f.value("reason", std::string("?")));
    }
    o.steps = summary.at("steps").get<std::int64_t>();
    o.simulated_seconds = summary.at("simulated_seconds").get<double>();
    const double us = summary.at("microseconds_per_step").get<double>();
    if (!(us >= 0) || !std::isfinite(us) || o.steps < 0 || !(o.simulated_seconds >= 0)) {
      throw BadInput(summary_path.string() + ": expected non-negative steps, time and cost");
    }
    o.wall_seconds.push_back(us * 1e-6 * static_cast<double>(o.steps));
  } catch (const nlohmann::json::exception& error) {
    throw BadInput(summary_path.string() + ": expected a clothcmp run summary: " + error.what());
  }
}

// One run read back from `dir`. `keep`: keep its frames; `reference`: its errors against it
// (null for references).
RunOutcome read_outcome(const fs::path& dir, const SweepRun& run, const Model& model, bool keep,
                        const FrameStore* reference) {
  RunOutcome o;
  read_summary(dir / "summary.json", run, o);
  SampledRun loaded;
  try {
    loaded = load_run(dir, model);
  } catch (const BadInput&) {
    throw;
  } catch (const std::exception& error) {
    throw BadInput(error.what());
  }
  if (loaded.positions.empty()) throw BadInput((dir / "states.bin").string() + ": expected frames");
  ErrorAccumulator acc(model, reference);
  for (std::size_t k = 0; k < loaded.positions.size(); ++k) {
    acc.add(static_cast<std::int64_t>(k), loaded.positions[k]);
  }
  add_samples(loaded.record.samples, acc, reference != nullptr, o);
  if (!o.failed && static_cast<int>(loaded.positions.size()) != model.frame_count + 1) {
    throw BadInput((dir / "states.bin").string() + ": expected " +
                   std::to_string(model.frame_count + 1) + " frames of a finished run");
  }
  if (keep) o.frames = std::move(loaded.positions);
  return o;
}

}  // namespace

std::vector<RunOutcome> run_sweep(const SceneDef&, const SweepGrid& grid, int repeats, int threads,
                                  bool progress) {
  const std::size_t n = grid.runs.size();
  std::vector<RunOutcome> outcomes(n);
  std::vector<std::size_t> first, second;  // references and checks; then the ladder
  std::int64_t total = 0;
  for (std::size_t r = 0; r < n; ++r) {
    (is_reference(grid, r) ? first : second).push_back(r);
    total += (grid.prepared[r].model->frame_count + 1) * (is_reference(grid, r) ? 1 : repeats);
  }
  ProgressThread bar("sweep", total, progress);
  std::atomic<std::int64_t>& frames_done = bar.done();
  // References first (every frame kept), then every other run against its reference.
  parallel_tasks(first.size(), threads, [&](std::size_t k) {
    const std::size_t r = first[k];
    outcomes[r] = simulate_outcome(grid.prepared[r], true, nullptr, frames_done);
  });
  std::vector<std::pair<std::size_t, int>> tasks;  // run, repeat
  for (int rep = 0; rep < repeats; ++rep) {
    for (std::size_t r : second) tasks.emplace_back(r, rep);
  }
  std::vector<RunOutcome> timed(tasks.size());
  parallel_tasks(tasks.size(), threads, [&](std::size_t k) {
    const std::size_t r = tasks[k].first;
    timed[k] =
        simulate_outcome(grid.prepared[r], false, reference_frames(grid, outcomes, r), frames_done);
  });
  // Repeat 0 gives the figures (every repeat is the same run, bit for bit); all give times.
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const auto [r, rep] = tasks[k];
    if (rep == 0) {
      outcomes[r] = std::move(timed[k]);
    } else {
      outcomes[r].wall_seconds.push_back(timed[k].wall_seconds.front());
    }
  }
  return outcomes;
}

std::vector<RunOutcome> collect_sweep(const SceneDef& scene, const SweepGrid& grid,
                                      const std::vector<std::filesystem::path>& dirs) {
  const std::map<std::string, fs::path> found = find_run_directories(dirs);
  for (const SweepRun& run : grid.runs) {
    if (!found.count(run.spec.label)) {
      throw BadInput("--collect: no run directory for " + run.spec.label + " (the plan's runs/" +
                     run.spec.label + "; were all its lines run?)");
    }
  }
  const Model model = build_model(scene);
  std::vector<RunOutcome> outcomes(grid.runs.size());
  // References first: the other runs' errors are against their frames.
  for (std::size_t r = 0; r < grid.runs.size(); ++r) {
    if (is_reference(grid, r))
      outcomes[r] =
          read_outcome(found.at(grid.runs[r].spec.label), grid.runs[r], model, true, nullptr);
  }
  for (std::size_t r = 0; r < grid.runs.size(); ++r) {
    if (is_reference(grid, r)) continue;
    outcomes[r] = read_outcome(found.at(grid.runs[r].spec.label), grid.runs[r], model, false,
                               reference_frames(grid, outcomes, r));
  }
  return outcomes;
}

}  // namespace clothcmp
