// `clothcmp compare SCENE [--solvers SPEC,...] | [--runs DIR,...]`: several runs of one
// scene side by side, the first the one the others are compared with.
#include <cstdio>
#include <memory>

#include "compare/cli/command.h"
#include "compare/cli/picture_flags.h"
#include "compare/cli/usage_errors.h"
#include "compare/run/parallel.h"
#include "compare/verdict/compare_scene.h"

namespace clothcmp::cli {
namespace {

struct CompareArguments {
  std::string scene;
  std::string output_dir;
  std::vector<std::string> solvers;
  std::vector<std::string> runs;
  int threads = 0;
  int refine = -1;  // -1: the scene's compare.refine
  bool no_refine = false;
  bool matched = false;
  bool no_matched = false;
  bool no_twin = false;
  PictureFlags pictures;
};

int compare(const CompareArguments& args, const GlobalFlags& flags) {
  CompareRequest request;
  request.progress = flags.progress();
  request.output_dir = args.output_dir.empty() ? default_output_dir(args.scene, "compare")
                                               : std::filesystem::path(args.output_dir);
  request.threads = worker_threads(args.threads);
  request.picture_options = args.pictures.options(request.progress);
  request.pictures = !args.pictures.no_pictures;
  request.scene = load_scene(args.scene);
  check_output_dir(request.output_dir);
  request.limits = flags.limits(request.output_dir);
  if (args.runs.empty()) request.runs = requested_runs(args.solvers, request.scene);
  if (request.pictures) {
    // Drawn after the runs, their solvers gone: a peak of its own.
    ResourceNeed need = pictures_need(
        args.pictures.footprint(args.runs.empty() ? request.runs.size() : args.runs.size()));
    need.remedy += ", or --no-pictures";
    check_resources(need, request.limits, "drawing the pictures");
  }
  request.saved_runs.assign(args.runs.begin(), args.runs.end());
  request.refine = args.refine;
  request.no_refine = args.no_refine;
  request.matched = args.matched;
  request.no_matched = args.no_matched;
  request.no_twin = args.no_twin;

  const CompareOutcome outcome = compare_scene(request);
  if (!flags.quiet) std::fputs(outcome.text.c_str(), stdout);
  for (const std::string& failure : outcome.failures) {
    std::fprintf(stderr, "clothcmp: %s\n", failure.c_str());
  }
  return outcome.failures.empty() ? kDone : kRunFailed;
}

}  // namespace

Command add_compare(CLI::App& app, GlobalFlags& flags) {
  auto args = std::make_shared<CompareArguments>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Run several solvers on a scene (or read saved runs) and compare them");
  cmd->add_option("scene", args->scene, "Scene JSON file")->required();
  add_output_flag(cmd, args->output_dir, "Output directory (default out/<scene>/compare)");
  cmd->add_option("--solvers", args->solvers,
                  "Runs, comma-separated, each SOLVER[:KEY=VALUE]... (see `clothcmp solvers`); "
                  "the first is the one the others are compared with. Default: the scene's "
                  "compare.runs, else mycloth,bullet-classic,bullet-deformable");
  cmd->add_option("--runs", args->runs,
                  "Compare run directories written by `clothcmp run` instead of simulating")
      ->delimiter(',');
  add_threads_flag(cmd, args->threads);
  cmd->add_option("--refine", args->refine,
                  "Error bars: rerun each run with its step halved, quartered... N times "
                  "(default: the scene's compare.refine, else 2; a run's refine=N wins)")
      ->check(whole_number(0, kMaxRefineLevels));
  cmd->add_flag("--no-refine", args->no_refine, "No step refinement, no error bars");
  add_matched_flags(cmd, args->matched, args->no_matched,
                    "Require the matched runs: mycloth with the model of the bullet-deformable "
                    "run (symplectic Euler, its drag, no cap) and with one CS184 term at a time "
                    "switched back on (default: whenever a bullet-deformable run is compared)",
                    "No matched runs: no decomposition of the gap, and bullet-deformable "
                    "refines itself");
  cmd->add_flag("--no-twin", args->no_twin,
                "bullet-deformable's error bar from its own refinement instead of its twin "
                "(the matched run, the same discrete model at a fraction of the cost)");
  args->pictures.add_to(cmd);
  cmd->add_flag("--no-pictures", args->pictures.no_pictures, "Skip the pictures");
  add_quiet_flag(cmd, flags, "No progress bar or table");
  add_resource_flags(cmd, flags);
  return {cmd, [args, &flags] { return compare(*args, flags); }};
}

}  // namespace clothcmp::cli
