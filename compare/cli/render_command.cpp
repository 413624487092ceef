// `clothcmp render RUN_DIR...`: draws saved runs side by side again, without simulating;
// with --forensics, a failed run's lead-up to its failure (compare/stability/forensics_picture.h).
#include <cstdio>
#include <memory>

#include "compare/cli/command.h"
#include "compare/cli/picture_flags.h"
#include "compare/cli/usage_errors.h"
#include "compare/comparison/compare.h"
#include "compare/run/run_dir.h"
#include "compare/stability/forensics_picture.h"
#include "core/bounded_file.h"
#include "core/json_input.h"

namespace clothcmp::cli {
namespace {

struct RenderArguments {
  std::vector<std::string> runs;
  std::string scene;
  std::string output_dir;
  PictureFlags pictures;
  bool forensics = false;
  int count = 6;  // states drawn with --forensics
};

// Where a run's scene is: summary.json's "scene" is relative to the run directory (older
// runs wrote it relative to the directory `run` was started in, tried second).
std::string scene_path_of(const std::filesystem::path& run_dir, const std::string& stored) {
  const std::filesystem::path path(stored);
  if (path.is_absolute()) return stored;
  std::error_code error;
  const std::filesystem::path beside = run_dir / path;
  if (std::filesystem::is_regular_file(beside, error)) return beside.lexically_normal().string();
  return stored;
}

// The scene file `summary` names, read as untrusted input: a regular file of at most
// kMaxSceneBytes. The summary may name any file, so a message names it and never shows
// what it holds; --scene FILE, a file the user chose, gives the scene loader's own reasons.
SceneDef named_scene(const std::string& path, const RunSummary& summary) {
  const JsonInput input(summary.file);
  std::string text;
  try {
    text = read_regular_file(path, kMaxSceneBytes, "a scene");
  } catch (const BadInput& error) {
    input.fail_with("/scene", "the scene it names: " + printable(error.what()));
  }
  try {
    return parse_scene(text, path);
  } catch (const BadInput&) {
    input.fail_with("/scene", "the scene it names, " + printable(path) +
                                  ", is not a scene clothcmp reads (what it holds is not shown; "
                                  "give it with --scene to see why)");
  }
}

// The scene of the first run (its summary `first`), with that run's scene overrides,
// unless --scene names one.
SceneDef scene_of(const RenderArguments& args, const RunSummary& first) {
  if (!args.scene.empty()) return load_scene(args.scene);
  first.require({SummaryKey::scene});
  const SceneDef scene = named_scene(scene_path_of(args.runs.front(), first.scene), first);
  RunSpec spec;
  spec.origin = first.file;
  spec.scene_patch = first.scene_overrides;
  return scene_with_overrides(scene, spec, first.has(SummaryKey::label) ? first.label : "run");
}

// --forensics: forensics.png, the run's last states before its failure side by side.
int render_forensics(const RenderArguments& args, const std::filesystem::path& output_dir,
                     const GlobalFlags& flags) {
  if (args.runs.size() != 1) {
    throw BadInput("--forensics draws one run directory, got " + std::to_string(args.runs.size()));
  }
  if (!args.pictures.frames.empty() || args.pictures.heatmap || args.pictures.animation) {
    throw BadInput(
        "--forensics draws the states of forensics.bin: --frames, --heatmap and "
        "--animation do not apply");
  }
  ForensicsPictureOptions options;
  options.render = args.pictures.options(false).render;
  options.count = args.count;
  const RunSummary summary = read_run_summary(args.runs.front());
  const Model model = build_model(scene_of(args, summary));
  const Forensics forensics = read_forensics(args.runs.front(), summary, model);
  check_output_dir(output_dir);
  const OutputLock lock(output_dir);
  const std::filesystem::path png = draw_forensics(model, forensics, options, output_dir);
  if (!flags.quiet) {
    std::printf("drew %zu of the %zu states up to the failure (%s, step %lld) into %s\n",
                forensics_picks(forensics.states.size(), options.count).size(),
                forensics.states.size(), forensics.failure.rule.c_str(),
                static_cast<long long>(forensics.failure.step), png.string().c_str());
  }
  return kDone;
}

int render(const RenderArguments& args, const GlobalFlags& flags) {
  const std::filesystem::path output_dir = args.output_dir.empty()
                                               ? std::filesystem::path(args.runs.front()) / "render"
                                               : std::filesystem::path(args.output_dir);
  // The forensics picture puts --count states side by side, the others one panel a run.
  check_resources(pictures_need(args.pictures.footprint(
                      args.forensics ? static_cast<std::size_t>(args.count) : args.runs.size())),
                  flags.limits(output_dir), "drawing the pictures");
  if (args.forensics) return render_forensics(args, output_dir, flags);
  PictureOptions picture_options = args.pictures.options(flags.progress());
  std::vector<RunSummary> summaries;  // each read once
  for (const std::string& dir : args.runs) summaries.push_back(read_run_summary(dir));
  const SceneDef scene = scene_of(args, summaries.front());
  const Model model = build_model(scene);
  if (picture_options.frames.empty()) picture_options.frames = scene.compare.picture_frames;
  std::vector<SampledRun> runs;
  for (std::size_t k = 0; k < args.runs.size(); ++k) {
    runs.push_back(load_run(args.runs[k], summaries[k], model));
  }
  check_picture_frames(runs, picture_options.frames,
                       args.pictures.frames.empty() ? "the scene's compare.frames" : "--frames");
  check_output_dir(output_dir);
  const OutputLock lock(output_dir);
  FileSet files;
  const std::vector<ReportImage> images =
      draw_pictures(model, runs, picture_options, output_dir, files);
  files.commit();
  if (!flags.quiet)
    std::printf("drew %zu pictures into %s\n", images.size(), output_dir.string().c_str());
  return kDone;
}

}  // namespace

Command add_render(CLI::App& app, GlobalFlags& flags) {
  auto args = std::make_shared<RenderArguments>();
  CLI::App* cmd =
      app.add_subcommand("render", "Draw saved runs side by side again, without simulating");
  cmd->add_option("runs", args->runs, "Run directories written by `clothcmp run`")->required();
  cmd->add_option("--scene", args->scene, "Scene file (default: the one the first run names)");
  add_output_flag(cmd, args->output_dir, "Output directory (default RUN_DIR/render)");
  args->pictures.add_to(cmd);
  CLI::Option* forensics = cmd->add_flag(
      "--forensics", args->forensics,
      "Draw a failed run's last states before its failure side by side (forensics.png)");
  cmd->add_option("--count", args->count, "With --forensics: how many states to draw")
      ->check(whole_number(1, 64))
      ->needs(forensics)
      ->capture_default_str();
  add_quiet_flag(cmd, flags, "No progress bar");
  add_memory_flag(cmd, flags);
  return {cmd, [args, &flags] { return render(*args, flags); }};
}

}  // namespace clothcmp::cli
