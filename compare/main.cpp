// clothcmp: validate a cloth solver against Bullet on the same scene.
//
// Exit codes: 0 success; 2 bad input (flags, scene file, paths), nothing written;
// 3 a run stopped on numerical trouble (its outputs up to that point are written).
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "compare/compare.h"
#include "compare/pictures.h"
#include "compare/render.h"
#include "compare/report.h"
#include "compare/progress.h"
#include "compare/run.h"
#include "compare/solvers.h"
#include "core/model.h"
#include "core/run_files.h"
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

// Flags shared by `compare` and `render`: what the pictures look like.
struct PictureArguments {
  std::vector<std::int64_t> frames;
  std::string shading = "phong";
  std::string texture;
  bool heatmap = false;
  bool animation = false;
  bool no_pictures = false;
  std::array<int, 2> panel_size = {640, 480};

  void add_to(CLI::App* command) {
    command->add_option("--frames", frames, "Frames drawn side by side (default: first, middle, last)");
    command->add_option("--shading", shading, "normals, phong, texture or wireframe")
        ->capture_default_str();
    command->add_option("--texture", texture, "PNG for --shading texture (default: a checker)")
        ->check(CLI::ExistingFile);
    command->add_flag("--heatmap", heatmap, "Colour vertices by their distance to the other run (mm scale)");
    command->add_flag("--animation", animation, "Also animation.mp4 of every frame (PNG frames without ffmpeg)");
    command->add_option("--panel-size", panel_size, "Panel width and height in pixels")
        ->check(CLI::Range(16, 4096))
        ->capture_default_str();
  }

  // Throws std::invalid_argument for a bad shading name.
  clothcmp::PictureOptions options(bool progress) const {
    clothcmp::PictureOptions out;
    out.render.shading = clothcmp::render::parse_shading(shading);
    out.render.texture = texture;
    out.render.panel_width = panel_size[0];
    out.render.panel_height = panel_size[1];
    out.frames = frames;
    out.heatmap = heatmap;
    out.animation = animation;
    out.progress = progress;
    return out;
  }
};

struct CompareArguments {
  std::string scene;
  std::string output_dir;
  std::vector<std::string> solvers = {"mycloth", "bullet-classic", "bullet-deformable"};
  std::vector<std::string> runs;
  int threads = 0;
  PictureArguments pictures;
};

int compare(const CompareArguments& args, bool quiet) {
  using namespace clothcmp;
  SceneDef scene;
  Model model;
  std::vector<SampledRun> runs;
  const bool progress = !quiet && ProgressBar::terminal();
  std::filesystem::path output_dir =
      args.output_dir.empty() ? default_output_dir(args.scene, "compare")
                              : std::filesystem::path(args.output_dir);
  PictureOptions picture_options;
  const int threads =
      args.threads > 0 ? args.threads : static_cast<int>(std::thread::hardware_concurrency());
  try {
    picture_options = args.pictures.options(progress);
    scene = load_scene(args.scene);
    if (picture_options.frames.empty()) picture_options.frames = scene.compare.picture_frames;
    model = build_model(scene);
    if (args.runs.empty()) {
      if (args.solvers.size() < 2) throw std::invalid_argument("--solvers: expected at least two solvers");
      runs = run_solvers(scene, model, args.solvers, threads, progress);
    } else {
      if (args.runs.size() < 2) throw std::invalid_argument("--runs: expected at least two run directories");
      for (const std::string& dir : args.runs) runs.push_back(load_run(dir, model));
    }
  } catch (const std::exception& error) {
    return bad_input(error.what());
  }

  const std::vector<PairSeries> pairs = compare_runs(model, runs, threads);
  try {
    std::filesystem::create_directories(output_dir);
    write_file_atomically(output_dir / "metrics.csv", metrics_csv(pairs));
    write_file_atomically(output_dir / "summary.json",
                          compare_summary(scene, model, runs, pairs).dump(2) + "\n");
    std::vector<ReportImage> images;
    if (!args.pictures.no_pictures) images = draw_pictures(model, runs, picture_options, output_dir);
    write_file_atomically(output_dir / "report.html", report_html(scene, model, runs, pairs, images));
  } catch (const std::exception& failure) {
    std::cerr << "clothcmp: error: " << failure.what() << '\n';
    return 1;
  }
  if (!quiet) std::printf("%s\nwrote %s\n", summary_table(runs, pairs).c_str(), output_dir.string().c_str());
  int status = 0;
  for (const SampledRun& run : runs) {
    const Failure& f = run.record.failure;
    if (!f.failed) continue;
    std::fprintf(stderr, "clothcmp: %s stopped at t = %.6f s: vertex %d: %s\n",
                 run.record.solver.c_str(), f.time, f.vertex, f.reason.c_str());
    status = kRunFailed;
  }
  return status;
}

