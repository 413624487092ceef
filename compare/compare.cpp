#include "compare/compare.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "compare/progress.h"
#include "compare/solvers.h"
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
                                    bool progress) {
  // Build every solver first, so a bad option or step is refused before anything runs.
  std::vector<std::unique_ptr<Solver>> built;
  for (const PreparedRun& run : prepared) {
    built.push_back(make_solver(run));
    steps_per_output_frame(run.scene, *run.model, *built.back());
  }
  const std::size_t count = prepared.size();
  std::int64_t total_frames = 0;
  for (const PreparedRun& run : prepared) total_frames += run.model->frame_count + 1;

  std::vector<SampledRun> runs(count);
  std::atomic<std::int64_t> frames_done{0};
  std::vector<std::exception_ptr> errors(count);
  const auto run_one = [&](std::size_t k) {
    try {
      SampledRun& run = runs[k];
      SimulateOptions options;
      options.label = prepared[k].label();
      options.observer = [&](std::int64_t, double, std::span<const Vec3> x,
                             std::span<const Vec3> v) {
        run.positions.emplace_back(x.begin(), x.end());
        run.velocities.emplace_back(v.begin(), v.end());
        frames_done.fetch_add(1, std::memory_order_relaxed);
      };
      run.record = simulate(prepared[k].scene, *prepared[k].model, *built[k], options);
      run.record.spec = to_text(prepared[k].spec);
      built[k].reset();  // free Bullet's world as soon as it is done
    } catch (...) {
      errors[k] = std::current_exception();
    }
  };

  // Runs are handed to workers in order; each run is one thread's work from start to end.
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t k = next++; k < count; k = next++) run_one(k);
  };
  const int workers = std::clamp<int>(threads, 1, static_cast<int>(count));
  std::vector<std::thread> pool;
  for (int w = 0; w < workers; ++w) pool.emplace_back(worker);

  ProgressBar bar("simulating", total_frames, progress);
  std::atomic<bool> finished{false};
  std::thread drawer([&] {
    while (!finished.load()) {
      bar.update(frames_done.load());
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  for (std::thread& t : pool) t.join();
  finished = true;
  drawer.join();
  bar.finish();
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
  return runs;
}

SampledRun load_run(const std::filesystem::path& run_dir, const Model& model) {
  const std::filesystem::path summary_path = run_dir / "summary.json";
  std::ifstream summary_file(summary_path);
  if (!summary_file) throw BadInput(summary_path.string() + ": cannot open");
  const nlohmann::json summary = nlohmann::json::parse(summary_file, nullptr, false);
  if (summary.is_discarded() || !summary.is_object() || !summary.contains("solver")) {
    throw BadInput(summary_path.string() + ": expected a clothcmp run summary");
  }
  SampledRun run;
  run.record.solver = summary.value("solver", std::string());
  run.record.label = summary.value("label", run.record.solver);
  run.record.spec = summary.value("spec", run.record.solver);
  run.record.settings = summary.value("settings", nlohmann::json::object());
  run.record.wall_seconds = summary.value("wall_seconds", 0.0);
  run.record.steps = summary.value("steps", std::int64_t{0});
  const std::vector<StoredFrame> frames = read_states(run_dir / "states.bin");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const StoredFrame& frame = frames[k];
    if (frame.frame != static_cast<std::int64_t>(k) || frame.velocities.empty() ||
        frame.positions.size() != static_cast<std::size_t>(model.vertex_count())) {
      throw BadInput((run_dir / "states.bin").string() +
                               ": expected every frame from 0 with velocities, for " +
                               std::to_string(model.vertex_count()) +
                               " vertices (run it with --frames all)");
    }
    run.record.samples.push_back({frame.frame, frame.time,
                                  energies(model, frame.positions, frame.velocities),
                                  state_figures(model, frame.positions)});
    run.positions.push_back(frame.positions);
    run.velocities.push_back(frame.velocities);
  }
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

  const auto finite = [](const std::vector<Vec3>& x) {
    return std::all_of(x.begin(), x.end(), [](const Vec3& p) { return p.allFinite(); });
  };
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t k = next++; k < runs[0].positions.size(); k = next++) {
      const StateView a{runs[0].positions[k], runs[0].velocities[k]};
      const bool a_finite = finite(runs[0].positions[k]);
      const std::unique_ptr<SurfaceIndex> surface_a =
          a_finite ? std::make_unique<SurfaceIndex>(model, a.positions) : nullptr;
      for (std::size_t r = 1; r < runs.size(); ++r) {
        if (k >= pairs[r - 1].metrics.size()) continue;
        const StateView b{runs[r].positions[k], runs[r].velocities[k]};
        if (surface_a && finite(runs[r].positions[k])) {
          const SurfaceIndex surface_b(model, b.positions);
          pairs[r - 1].metrics[k] = pair_metrics(model, a, *surface_a, b, surface_b);
        } else {
          pairs[r - 1].metrics[k] = pair_metrics(model, a, b);  // NaN surface figures
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < std::max(threads, 1); ++w) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  return pairs;
}

namespace {

// The figures of one frame of a pair as named columns; metrics.csv and the summary's
// maxima both come from this one list.
using Columns = std::vector<std::pair<std::string, double>>;

void add_state_columns(const StateMetrics& s, double initial_total, const std::string& suffix,
                       Columns& columns) {
  columns.emplace_back("kinetic_" + suffix, s.energies.kinetic);
  columns.emplace_back("gravitational_" + suffix, s.energies.gravitational);
  columns.emplace_back("elastic_" + suffix, s.energies.elastic);
  columns.emplace_back("total_" + suffix, s.energies.total());
  columns.emplace_back("dissipated_" + suffix, initial_total - s.energies.total());
  for (std::size_t i = 0; i < s.penetration.spheres.size(); ++i) {
    columns.emplace_back("penetration_sphere" + std::to_string(i) + "_" + suffix,
                         s.penetration.spheres[i].depth);
  }
  for (std::size_t i = 0; i < s.penetration.planes.size(); ++i) {
    columns.emplace_back("penetration_plane" + std::to_string(i) + "_" + suffix,
                         s.penetration.planes[i].depth);
  }
  for (int kind = 0; kind < kSpringKindCount; ++kind) {
    if (!s.strain[kind].enabled) continue;
    const std::string name = spring_kind_name(static_cast<SpringKind>(kind));
    columns.emplace_back("strain_max_" + name + "_" + suffix, s.strain[kind].max);
    columns.emplace_back("strain_mean_" + name + "_" + suffix, s.strain[kind].mean);
  }
}

Columns pair_columns(const PairSeries& series, std::size_t k) {
  const PairMetrics& m = series.metrics[k];
  const double initial_a = series.metrics.front().a.energies.total();
  const double initial_b = series.metrics.front().b.energies.total();
  Columns columns = {
      {"rms", m.vertex.rms},
      {"mean", m.vertex.mean},
      {"max", m.vertex.max},
      {"max_vertex", m.vertex.max_vertex},
      {"chamfer", m.surface.chamfer},
      {"hausdorff", m.surface.hausdorff},
      {"centre_offset", m.centre_offset},
  };
  add_state_columns(m.a, initial_a, "a", columns);
  add_state_columns(m.b, initial_b, "b", columns);
  const double dk = m.b.energies.kinetic - m.a.energies.kinetic;
  const double dg = m.b.energies.gravitational - m.a.energies.gravitational;
  const double de = m.b.energies.elastic - m.a.energies.elastic;
  const double dt = m.b.energies.total() - m.a.energies.total();
  columns.insert(columns.end(), {{"kinetic_diff", dk},
                                 {"gravitational_diff", dg},
                                 {"elastic_diff", de},
                                 {"total_diff", dt},
                                 {"total_diff_relative", initial_a != 0.0 ? dt / initial_a : 0.0}});
  return columns;
}

}  // namespace

std::string metrics_csv(const std::vector<PairSeries>& pairs) {
  std::string text;
  for (const PairSeries& series : pairs) {
    for (std::size_t k = 0; k < series.metrics.size(); ++k) {
      const Columns columns = pair_columns(series, k);
      if (text.empty()) {
        text = "frame,time,a,b";
        for (const auto& [name, value] : columns) text += ',' + name;
        text += '\n';
      }
      text += std::to_string(series.frames[k]) + ',' + format_double(series.times[k]) + ',' +
              series.a + ',' + series.b;
      for (const auto& [name, value] : columns) {
        text += ',';
        text += name == "max_vertex" ? std::to_string(static_cast<int>(value)) : format_double(value);
      }
      text += '\n';
    }
  }
  return text;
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
    summary["runs"].push_back(
        {{"label", run.record.label},
         {"solver", run.record.solver},
         {"spec", run.record.spec},
         {"settings", run.record.settings},
         {"counters", run.record.counters},
         {"steps", run.record.steps},
         {"wall_seconds", run.record.wall_seconds},
         {"status", f.failed ? "failed" : "ok"},
         {"failure", f.failed ? nlohmann::json{{"time", f.time}, {"vertex", f.vertex}, {"reason", f.reason}}
                              : nlohmann::json(nullptr)}});
  }
  for (const PairSeries& series : pairs) {
    nlohmann::json pair = {{"a", series.a}, {"b", series.b}};
    if (series.metrics.empty()) {
      summary["pairs"].push_back(pair);
      continue;
    }
    const std::size_t last = series.metrics.size() - 1;
    Columns maxima = pair_columns(series, 0);
    std::vector<std::int64_t> max_frames(maxima.size(), series.frames[0]);
    for (std::size_t k = 1; k < series.metrics.size(); ++k) {
      const Columns columns = pair_columns(series, k);
      for (std::size_t c = 0; c < columns.size(); ++c) {
        if (columns[c].second > maxima[c].second) {
          maxima[c].second = columns[c].second;
          max_frames[c] = series.frames[k];
        }
      }
    }
    const Columns final_columns = pair_columns(series, last);
    pair["last_frame"] = series.frames[last];
    for (std::size_t c = 0; c < final_columns.size(); ++c) {
      if (final_columns[c].first == "max_vertex") continue;
      pair["figures"][final_columns[c].first] = {{"last", final_columns[c].second},
                                                 {"max", maxima[c].second},
                                                 {"max_frame", max_frames[c]}};
    }
    pair["last_max_vertex"] = series.metrics[last].vertex.max_vertex;
    summary["pairs"].push_back(pair);
  }
  return summary;
}

std::string summary_table(const std::vector<SampledRun>& runs,
                          const std::vector<PairSeries>& pairs) {
  std::string text;
  char line[256];
  std::snprintf(line, sizeof line, "%-18s %8s %10s %12s %12s %12s\n", "run", "status",
                "wall s", "kinetic J", "total J", "max pen mm");
  text += line;
  for (const SampledRun& run : runs) {
    const FrameSample& last = run.record.samples.back();
    std::snprintf(line, sizeof line, "%-18s %8s %10.2f %12.4g %12.6g %12.3f\n",
                  run.record.label.c_str(), run.record.failure.failed ? "failed" : "ok",
                  run.record.wall_seconds, last.energies.kinetic, last.energies.total(),
                  1e3 * last.figures.max_penetration);
    text += line;
  }
  text += '\n';
  std::snprintf(line, sizeof line, "%-36s %9s %9s %11s %13s %9s\n", "pair (last frame)", "rms mm",
                "max mm", "chamfer mm", "hausdorff mm", "com mm");
  text += line;
  for (const PairSeries& series : pairs) {
    if (series.metrics.empty()) continue;
    const PairMetrics& m = series.metrics.back();
    const std::string name = series.a + " vs " + series.b;
    std::snprintf(line, sizeof line, "%-36s %9.2f %9.2f %11.2f %13.2f %9.2f\n", name.c_str(),
                  1e3 * m.vertex.rms, 1e3 * m.vertex.max, 1e3 * m.surface.chamfer,
                  1e3 * m.surface.hausdorff, 1e3 * m.centre_offset);
    text += line;
  }
  return text;
}

}  // namespace clothcmp
