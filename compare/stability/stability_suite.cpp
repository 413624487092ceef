#include "compare/stability/stability_suite.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <set>
#include <thread>

#include "compare/draw/html.h"
#include "compare/figures/figures.h"
#include "compare/run/parallel.h"
#include "compare/run/progress.h"
#include "compare/run/run_dir.h"
#include "core/file_set.h"
#include "core/run_files.h"
#include "core/shape_figures.h"
#include "core/text.h"

namespace clothcmp {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

bool at_rest(const RunRecord& record) {
  std::vector<double> times, kinetic;
  for (const FrameSample& s : record.samples) {
    times.push_back(s.time);
    kinetic.push_back(s.energies.kinetic);
  }
  if (times.size() < 2) return false;
  const RunPhases phases = run_phases(times, kinetic);
  return !phases.rest.empty() || phases.peak_kinetic <= 0.0;
}

std::string where(const Failure& f) {
  std::string text = format_text("t = %.4g s, step %lld", f.time, static_cast<long long>(f.step));
  if (f.vertex >= 0) text += ", vertex " + std::to_string(f.vertex);
  return text;
}

// The run's forensics.bin and summary.json, enough for `clothcmp render --forensics`,
// committed together, summary.json last (as `clothcmp run` writes its files).
void write_lead_up(const std::filesystem::path& dir, const SuiteCase& suite_case,
                   const PreparedRun& run, const RunRecord& record) {
  std::filesystem::create_directories(dir);
  FileSet files;
  add_forensics(files, dir, *run.model, record);
  // A shorter summary than `clothcmp run` writes (docs/run-files.md).
  RunSummary summary = record_summary(record, run.spec);
  summary.add({SummaryKey::scene, SummaryKey::forensics});
  summary.scene = suite_case.path;
  summary.forensics =
      SavedForensics{"forensics.bin", static_cast<std::int64_t>(record.forensics.size())};
  files.add(dir / "summary.json", summary_text(summary, {{"stability", stability_json(record)}}));
  files.commit();
}

// Each case's name and the wall time of its runs together, in the rows' order.
std::vector<std::pair<std::string, double>> case_walls(const SuiteResult& result) {
  std::vector<std::pair<std::string, double>> walls;
  for (const SuiteRow& row : result.rows) {
    if (walls.empty() || walls.back().first != row.case_name)
      walls.emplace_back(row.case_name, 0.0);
    walls.back().second += row.wall_seconds;
  }
  return walls;
}

}  // namespace

