#include "compare/comparison/compare.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "compare/run/parallel.h"
#include "compare/run/progress.h"
#include "compare/run/run_dir.h"
#include "compare/run/solvers.h"
#include "core/run_files.h"

namespace clothcmp {

void check_comparable(const std::vector<PreparedRun>& runs) {
  if (runs.empty()) return;
  const Model& first = *runs.front().model;
  for (const PreparedRun& run : runs) {
    const Model& model = *run.model;
    if (model.nw != first.nw || model.nh != first.nh || model.frame_count != first.frame_count ||
        model.frame_interval != first.frame_interval) {
      throw BadInput(run.spec.origin + ": " + run.label() + ": expected the same " +
                     std::to_string(first.nw) + " x " + std::to_string(first.nh) + " grid and " +
                     std::to_string(first.frame_count) + " frames as " + runs.front().label() +
                     " (runs compared share one mesh and frame times), got " +
                     std::to_string(model.nw) + " x " + std::to_string(model.nh) + ", " +
                     std::to_string(model.frame_count) + " frames");
    }
  }
}

std::vector<SampledRun> run_solvers(const std::vector<PreparedRun>& prepared, int threads,
                                    bool progress, const SolverFactory& factory) {
  // Build every solver first, so a bad option or step is refused before anything runs.
  std::vector<std::unique_ptr<Solver>> built;
  for (const PreparedRun& run : prepared) {
    built.push_back(factory ? factory(run) : make_solver(run));
    steps_per_output_frame(run.scene, *run.model, *built.back());
  }
  const std::size_t count = prepared.size();
  std::int64_t total_frames = 0;
  for (const PreparedRun& run : prepared) total_frames += run.model->frame_count + 1;

  std::vector<SampledRun> runs(count);
  // Each run is one thread's work from start to end. The dearest runs are handed out
  // first, so that a long run does not start last (longest processing time first); the
  // order changes only when each run finishes, not what it computes.
  std::vector<std::size_t> order(count);
  std::vector<double> cost(count);
  for (std::size_t k = 0; k < count; ++k) {
    order[k] = k;
    const PreparedRun& run = prepared[k];
    cost[k] = step_cost_hint(run) * static_cast<double>(run.model->frame_count) *
              static_cast<double>(run.options.at(run.entry->steps_option).get<std::int64_t>());
  }
  std::stable_sort(order.begin(), order.end(),
                   [&cost](std::size_t i, std::size_t j) { return cost[i] > cost[j]; });

  ProgressThread bar("simulating", total_frames, progress);
  parallel_tasks(count, threads, [&](std::size_t n) {
    const std::size_t k = order[n];
    SampledRun& run = runs[k];
    SimulateOptions options;
    options.label = prepared[k].label();
    options.observer = [&](std::int64_t, double, std::span<const Vec3> x, std::span<const Vec3> v) {
      run.positions.push_back(x);
      run.velocities.push_back(v);
      bar.done().fetch_add(1, std::memory_order_relaxed);
    };
    run.model = prepared[k].model;
    run.record = simulate(prepared[k].scene, *prepared[k].model, *built[k], options);
    run.record.spec = to_text(prepared[k].spec);
    built[k].reset();  // free Bullet's world as soon as it is done
  });
  return runs;
}

namespace {

// The first vertex of `x` with a non-finite coordinate, or -1.
int first_non_finite(std::span<const Vec3> x) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!x[i].allFinite()) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

SampledRun load_run(const std::filesystem::path& run_dir, const Model& model) {
  return load_run(run_dir, read_run_summary(run_dir), model);
}

SampledRun load_run(const std::filesystem::path& run_dir, const RunSummary& summary,
                    const Model& model) {
  summary.require({SummaryKey::solver, SummaryKey::status});
  summary.check_failure_vertex(model.vertex_count());
  SampledRun run;
  run.record.solver = summary.solver;
  run.record.label = summary.has(SummaryKey::label) ? summary.label : summary.solver;
  run.record.spec = summary.has(SummaryKey::spec) ? summary.spec : summary.solver;
  run.record.settings = summary.settings;
  run.record.counters = summary.counters;
  run.record.wall_seconds = summary.wall_seconds;
  run.record.steps = summary.steps;
  run.record.failure = summary.failure;
  double dt = 0.0;  // the run's step, s, when its settings say it; 0 if not
  const auto step = run.record.settings.find("dt");
  if (step != run.record.settings.end() && step->is_number()) dt = step->get<double>();

  const std::filesystem::path states_path = run_dir / "states.bin";
  // Frame by frame into scratch files: the run is never all in memory.
  std::size_t k = 0;
  bool stopped = false;  // at a non-finite state: the frames after it are read, not kept
  double last_time = 0.0;
  const auto each = [&](const StoredFrame& frame) {
    last_time = frame.time;
    if (stopped) return;
    if (frame.frame != static_cast<std::int64_t>(k) || frame.velocities.empty() ||
        frame.positions.size() != static_cast<std::size_t>(model.vertex_count())) {
      throw BadInput(states_path.string() + ": expected every frame from 0 with velocities, for " +
                     std::to_string(model.vertex_count()) + " vertices (run it with --frames all)");
    }
    // A non-finite state is where the run failed, whatever its summary says: it stops
    // there, as simulate() stops a run at the frame that broke a rule.
    const int position = first_non_finite(frame.positions);
    const int vertex = position >= 0 ? position : first_non_finite(frame.velocities);
    if (vertex >= 0) {
      const std::string what = position >= 0 ? "position" : "velocity";
      if (k == 0) {
        throw BadInput(states_path.string() + ": frame 0 (the initial state) has a non-finite " +
                       what + " at vertex " + std::to_string(vertex));
      }
      Failure& f = run.record.failure;
      if (!f.failed || !(f.time <= frame.time)) {
        f = Failure::at(frame.time, vertex,
                        "non-finite " + what + " at vertex " + std::to_string(vertex) +
                            " in frame " + std::to_string(k) + " of " + states_path.string(),
                        "non_finite");
        f.step = dt > 0.0 && std::isfinite(dt) && std::isfinite(frame.time)
                     ? std::llround(frame.time / dt)
                     : -1;
      }
      stopped = true;
      return;
    }
    run.record.samples.push_back({frame.frame, frame.time,
                                  energies(model, frame.positions, frame.velocities),
                                  state_figures(model, frame.positions)});
    run.positions.push_back(frame.positions);
    run.velocities.push_back(frame.velocities);
    ++k;
  };
  // Checked against the summary: the file it names, whole, and of the scene's size.
  for_each_state(states_path, each, summary.states_checks(states_path, model.vertex_count()));
  summary.check_states_end(states_path, last_time);
  return run;
}

std::vector<PairSeries> compare_runs(const Model& model, const std::vector<SampledRun>& runs,
                                     int threads) {
  std::vector<PairSeries> pairs;
  if (runs.size() < 2) return pairs;
  for (std::size_t r = 1; r < runs.size(); ++r) {
    PairSeries& series = pairs.emplace_back();
    series.a = runs[0].record.label;
    series.b = runs[r].record.label;
    // Each pair covers the frames both of its runs reached.
    const std::size_t reached = std::min(runs[0].positions.size(), runs[r].positions.size());
    for (std::size_t k = 0; k < reached; ++k) {
      series.frames.push_back(runs[0].record.samples[k].frame);
      series.times.push_back(runs[0].record.samples[k].time);
    }
    series.metrics.resize(reached);
  }

  const auto finite = [](std::span<const Vec3> x) {
    return std::all_of(x.begin(), x.end(), [](const Vec3& p) { return p.allFinite(); });
  };
  // Each frame is one task; frames are independent, so the figures do not depend on threads.
  parallel_tasks(runs[0].positions.size(), threads, [&](std::size_t k) {
    const StateView a{runs[0].positions[k], runs[0].velocities[k]};
    const bool a_finite = finite(runs[0].positions[k]);
    const std::unique_ptr<SurfaceIndex> surface_a =
        a_finite ? std::make_unique<SurfaceIndex>(model, a.positions) : nullptr;
    for (std::size_t r = 1; r < runs.size(); ++r) {
      if (k >= pairs[r - 1].metrics.size()) continue;
      const StateView b{runs[r].positions[k], runs[r].velocities[k]};
      // A run with its own springs or masses (a scene override) is measured with them.
      const Model* model_b =
          runs[r].model && runs[r].model.get() != &model ? runs[r].model.get() : nullptr;
      if (surface_a && finite(runs[r].positions[k])) {
        const SurfaceIndex surface_b(model, b.positions);
        pairs[r - 1].metrics[k] = pair_metrics(model, a, *surface_a, b, surface_b, model_b);
      } else {
        pairs[r - 1].metrics[k] = pair_metrics(model, a, b, model_b);  // NaN surface figures
      }
    }
    for (const SampledRun& run : runs) {
      if (k < run.positions.size()) {
        run.positions.forget(k);
        run.velocities.forget(k);
      }
    }
  });
  return pairs;
}

PairFrame pair_frame(const PairSeries& series, std::size_t k) {
  return {series.metrics[k], series.metrics.front().a.energies.total(),
          series.metrics.front().b.energies.total()};
}

std::vector<MetricsColumn> metrics_columns(const std::vector<PairSeries>& pairs) {
  // Every state of a comparison is measured with one model: any state gives the layout.
  for (const PairSeries& series : pairs) {
    if (!series.metrics.empty()) return metrics_columns(series.metrics.front().a);
  }
  return {};
}

std::string metrics_csv(const std::vector<PairSeries>& pairs) {
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  if (columns.empty()) return {};
  std::vector<std::string> fields = {"frame", "time", "a", "b"};
  for (const MetricsColumn& column : columns) fields.push_back(column.name);
  std::string text = csv_row(fields);
  for (const PairSeries& series : pairs) {
    for (std::size_t k = 0; k < series.metrics.size(); ++k) {
      const PairFrame frame = pair_frame(series, k);
      fields = {std::to_string(series.frames[k]), format_double(series.times[k]), series.a,
                series.b};
      for (const MetricsColumn& column : columns) {
        fields.push_back(format_value(column.text(), column.value(frame)));
      }
      text += csv_row(fields);
    }
  }
  return text;
}

std::vector<FigureExtent> figure_extents(const PairSeries& series,
                                         const std::vector<MetricsColumn>& columns) {
  std::vector<FigureExtent> extents(columns.size());
  if (series.metrics.empty()) return extents;
  for (FigureExtent& extent : extents) {
    extent.max = NAN;
    extent.max_frame = series.frames.front();
  }
  for (std::size_t k = 0; k < series.metrics.size(); ++k) {
    const PairFrame frame = pair_frame(series, k);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const double value = columns[c].value(frame);
      FigureExtent& extent = extents[c];
      extent.last = value;
      if (!std::isnan(value) && (std::isnan(extent.max) || value > extent.max)) {
        extent.max = value;
        extent.max_frame = series.frames[k];
      }
    }
  }
  return extents;
}

