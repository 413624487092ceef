#include "compare/sweep/execute.h"

#include <atomic>
#include <exception>
#include <map>
#include <memory>
#include <utility>

#include "compare/comparison/compare.h"
#include "compare/run/parallel.h"
#include "compare/run/progress.h"
#include "compare/run/run.h"
#include "compare/run/run_dir.h"
#include "core/json_input.h"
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

bool is_reference(const SweepGrid& grid, std::size_t r) { return grid.is_reference_run(r); }

// The frames of run r's family's reference (its twin's for a Bullet family with one).
const FrameStore* reference_frames(const SweepGrid& grid, const std::vector<RunOutcome>& outcomes,
                                   std::size_t r) {
  return &outcomes[grid.reference_run(grid.runs[r].family)].frames;
}

// Ladder runs are timed `repeats` times; checks and twin runs give figures only, once.
int repeats_of(const SweepGrid& grid, std::size_t r, int repeats) {
  return grid.runs[r].role == SweepRole::ladder ? repeats : 1;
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

// The run directories under `dirs` by label, each with its summary: each DIR a run
// directory (with summary.json) or a directory of them.
std::map<std::string, RunDirectory> find_run_directories(const std::vector<fs::path>& dirs) {
  std::map<std::string, RunDirectory> found;
  for (const fs::path& dir : dirs) {
    for (RunDirectory& run : read_run_directories(dir)) {
      run.summary.require({SummaryKey::label});
      const std::string label = run.summary.label;
      const auto [at, inserted] = found.try_emplace(label, std::move(run));
      if (!inserted) {
        throw BadInput(one_line(run.summary.file + ": run " + label + " also found in " +
                                at->second.dir.string()));
      }
    }
  }
  return found;
}

// What a run directory's summary says of the run (spec checked against `run`): its
// status, failure, steps, simulated time and cost.
void read_summary(const RunSummary& summary, const SweepRun& run, RunOutcome& o) {
  summary.require({SummaryKey::spec, SummaryKey::status, SummaryKey::steps,
                   SummaryKey::simulated_seconds, SummaryKey::microseconds_per_step});
  const std::string expected = to_text(run.spec);
  if (summary.spec != expected) {
    const std::string& got = summary.spec;  // shown whole: the difference may be at its end
    summary.fail("/spec", "the plan's run \"" + expected + "\"",
                 got.size() <= 1000 ? "\"" + got + "\"" : describe_json(nlohmann::json(got)));
  }
  o.failed = summary.failure.failed;
  if (o.failed) {
    const Failure& f = summary.failure;
    o.failure = failure_text(f.rule, f.time, f.vertex, f.reason);
  }
  o.steps = summary.steps;
  o.simulated_seconds = summary.simulated_seconds;
  o.wall_seconds.push_back(summary.microseconds_per_step * 1e-6 * static_cast<double>(o.steps));
}

// One run read back from `run`'s directory. `keep`: keep its frames; `reference`: its
// errors against it (null for references).
RunOutcome read_outcome(const RunDirectory& saved, const SweepRun& run, const Model& model,
                        bool keep, const FrameStore* reference) {
  const fs::path& dir = saved.dir;
  RunOutcome o;
  read_summary(saved.summary, run, o);
  SampledRun loaded;
  try {
    loaded = load_run(dir, saved.summary, model);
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
    total += (grid.prepared[r].model->frame_count + 1) *
             (is_reference(grid, r) ? 1 : repeats_of(grid, r, repeats));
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
    for (std::size_t r : second) {
      if (rep < repeats_of(grid, r, repeats)) tasks.emplace_back(r, rep);
    }
  }
  std::vector<RunOutcome> timed(tasks.size());
  parallel_tasks(tasks.size(), threads, [&](std::size_t k) {
    const std::size_t r = tasks[k].first;
    const bool keep = tasks[k].second == 0 && grid.keeps_frames(r);
    timed[k] =
        simulate_outcome(grid.prepared[r], keep, reference_frames(grid, outcomes, r), frames_done);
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
  const std::map<std::string, RunDirectory> found = find_run_directories(dirs);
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
    outcomes[r] = read_outcome(found.at(grid.runs[r].spec.label), grid.runs[r], model,
                               grid.keeps_frames(r), reference_frames(grid, outcomes, r));
  }
  return outcomes;
}

}  // namespace clothcmp