std::vector<SuiteCase> load_suite_cases(const std::vector<std::string>& paths) {
  const std::vector<std::string> files = scene_files(paths, "stability");
  std::vector<SuiteCase> cases;
  std::set<std::string> names;
  for (const std::string& file : files) {
    SuiteCase c{std::filesystem::path(file).stem().string(), file, load_scene(file)};
    if (!names.insert(c.name).second) {
      throw BadInput(file + ": a second case named \"" + c.name +
                     "\"; expected scene files with distinct names");
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<RunSpec> default_suite_runs() {
  return parse_run_specs(registry_stability_runs(), "the default suite");
}

SuiteRow suite_row(const SuiteCase& suite_case, const PreparedRun& run, const RunRecord& record) {
  SuiteRow row;
  row.case_name = suite_case.name;
  row.comment = suite_case.scene.comment;
  row.label = record.label;
  row.solver = record.solver;
  row.spec = to_text(run.spec);
  row.failure = record.failure;
  row.tunnelling = record.tunnelling;
  row.peak_strain = record.peak_strain;
  row.overstretch_strain = record.bounds.overstretch_strain;
  row.simulated_seconds = record.samples.empty() ? 0.0 : record.samples.back().time;
  row.duration = run.model->frame_count * run.model->frame_interval;
  row.steps = record.steps;
  row.warnings = record.warnings;

  std::vector<std::string> verdicts, details;
  const Failure& f = record.failure;
  if (f.failed) {
    verdicts.push_back(f.rule == "solver" ? "solver failed" : "blew up");
    details.push_back("stopped by rule " + f.rule + " (" + where(f) + "): " + f.reason);
  }
  if (record.tunnelling.events > 0) {
    verdicts.push_back("tunnelled");
    const TunnelEvent& e = record.tunnelling.first.front();
    details.push_back(
        format_text("%s at t = %.4g s: %s", e.collider.c_str(), e.time, e.how.c_str()));
  }
  if (record.peak_strain > row.overstretch_strain && !f.failed) {
    verdicts.push_back("over-stretched");
    details.push_back(format_text("strain %.3g at t = %.4g s (over-stretched above %.3g)",
                                  record.peak_strain, record.peak_strain_time,
                                  row.overstretch_strain));
  }
  if (!f.failed && !at_rest(record)) verdicts.push_back("not at rest");
  if (verdicts.empty()) verdicts.push_back("stable");
  row.verdict = verdicts.front();
  row.flags.assign(verdicts.begin() + 1, verdicts.end());
  row.detail = join(details, "; ");
  return row;
}

SuiteResult run_suite(const std::vector<SuiteCase>& cases, const std::vector<RunSpec>& runs,
                      const SuiteOptions& options) {
  const auto suite_start = std::chrono::steady_clock::now();
  struct Task {
    std::size_t case_index;
    PreparedRun run;
    double cost;
  };
  std::vector<Task> tasks;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    for (PreparedRun& run : prepare_runs(runs, cases[c].scene)) {
      // Refused now, not half-way through the suite: a bad option or step.
      steps_per_output_frame(run.scene, *run.model, *make_solver(run));
      const double steps =
          static_cast<double>(run.model->frame_count) *
          static_cast<double>(run.options.at(run.entry->steps_option).get<std::int64_t>());
      const double cost = step_cost_hint(run) * steps;
      tasks.push_back({c, std::move(run), cost});
    }
  }
  if (!options.output_dir.empty()) std::filesystem::create_directories(options.output_dir);
  // Dearest first (longest processing time), so a long case does not start last.
  std::vector<std::size_t> order(tasks.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t i, std::size_t j) { return tasks[i].cost > tasks[j].cost; });

  SuiteResult result;
  result.threads = std::max(1, options.threads);
  result.rows.resize(tasks.size());
  {
    ProgressThread progress("stability", static_cast<std::int64_t>(tasks.size()), options.progress);
    parallel_tasks(order.size(), result.threads, [&](std::size_t n) {
      const Task& task = tasks[order[n]];
      const SuiteCase& suite_case = cases[task.case_index];
      const auto start = std::chrono::steady_clock::now();
      std::unique_ptr<Solver> solver = make_solver(task.run);
      SimulateOptions simulate_options;
      simulate_options.label = task.run.label();
      RunRecord record = simulate(task.run.scene, *task.run.model, *solver, simulate_options);
      solver.reset();
      record.spec = to_text(task.run.spec);
      SuiteRow row = suite_row(suite_case, task.run, record);
      row.wall_seconds = seconds_since(start);
      if (record.failure.failed && !options.output_dir.empty()) {
        const std::filesystem::path dir =
            options.output_dir / "runs" / suite_case.name / record.label;
        write_lead_up(dir, suite_case, task.run, record);
        row.forensics = dir.string();
      }
      result.rows[order[n]] = std::move(row);
      ++progress.done();
    });
  }
  result.wall_seconds = seconds_since(suite_start);
  return result;
}

std::string suite_table(const SuiteResult& result) {
  std::string text;
  std::size_t case_width = 4, label_width = 3;
  for (const SuiteRow& row : result.rows) {
    case_width = std::max(case_width, row.case_name.size());
    label_width = std::max(label_width, row.label.size());
  }
  const int cw = static_cast<int>(case_width), lw = static_cast<int>(label_width);
  text += format_text("%-*s  %-*s  %-14s %8s  %s\n", cw, "case", lw, "run", "verdict", "wall s",
                      "rule / what was seen");
  std::string previous;
  for (const SuiteRow& row : result.rows) {
    const std::string verdict =
        row.flags.empty() ? row.verdict : row.verdict + " +" + std::to_string(row.flags.size());
    text += format_text("%-*s  %-*s  %-14s %8.2f  %s\n", cw,
                        row.case_name == previous ? "" : row.case_name.c_str(), lw,
                        row.label.c_str(), verdict.c_str(), row.wall_seconds, row.detail.c_str());
    previous = row.case_name;
  }
  std::size_t stable = 0;
  for (const SuiteRow& row : result.rows) stable += row.verdict == "stable" ? 1 : 0;
  text += format_text("%zu runs, %zu stable; %.1f s wall on %d threads\n", result.rows.size(),
                      stable, result.wall_seconds, result.threads);
  return text;
}

std::string suite_csv(const SuiteResult& result) {
  std::string text = csv_row({"case",
                              "run",
                              "solver",
                              "spec",
                              "verdict",
                              "flags",
                              "rule",
                              "time",
                              "step",
                              "vertex",
                              "value",
                              "bound",
                              "reason",
                              "tunnelled",
                              "tunnelling_events",
                              "peak_strain",
                              "simulated_seconds",
                              "duration",
                              "steps",
                              "wall_seconds",
                              "forensics"});
  for (const SuiteRow& row : result.rows) {
    const Failure& f = row.failure;
    text += csv_row({row.case_name,
                     row.label,
                     row.solver,
                     row.spec,
                     row.verdict,
                     join(row.flags, "; "),
                     f.failed ? f.rule : "",
                     f.failed ? format_double(f.time) : "",
                     f.failed ? std::to_string(f.step) : "",
                     f.failed ? std::to_string(f.vertex) : "",
                     f.failed ? format_double(f.value) : "",
                     f.failed ? format_double(f.bound) : "",
                     f.failed ? f.reason : "",
                     row.tunnelling.events > 0 ? "1" : "0",
                     std::to_string(row.tunnelling.events),
                     format_double(row.peak_strain),
                     format_double(row.simulated_seconds),
                     format_double(row.duration),
                     std::to_string(row.steps),
                     format_double(row.wall_seconds),
                     row.forensics});
  }
  return text;
}

nlohmann::json suite_json(const SuiteResult& result) {
  nlohmann::json rows = nlohmann::json::array();
  for (const SuiteRow& row : result.rows) {
    rows.push_back({{"case", row.case_name},
                    {"comment", row.comment},
                    {"run", row.label},
                    {"solver", row.solver},
                    {"spec", row.spec},
                    {"verdict", row.verdict},
                    {"flags", row.flags},
                    {"detail", row.detail},
                    {"failure", failure_json(row.failure)},
                    {"tunnelling", tunnelling_json(row.tunnelling)},
                    {"peak_strain", row.peak_strain},
                    {"overstretch_strain", row.overstretch_strain},
                    {"simulated_seconds", row.simulated_seconds},
                    {"duration", row.duration},
                    {"steps", row.steps},
                    {"wall_seconds", row.wall_seconds},
                    {"solver_warnings", row.warnings},
                    {"forensics", row.forensics.empty() ? nlohmann::json(nullptr)
                                                        : nlohmann::json(row.forensics)}});
  }
  nlohmann::json cases = nlohmann::json::array();
  for (const auto& [name, wall] : case_walls(result)) {
    cases.push_back({{"case", name}, {"wall_seconds", wall}});
  }
  return {{"rows", rows},
          {"cases", cases},
          {"wall_seconds", result.wall_seconds},
          {"threads", result.threads}};
}

std::string suite_html(const SuiteResult& result) {
  std::string html = "<h1>Stability on hard cases</h1>\n";
  html +=
      "<p>Every run is checked during the run by the rules of docs/stability.md (non-finite, "
      "energy growth, strain, escape, penetration); the first rule broken stops it. "
      "Tunnelling, over-stretching and not being at rest at the end are reported without "
      "stopping the run. " +
      html_escape(format_text("%zu runs in %.1f s wall on %d threads.", result.rows.size(),
                              result.wall_seconds, result.threads)) +
      "</p>\n";
  const std::vector<std::pair<std::string, double>> walls = case_walls(result);
  std::size_t case_index = 0;
  std::string previous;
  for (const SuiteRow& row : result.rows) {
    if (row.case_name != previous) {
      if (!previous.empty()) html += "</table>\n";
      const double wall = walls[case_index++].second;
      html += "<h2>" + html_escape(row.case_name) + "</h2>\n<p>" + html_escape(row.comment) +
              html_escape(format_text(" Its runs took %.1f s of wall time together.", wall)) +
              "</p>\n<table class=\"data\"><tr><th>run</th><th>verdict</th><th>also</th>"
              "<th>rule / what was seen</th><th>peak strain</th><th>reached</th><th>wall s</th>"
              "</tr>\n";
      previous = row.case_name;
    }
    const bool ok = row.verdict == "stable" || row.verdict == "not at rest";
    html += "<tr><td>" + html_escape(row.label) + "</td><td class=\"" + (ok ? "ok" : "failed") +
            "\">" + html_escape(row.verdict) + "</td><td>" + html_escape(join(row.flags, ", ")) +
            "</td><td>" + html_escape(row.detail);
    for (const std::string& warning : row.warnings) html += "<br>" + html_escape(warning);
    if (!row.forensics.empty()) {
      html += "<br>lead-up: <code>clothcmp render " + html_escape(row.forensics) +
              " --forensics</code>";
    }
    html += "</td><td class=\"num\">" + html_escape(format_text("%.3g", row.peak_strain)) +
            "</td><td class=\"num\">" +
            html_escape(format_text("%.4g / %.4g s", row.simulated_seconds, row.duration)) +
            "</td><td class=\"num\">" + html_escape(format_text("%.2f", row.wall_seconds)) +
            "</td></tr>\n";
  }
  if (!previous.empty()) html += "</table>\n";
  return html_page("clothcmp stability", html);
}

}  // namespace clothcmp