nlohmann::json compare_summary(const SceneDef& scene, const Model& model,
                               const std::vector<SampledRun>& runs,
                               const std::vector<PairSeries>& pairs) {
  nlohmann::json summary;
  summary["scene"] = scene.source;
  summary["vertices"] = model.vertex_count();
  summary["frames"] = model.frame_count;
  summary["frames_per_second"] = 1.0 / model.frame_interval;
  for (const SampledRun& run : runs) {
    const Failure& f = run.record.failure;
    summary["runs"].push_back({{"label", run.record.label},
                               {"solver", run.record.solver},
                               {"spec", run.record.spec},
                               {"settings", run.record.settings},
                               {"counters", run.record.counters},
                               {"steps", run.record.steps},
                               {"wall_seconds", run.record.wall_seconds},
                               {"status", f.failed ? "failed" : "ok"},
                               {"failure", failure_json(f)},
                               {"stability", stability_json(run.record)}});
  }
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  for (const PairSeries& series : pairs) {
    nlohmann::json pair = {{"a", series.a}, {"b", series.b}};
    if (series.metrics.empty()) {
      summary["pairs"].push_back(pair);
      continue;
    }
    const std::vector<FigureExtent> extents = figure_extents(series, columns);
    pair["last_frame"] = series.frames.back();
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (columns[c].text().is_index) continue;
      pair["figures"][columns[c].name] = {{"last", extents[c].last},
                                          {"max", extents[c].max},
                                          {"max_frame", extents[c].max_frame},
                                          {"unit", columns[c].unit().si}};
    }
    pair["last_max_vertex"] = series.metrics.back().vertex.max_vertex;
    summary["pairs"].push_back(pair);
  }
  return summary;
}

