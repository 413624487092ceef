// `clothcmp sweep SCENE`: speed against error. Runs a grid of configurations (or writes it
// as a plan for GNU parallel, or collects a plan's run directories), then writes
// sweep.csv, sweep.json, sweep.html and sweep.png and prints a verdict.
#include <cstdio>
#include <memory>

#include "compare/cli/command.h"
#include "compare/cli/usage_errors.h"
#include "compare/draw/image.h"
#include "compare/run/parallel.h"
#include "compare/sweep/plan.h"
#include "compare/sweep/sweep.h"
#include "core/run_files.h"

namespace clothcmp::cli {
namespace {

struct SweepArguments {
  std::string scene;
  std::string output_dir;
  std::vector<std::string> solvers;
  std::vector<int> steps;
  int reference_factor = 0;
  int repeats = 0;
  int threads = 0;
  double error = 0.0;  // in the measure's unit
  std::string measure;
  std::string plan;
  std::vector<std::string> collect;
  bool matched = false;
  bool no_matched = false;
};

std::filesystem::path own_binary() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path("clothcmp") : self;
}

int sweep(const SweepArguments& args, const GlobalFlags& flags) {
  if (!args.plan.empty() && !args.collect.empty()) {
    throw BadInput("--plan and --collect: give one of them (plan first, then collect)");
  }
  const SweepScene scene = load_sweep_scene(args.scene);
  SweepSettings settings = settings_from_section(scene);
  if (!args.solvers.empty()) settings.families = solvers_flag_runs(args.solvers);
  if (!args.steps.empty()) settings.steps = args.steps;
  if (args.reference_factor > 0) settings.reference_factor = args.reference_factor;
  if (args.repeats > 0) settings.repeats = args.repeats;
  if (args.error > 0) settings.error = args.error;
  if (!args.measure.empty()) {
    settings.measure = parse_measure(args.measure, "--measure");
    settings.measure_given = true;
  }
  if (args.matched && args.no_matched) throw BadInput("--matched and --no-matched: give one");
  if (args.matched) settings.matched = true;
  if (args.no_matched) settings.matched = false;
  if (!args.collect.empty()) settings.repeats = 1;

  const std::filesystem::path output_dir = args.output_dir.empty()
                                               ? default_output_dir(args.scene, "sweep")
                                               : std::filesystem::path(args.output_dir);
  check_output_dir(output_dir);
  const int threads = worker_threads(args.threads);
  if (args.plan.empty() && args.collect.empty()) {
    // Before the grid builds its models: each family's runs one at a time per thread,
    // its reference's frames kept for the errors of the others.
    std::vector<RunSpec> families = settings.families;
    if (families.empty()) {
      for (const std::string& text : default_sweep_families())
        families.push_back(parse_run_spec(text, "default families"));
    }
    check_resources(
        runs_need(footprints(scene.scene, families), threads, false, true, 0, 16ull << 20),
        flags.limits(output_dir), "this sweep");
  }
  const SweepGrid grid = make_grid(scene.scene, settings);

  if (!args.plan.empty()) {
    const std::filesystem::path plan_file(args.plan);
    std::error_code error;
    if (std::filesystem::is_directory(plan_file, error)) {
      throw BadInput("--plan: " + args.plan + ": expected a file name, got a directory");
    }
    const std::filesystem::path dir = std::filesystem::absolute(output_dir);
    // The plan's `run` lines read this copy (the loader ignores its `sweep` section). The
    // plan is made first: a path or label it refuses leaves nothing written.
    const std::string plan =
        plan_text(own_binary().string(), dir / "scene.json", grid, dir / "runs", "-o");
    const OutputLock lock(output_dir);
    write_file_atomically(dir / "scene.json", scene.text);
    write_file_atomically(plan_file, plan);
    if (!flags.quiet) {
      std::printf(
          "wrote %s: %zu runs (GNU parallel: parallel < %s), then\n  clothcmp sweep %s --collect "
          "%s (with the same grid flags)\n",
          args.plan.c_str(), grid.runs.size(), args.plan.c_str(), args.scene.c_str(),
          (dir / "runs").string().c_str());
    }
    return kDone;
  }

  std::vector<RunOutcome> outcomes;
  if (args.collect.empty()) {
    outcomes = run_sweep(scene.scene, grid, settings.repeats, threads, flags.progress());
  } else {
    std::vector<std::filesystem::path> dirs(args.collect.begin(), args.collect.end());
    outcomes = collect_sweep(scene.scene, grid, dirs);
  }
  const SweepResult result = assemble_sweep(scene, grid, settings, outcomes,
                                            *grid.prepared.front().model, !args.collect.empty());

  const OutputLock lock(output_dir);
  write_file_atomically(output_dir / "sweep.csv", sweep_csv(result));
  write_file_atomically(output_dir / "sweep.json", sweep_json(result).dump(2) + "\n");
  write_file_atomically(output_dir / "sweep.html", sweep_html(result));
  render::write_png(output_dir / "sweep.png", sweep_image(result));
  if (!flags.quiet) {
    std::printf("%swrote %s\n", sweep_table(result).c_str(), output_dir.string().c_str());
  } else {
    for (const SameModel& same : result.same) {
      std::printf("same model: %s\n", same_model_text(result, same).c_str());
    }
    for (const SweepTwin& twin : result.twins)
      std::printf("twin: %s\n", twin_summary(result, twin).c_str());
    std::printf("%s\n", result.verdict.text.c_str());
  }
  return kDone;
}

}  // namespace

