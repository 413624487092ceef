// `clothcmp compare SCENE [--solvers SPEC,...] | [--runs DIR,...]`: several runs of one
// scene side by side, the first the one the others are compared with.
#include <cstdio>
#include <memory>
#include <thread>

#include "compare/cli/command.h"
#include "compare/cli/picture_flags.h"
#include "compare/compare.h"
#include "compare/report.h"
#include "core/run_files.h"

namespace clothcmp::cli {
namespace {

const std::vector<std::string> kDefaultRuns = {"mycloth", "bullet-classic", "bullet-deformable"};

struct CompareArguments {
  std::string scene;
  std::string output_dir;
  std::vector<std::string> solvers;
  std::vector<std::string> runs;
  int threads = 0;
  PictureFlags pictures;
};

int compare(const CompareArguments& args, const GlobalFlags& flags) {
  const bool progress = flags.progress();
  const std::filesystem::path output_dir = args.output_dir.empty()
                                               ? default_output_dir(args.scene, "compare")
                                               : std::filesystem::path(args.output_dir);
  const int threads =
      args.threads > 0 ? args.threads : static_cast<int>(std::thread::hardware_concurrency());
  PictureOptions picture_options = args.pictures.options(progress);
  const SceneDef scene = load_scene(args.scene);
  if (picture_options.frames.empty()) picture_options.frames = scene.compare.picture_frames;
  check_output_dir(output_dir);

  std::vector<SampledRun> runs;
  std::shared_ptr<const Model> model;
  if (args.runs.empty()) {
    const std::vector<PreparedRun> prepared =
        prepare_runs(requested_runs(args.solvers, scene, kDefaultRuns), scene);
    if (prepared.size() < 2) throw BadInput("--solvers: expected at least two runs");
    check_comparable(prepared);
    model = prepared.front().model;
    runs = run_solvers(prepared, threads, progress);
  } else {
    if (args.runs.size() < 2) throw BadInput("--runs: expected at least two run directories");
    model = std::make_shared<const Model>(build_model(scene));
    for (const std::string& dir : args.runs) runs.push_back(load_run(dir, *model));
  }

  const std::vector<PairSeries> pairs = compare_runs(*model, runs, threads);
  std::filesystem::create_directories(output_dir);
  write_file_atomically(output_dir / "metrics.csv", metrics_csv(pairs));
  write_file_atomically(output_dir / "summary.json",
                        compare_summary(scene, *model, runs, pairs).dump(2) + "\n");
  std::vector<ReportImage> images;
  if (!args.pictures.no_pictures) images = draw_pictures(*model, runs, picture_options, output_dir);
  write_file_atomically(output_dir / "report.html",
                        report_html(scene, *model, runs, pairs, images));
  if (!flags.quiet) {
    std::printf("%s\nwrote %s\n", summary_table(runs, pairs).c_str(), output_dir.string().c_str());
  }
  int status = kDone;
  for (const SampledRun& run : runs) {
    const Failure& f = run.record.failure;
    if (!f.failed) continue;
    std::fprintf(stderr, "clothcmp: %s stopped at t = %.6f s: vertex %d: %s\n",
                 run.record.label.c_str(), f.time, f.vertex, f.reason.c_str());
    status = kRunFailed;
  }
  return status;
}

}  // namespace

Command add_compare(CLI::App& app, GlobalFlags& flags) {
  auto args = std::make_shared<CompareArguments>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Run several solvers on a scene (or read saved runs) and compare them");
  cmd->add_option("scene", args->scene, "Scene JSON file")->required();
  cmd->add_option("-o,--output", args->output_dir,
                  "Output directory (default out/<scene>/compare)");
  cmd->add_option("--solvers", args->solvers,
                  "Runs, comma-separated, each SOLVER[:KEY=VALUE]... (see `clothcmp solvers`); "
                  "the first is the one the others are compared with. Default: the scene's "
                  "compare.runs, else mycloth,bullet-classic,bullet-deformable");
  cmd->add_option("--runs", args->runs,
                  "Compare run directories written by `clothcmp run` instead of simulating")
      ->delimiter(',');
  cmd->add_option("--threads", args->threads, "Runs at once (default: one per core)")
      ->check(CLI::PositiveNumber);
  args->pictures.add_to(cmd);
  cmd->add_flag("--no-pictures", args->pictures.no_pictures, "Skip the pictures");
  cmd->add_flag("-q,--quiet", flags.quiet, "No progress bar or table");
  return {cmd, [args, &flags] { return compare(*args, flags); }};
}

}  // namespace clothcmp::cli