struct RenderArguments {
  std::vector<std::string> runs;
  std::string scene;
  std::string output_dir;
  PictureArguments pictures;
};

// The scene a saved run came from, as its summary.json names it.
std::string scene_of_run(const std::filesystem::path& run_dir) {
  std::ifstream file(run_dir / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(file, nullptr, false);
  if (summary.is_discarded() || !summary.is_object() || !summary.contains("scene") ||
      !summary["scene"].is_string()) {
    throw std::invalid_argument((run_dir / "summary.json").string() +
                                ": expected a clothcmp run summary naming its scene");
  }
  return summary["scene"].get<std::string>();
}

int render(const RenderArguments& args, bool quiet) {
  using namespace clothcmp;
  const bool progress = !quiet && ProgressBar::terminal();
  std::vector<SampledRun> runs;
  Model model;
  PictureOptions picture_options;
  std::filesystem::path output_dir = args.output_dir.empty()
                                         ? std::filesystem::path(args.runs.front()) / "render"
                                         : std::filesystem::path(args.output_dir);
  try {
    picture_options = args.pictures.options(progress);
    const SceneDef scene = load_scene(args.scene.empty() ? scene_of_run(args.runs.front()) : args.scene);
    model = build_model(scene);
    if (picture_options.frames.empty()) picture_options.frames = scene.compare.picture_frames;
    for (const std::string& dir : args.runs) runs.push_back(load_run(dir, model));
  } catch (const std::exception& error) {
    return bad_input(error.what());
  }
  try {
    std::filesystem::create_directories(output_dir);
    const std::vector<ReportImage> images = draw_pictures(model, runs, picture_options, output_dir);
    if (!quiet) std::printf("drew %zu pictures into %s\n", images.size(), output_dir.string().c_str());
  } catch (const std::exception& failure) {
    std::cerr << "clothcmp: error: " << failure.what() << '\n';
    return 1;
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

  CompareArguments compare_args;
  CLI::App* compare_cmd =
      app.add_subcommand("compare", "Run several solvers on a scene (or read saved runs) and compare them");
  compare_cmd->add_option("scene", compare_args.scene, "Scene JSON file")->required();
  compare_cmd->add_option("-o,--output", compare_args.output_dir,
                          "Output directory (default out/<scene>/compare)");
  compare_cmd->add_option("--solvers", compare_args.solvers,
                          "Solvers to run, the first is the one the others are compared with")
      ->delimiter(',')
      ->capture_default_str();
  compare_cmd->add_option("--runs", compare_args.runs,
                          "Compare run directories written by `clothcmp run` instead of simulating")
      ->delimiter(',');
  compare_cmd->add_option("--threads", compare_args.threads,
                          "Solvers run at once (default: one per core)")
      ->check(CLI::PositiveNumber);
  compare_args.pictures.add_to(compare_cmd);
  compare_cmd->add_flag("--no-pictures", compare_args.pictures.no_pictures, "Skip the pictures");
  compare_cmd->add_flag("-q,--quiet", quiet, "No progress bar or table");

  RenderArguments render_args;
  CLI::App* render_cmd = app.add_subcommand("render", "Draw saved runs side by side again, without simulating");
  render_cmd->add_option("runs", render_args.runs, "Run directories written by `clothcmp run`")->required();
  render_cmd->add_option("--scene", render_args.scene, "Scene file (default: the one the first run names)");
  render_cmd->add_option("-o,--output", render_args.output_dir, "Output directory (default RUN_DIR/render)");
  render_args.pictures.add_to(render_cmd);
  render_cmd->add_flag("-q,--quiet", quiet, "No progress bar");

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
  if (compare_cmd->parsed()) return compare(compare_args, quiet);
  if (render_cmd->parsed()) return render(render_args, quiet);
  return bad_input("expected a subcommand");
}
