// `clothcmp stability [SCENES...]`: the hard cases with every solver and integrator, a
// verdict per run (stability.csv, stability.json, stability.html and the terminal), the
// lead-up of each failed run; with --max-step, the largest stable step of each run by
// bisection beside the explicit bound (max_step.csv, .json, .html, .png).
#include <algorithm>
#include <cstdio>
#include <memory>

#include "compare/cli/command.h"
#include "compare/cli/usage_errors.h"
#include "compare/draw/html.h"
#include "compare/draw/work_precision_plot.h"
#include "compare/run/parallel.h"
#include "compare/stability/max_step.h"
#include "compare/stability/max_step_plot.h"
#include "compare/stability/stability_suite.h"
#include "core/run_files.h"

namespace clothcmp::cli {
namespace {

struct StabilityArguments {
  std::vector<std::string> scenes;
  std::vector<std::string> solvers;
  std::string output_dir;
  int threads = 0;
  bool max_step = false;
  std::vector<double> ks;
  double tolerance = 0.02;
  bool tolerance_given = false;
};

constexpr const char* kDefaultScenes = "scenes/hard";

std::vector<RunSpec> suite_runs(const StabilityArguments& args) {
  return args.solvers.empty() ? default_suite_runs() : solvers_flag_runs(args.solvers);
}

std::string max_step_html(const std::vector<MaxStepStudy>& studies) {
  std::string html =
      "<h1>Max stable step</h1>\n<p>For each run, the largest step at which "
      "the case runs to its end without breaking a stability rule (bisection in log dt), "
      "beside the explicit bound 2/omega_max with omega_max from Gershgorin's estimate of "
      "the springs.</p>\n";
  for (const MaxStepStudy& study : studies) {
    html += "<h2>" + html_escape(study.scene_name) + "</h2>\n" + max_step_svg(study) + "\n";
  }
  return html_page("clothcmp max stable step", html);
}

int max_step(const StabilityArguments& args, const std::vector<SuiteCase>& cases,
             const std::filesystem::path& output_dir, const GlobalFlags& flags) {
  MaxStepSettings settings;
  settings.runs = suite_runs(args);
  if (args.solvers.empty()) {  // the step is what is searched: one run per integrator
    settings.runs.erase(
        std::remove_if(settings.runs.begin(), settings.runs.end(),
                       [](const RunSpec& spec) {
                         return spec.label.starts_with("implicit_euler-1_per_frame");
                       }),
        settings.runs.end());
  }
  settings.ks = args.ks;
  settings.search.relative_tolerance = args.tolerance;
  settings.threads = worker_threads(args.threads);
  std::vector<MaxStepStudy> studies;
  std::string csv;
  nlohmann::json json = nlohmann::json::array();
  for (const SuiteCase& c : cases) {
    if (!flags.quiet) std::fprintf(stderr, "max stable step: %s\n", c.name.c_str());
    studies.push_back(max_step_study(c.scene, c.name, settings));
    const std::string rows = max_step_csv(studies.back());
    csv += csv.empty() ? rows : rows.substr(rows.find('\n') + 1);
    json.push_back(max_step_json(studies.back()));
  }
  const OutputLock lock(output_dir);
  write_file_atomically(output_dir / "max_step.csv", csv);
  write_file_atomically(output_dir / "max_step.json", json.dump(2) + "\n");
  write_file_atomically(output_dir / "max_step.html", max_step_html(studies));
  for (const MaxStepStudy& study : studies) {
    render::write_png(output_dir / ("max_step_" + study.scene_name + ".png"),
                      work_precision_image(max_step_plot(study)));
  }
  if (!flags.quiet) {
    std::fputs(csv.c_str(), stdout);
    std::printf("wrote %s\n", output_dir.string().c_str());
  }
  return kDone;
}

int stability(const StabilityArguments& args, const GlobalFlags& flags) {
  const std::vector<SuiteCase> cases = load_suite_cases(
      args.scenes.empty() ? std::vector<std::string>{kDefaultScenes} : args.scenes);
  const std::filesystem::path output_dir = args.output_dir.empty()
                                               ? std::filesystem::path("out/stability")
                                               : std::filesystem::path(args.output_dir);
  check_output_dir(output_dir);
  if (args.max_step) return max_step(args, cases, output_dir, flags);
  if (!args.ks.empty()) throw BadInput("--ks: only with --max-step (the ladder it bisects at)");
  if (args.tolerance_given) throw BadInput("--tolerance: only with --max-step");

  SuiteOptions options;
  options.threads = worker_threads(args.threads);
  {
    // Every case's runs, the dearest `threads` at once; a failed run's lead-up is written.
    std::vector<RunFootprint> runs;
    for (const SuiteCase& c : cases) {
      for (const RunFootprint& run : footprints(c.scene, suite_runs(args))) runs.push_back(run);
    }
    check_resources(suite_need(runs, options.threads), flags.limits(output_dir), "this suite");
  }
  options.progress = flags.progress();
  options.output_dir = std::filesystem::absolute(output_dir);  // printed in render hints
  // run_suite checks every run before it creates the directory.
  const SuiteResult result = run_suite(cases, suite_runs(args), options);
  const OutputLock lock(output_dir);
  write_file_atomically(output_dir / "stability.csv", suite_csv(result));
  write_file_atomically(output_dir / "stability.json", suite_json(result).dump(2) + "\n");
  write_file_atomically(output_dir / "stability.html", suite_html(result));
  if (!flags.quiet) {
    std::fputs(suite_table(result).c_str(), stdout);
    std::printf("wrote %s\n", output_dir.string().c_str());
  }
  // The verdicts are the result: a run that blew up is a finding, not an error.
  return kDone;
}

}  // namespace

Command add_stability(CLI::App& app, GlobalFlags& flags) {
  auto args = std::make_shared<StabilityArguments>();
  CLI::App* cmd = app.add_subcommand(
      "stability", "Run hard cases with every solver and integrator and give each a verdict");
  cmd->add_option("scenes", args->scenes,
                  "Scene files or directories of them (default scenes/hard)");
  cmd->add_option("--solvers", args->solvers,
                  "Runs, comma-separated: SOLVER[:KEY=VALUE]... (default: mycloth's four "
                  "integrators, implicit_euler at one step per frame, both Bullet paths)");
  add_output_flag(cmd, args->output_dir, "Output directory (default out/stability)");
  add_threads_flag(cmd, args->threads);
  cmd->add_flag("--max-step", args->max_step,
                "Instead: the largest stable step of each run on each case, by bisection, "
                "beside the explicit bound");
  cmd->add_option("--ks", args->ks,
                  "With --max-step: a ladder of ks (N/m), each case searched at each, for "
                  "the plot of max stable step against ks")
      ->delimiter(',')
      ->check(number_in(1e-6, 1e12));
  cmd->add_option("--tolerance", args->tolerance,
                  "With --max-step: stop bisecting when unstable/stable <= 1 + this")
      ->check(number_in(1e-4, 1.0));
  add_quiet_flag(cmd, flags, "No progress bar or table");
  add_resource_flags(cmd, flags);
  return {cmd, [args, cmd, &flags] {
            args->tolerance_given = cmd->count("--tolerance") > 0;
            return stability(*args, flags);
          }};
}

}  // namespace clothcmp::cli
