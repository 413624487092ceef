// `clothcmp run SCENE [--solver SPEC]`: one run, written to its run directory.
#include <cstdio>
#include <memory>

#include "compare/cli/command.h"
#include "compare/run/run.h"

namespace clothcmp::cli {
namespace {

struct RunArguments {
  std::string scene;
  std::string output_dir;
  std::string solver = "mycloth";
  std::vector<std::string> frames;
  bool obj_sequence = false;
};

int run(const RunArguments& args, const GlobalFlags& flags) {
  const SceneDef scene = load_scene(args.scene);
  const RunSpec spec = parse_run_spec(args.solver, "--solver");
  {
    // Before the model is built: a grid too large for the machine is refused here.
    const FrameSelection wanted = parse_frame_selection(args.frames, scene.frame_count());
    const std::int64_t frames = std::int64_t{scene.frame_count()} + 1;
    const std::int64_t stored =
        wanted.all
            ? frames
            : std::min<std::int64_t>(
                  frames, static_cast<std::int64_t>(wanted.frames.size()) + (wanted.last ? 1 : 0));
    const std::filesystem::path where = args.output_dir.empty()
                                            ? default_output_dir(args.scene, "")
                                            : std::filesystem::path(args.output_dir);
    check_resources(run_need(footprints(scene, {spec}).front(), stored, args.obj_sequence),
                    flags.limits(where), "this run");
  }
  const PreparedRun prepared = prepare_run(spec, scene);
  const std::unique_ptr<Solver> solver = make_solver(prepared);
  steps_per_output_frame(prepared.scene, *prepared.model, *solver);
  RunCommandOptions options;
  options.frames = parse_frame_selection(args.frames, prepared.model->frame_count);
  options.output_dir = args.output_dir.empty() ? default_output_dir(args.scene, prepared.label())
                                               : std::filesystem::path(args.output_dir);
  options.obj_sequence = args.obj_sequence;
  options.progress = flags.progress();
  check_output_dir(options.output_dir);

  const OutputLock lock(options.output_dir);
  const RunRecord record = run_command(prepared, *solver, options);
  if (!flags.quiet) {
    const FrameSample& last = record.samples.back();
    std::printf(
        "%s: %lld steps, %.3f s simulated, %.2f s wall (%.1f us/step); final kinetic %.3g J, "
        "max penetration %.3g mm, max strain %.3g %%\nwrote %s\n",
        record.label.c_str(), static_cast<long long>(record.steps), last.time, record.wall_seconds,
        record.steps ? 1e6 * record.wall_seconds / record.steps : 0.0, last.energies.kinetic,
        1e3 * last.figures.max_penetration, 100.0 * last.figures.max_strain,
        options.output_dir.string().c_str());
  }
  for (const std::string& line : notice_lines(record)) {
    std::fprintf(stderr, "clothcmp: %s\n", line.c_str());
  }
  if (record.failure.failed) {
    std::fprintf(stderr, "clothcmp: %s\n", failure_line(record).c_str());
    return kRunFailed;
  }
  return kDone;
}

}  // namespace

Command add_run(CLI::App& app, GlobalFlags& flags) {
  auto args = std::make_shared<RunArguments>();
  CLI::App* cmd = app.add_subcommand("run", "Simulate a scene with one run and write its outputs");
  cmd->add_option("scene", args->scene, "Scene JSON file")->required();
  add_output_flag(cmd, args->output_dir, "Output directory (default out/<scene>/<label>)");
  cmd->add_option("--solver", args->solver,
                  "The run: SOLVER[:KEY=VALUE]... (see `clothcmp solvers`), e.g. "
                  "mycloth:integrator=xpbd")
      ->capture_default_str();
  cmd->add_option("--frames", args->frames,
                  "Frames stored in states.bin: all (default), last, or frame numbers");
  cmd->add_flag("--obj-sequence", args->obj_sequence,
                "Also write obj/frame_NNNN.obj for every frame");
  add_quiet_flag(cmd, flags, "No progress bar or summary");
  add_resource_flags(cmd, flags);
  return {cmd, [args, &flags] { return run(*args, flags); }};
}

}  // namespace clothcmp::cli