namespace {

// A column's header in the terminal: its name and the unit it is shown in.
std::string header(const std::string& name, const FigureUnit& unit) {
  return name + " " + std::string(unit.shown);
}

}  // namespace

std::string summary_table(const std::vector<SampledRun>& runs,
                          const std::vector<PairSeries>& pairs) {
  std::vector<RunColumn> run_headline;
  for (RunColumn& column : run_columns(RunView::record)) {
    if (column.row->headline) run_headline.push_back(std::move(column));
  }
  int width = 18;
  for (const SampledRun& run : runs)
    width = std::max(width, static_cast<int>(run.record.label.size()));
  std::string text = format_text("%-*s %8s %10s", width, "run", "status", "wall s");
  for (const RunColumn& column : run_headline) {
    text += format_text(" %12s", header(column.name, column.row->text.unit).c_str());
  }
  text += '\n';
  for (const SampledRun& run : runs) {
    text += format_text("%-*s %8s %10.2f", width, run.record.label.c_str(),
                        run.record.failure.failed ? "failed" : "ok", run.record.wall_seconds);
    if (run.record.samples.empty()) {  // no frame to show (every run has frame 0 today)
      text += '\n';
      continue;
    }
    const FrameSample& last = run.record.samples.back();
    const RunFrame frame{last.energies, run.record.samples.front().energies.total(), &last.figures,
                         nullptr};
    for (const RunColumn& column : run_headline) {
      const std::string name = header(column.name, column.row->text.unit);
      text += format_text(" %*.6g", std::max(12, static_cast<int>(name.size())),
                          column.row->text.unit.scale * column.value(frame));
    }
    text += '\n';
  }
  text += '\n';

  std::vector<const PairFigure*> shown;
  for (const PairFigure& figure : pair_figures()) {
    if (figure.shown) shown.push_back(&figure);
  }
  width = 36;
  for (const PairSeries& series : pairs) {
    width = std::max(width, static_cast<int>(series.a.size() + series.b.size() + 4));
  }
  text += format_text("%-*s", width, "pair (last frame)");
  for (const PairFigure* figure : shown) {
    text += format_text(" %9s", header(std::string(figure->text.name), figure->text.unit).c_str());
  }
  text += '\n';
  for (const PairSeries& series : pairs) {
    if (series.metrics.empty()) continue;
    text += format_text("%-*s", width, (series.a + " vs " + series.b).c_str());
    for (const PairFigure* figure : shown) {
      const std::string name = header(std::string(figure->text.name), figure->text.unit);
      text += format_text(" %*.2f", std::max(9, static_cast<int>(name.size())),
                          figure->text.unit.scale * figure->value(series.metrics.back()));
    }
    text += '\n';
  }
  return text;
}

std::vector<NamedPhase> state_phases(std::span<const double> times,
                                     const std::function<const StateMetrics&(std::size_t)>& state) {
  if (times.empty()) return {};
  std::vector<double> kinetic, contact;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const StateMetrics& m = state(k);
    kinetic.push_back(m.energies.kinetic);
    double touching = 0.0;
    for (const double f : m.sphere_contact) touching += f;
    for (const double f : m.plane_contact) touching += f;
    contact.push_back(touching);
  }
  const RunPhases phases = run_phases(times, kinetic, contact);
  std::vector<NamedPhase> named;
  for (const NamedPhase phase :
       {NamedPhase{"fall", phases.fall}, NamedPhase{"impact", phases.impact},
        NamedPhase{"settling", phases.settling}, NamedPhase{"rest", phases.rest}}) {
    if (!phase.range.empty()) named.push_back(phase);
  }
  return named;
}

}  // namespace clothcmp
