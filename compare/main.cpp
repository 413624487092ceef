// clothcmp: validate a cloth solver against Bullet on the same scene.
//
// Exit codes: 0 success; 2 bad input (flags, scene file, paths), nothing written;
// 3 a run stopped on numerical trouble (its outputs up to that point are written).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "compare/progress.h"
#include "compare/run.h"
#include "compare/solvers.h"
#include "core/model.h"
#include "core/scene.h"

namespace {

constexpr int kBadInput = 2;
constexpr int kRunFailed = 3;

int bad_input(const std::string& message) {
  std::cerr << "clothcmp: error: " << message << '\n';
  return kBadInput;
}

std::filesystem::path default_output_dir(const std::string& scene_path, const std::string& solver) {
  return std::filesystem::path("out") / std::filesystem::path(scene_path).stem() / solver;
}

struct RunArguments {
  std::string scene;
  std::string output_dir;
  std::string solver = "mycloth";
  std::vector<std::string> frames;
  bool obj_sequence = false;
};

int run(const RunArguments& args, bool quiet) {
  using namespace clothcmp;
  SceneDef scene;
  Model model;
  std::unique_ptr<Solver> solver;
  RunCommandOptions options;
  try {
    scene = load_scene(args.scene);
    model = build_model(scene);
    solver = make_solver(args.solver, model, scene);
    steps_per_output_frame(scene, model, *solver);
    options.frames = parse_frame_selection(args.frames, model.frame_count);
  } catch (const std::exception& error) {
    return bad_input(error.what());
  }
  options.solver = args.solver;
  options.output_dir =
      args.output_dir.empty() ? default_output_dir(args.scene, args.solver)
                               : std::filesystem::path(args.output_dir);
  options.obj_sequence = args.obj_sequence;
  options.progress = !quiet && ProgressBar::terminal();

  std::error_code error;
  if (std::filesystem::exists(options.output_dir, error) &&
      !std::filesystem::is_directory(options.output_dir, error)) {
    return bad_input(options.output_dir.string() + ": expected a directory for the outputs");
  }
  RunRecord record;
  try {
    record = run_command(scene, model, *solver, options);
  } catch (const std::exception& failure) {
    std::cerr << "clothcmp: error: " << failure.what() << '\n';
    return 1;
  }
  if (!quiet) {
    const FrameSample& last = record.samples.back();
    std::printf("%s: %lld steps, %.3f s simulated, %.2f s wall (%.1f us/step); final kinetic %.3g J, "
                "max penetration %.3g m, max strain %.3g\nwrote %s\n",
                record.solver.c_str(), static_cast<long long>(record.steps), last.time,
                record.wall_seconds,
                record.steps ? 1e6 * record.wall_seconds / record.steps : 0.0,
                last.energies.kinetic, last.figures.max_penetration, last.figures.max_strain,
                options.output_dir.string().c_str());
  }
  if (record.failure.failed) {
    std::fprintf(stderr,
                 "clothcmp: %s stopped at t = %.6f s (step %lld): vertex %d: %s\n",
                 record.solver.c_str(), record.failure.time,
                 static_cast<long long>(record.steps), record.failure.vertex,
                 record.failure.reason.c_str());
    return kRunFailed;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"clothcmp: validate a cloth solver against Bullet on the same scene"};
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "No progress bars or summaries");

  RunArguments run_args;
  CLI::App* run_cmd = app.add_subcommand("run", "Simulate a scene with one solver and write its outputs");
  run_cmd->add_option("scene", run_args.scene, "Scene JSON file")->required();
  run_cmd->add_option("-o,--output", run_args.output_dir,
                      "Output directory (default out/<scene>/<solver>)");
  std::string solver_help = "Solver:";
  for (const std::string& name : clothcmp::solver_names()) solver_help += " " + name;
  run_cmd->add_option("--solver", run_args.solver, solver_help);
  run_cmd->add_option("--frames", run_args.frames,
                      "Frames stored in states.bin: all (default), last, or frame numbers");
  run_cmd->add_flag("--obj-sequence", run_args.obj_sequence, "Also write obj/frame_NNNN.obj for every frame");
  run_cmd->add_flag("-q,--quiet", quiet, "No progress bar or summary");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    return app.exit(help);
  } catch (const CLI::ParseError& error) {
    return bad_input(error.what());
  }
  if (run_cmd->parsed()) return run(run_args, quiet);
  return bad_input("expected a subcommand");
}