Command add_sweep(CLI::App& app, GlobalFlags& flags) {
  auto args = std::make_shared<SweepArguments>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Speed against error: a grid of steps per solver, a work-precision plot, a verdict");
  cmd->add_option("scene", args->scene, "Scene JSON file (may hold a `sweep` section)")->required();
  add_output_flag(cmd, args->output_dir, "Output directory (default out/<scene>/sweep)");
  cmd->add_option("--solvers", args->solvers,
                  "Families, comma-separated, each SOLVER[:KEY=VALUE]...; a step option given as "
                  "a list is its ladder, e.g. mycloth:integrator=xpbd:steps_per_frame=[2,4,8]. "
                  "Default: the scene's sweep.runs, else every mycloth integrator, "
                  "bullet-classic at 4 and 16 iterations, bullet-deformable");
  cmd->add_option("--steps", args->steps,
                  "Ladder of steps per frame for families that give none, e.g. 1,2,4,8 "
                  "(default: mycloth 1..64, Bullet 5..40, doubling)")
      ->delimiter(',')
      ->check(whole_number(1, 1000000));
  cmd->add_option("--reference-factor", args->reference_factor,
                  "Reference = this x the finest steps per frame of each ladder (default 8)")
      ->check(whole_number(2, 1000));
  cmd->add_option("--repeats", args->repeats, "Timed runs per configuration, median (default 3)")
      ->check(whole_number(1, 1000));
  add_threads_flag(cmd, args->threads);
  cmd->add_option("--error", args->error,
                  "The verdict's error threshold in the measure's unit: mm, or percentage points "
                  "for drape_last (default: the smallest round value both mycloth and Bullet "
                  "reach)")
      ->check(positive_number());
  cmd->add_option("--measure", args->measure,
                  "Error the verdict and front use: rms_mean (default), rms_last, chamfer_last, "
                  "centre_height, drape_last, rms_fall, rms_impact, rms_settling or rms_rest. "
                  "Given, the verdict keeps it; otherwise, when rms_mean does not qualify both "
                  "a mycloth and a Bullet family, it may switch to a fold-insensitive one "
                  "(centre_height, drape_last, chamfer_last)");
  cmd->add_option("--plan", args->plan,
                  "Write the runs as shell lines to FILE (for `parallel < FILE`) instead of "
                  "running them; they write DIR/runs/LABEL");
  cmd->add_option("--collect", args->collect,
                  "Read the run directories of a plan (DIR/runs or single runs) instead of "
                  "simulating")
      ->delimiter(',');
  add_matched_flags(cmd, args->matched, args->no_matched,
                    "Beside each bullet-deformable family, mycloth running its model over the "
                    "same ladder (mycloth-matched, as compare --matched): the same errors, the "
                    "costs of the same work, and a reference finer by --reference-factor that "
                    "is Bullet's too. The default whenever there is a bullet-deformable family; "
                    "given, there must be one",
                    "No mycloth-matched family: bullet-deformable keeps its own reference");
  add_quiet_flag(cmd, flags, "No progress bar or tables; only the verdict");
  add_resource_flags(cmd, flags);
  return {cmd, [args, &flags] { return sweep(*args, flags); }};
}

}  // namespace clothcmp::cli
