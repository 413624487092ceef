// `clothcmp regress [SCENES...]`: reruns each scene's RunSpecs and checks every figure
// against its baseline (tests/baselines/<scene>/), each by its tolerance class; exits 1
// naming what moved, with a picture of it and a page of plots. `--update` rewrites the
// baselines and says what changed (-q: in one line per scene); `--junit FILE` writes one testcase
// per scene and figure (docs/regress.md).
#include <cstdio>
#include <memory>

#include "compare/cli/command.h"
#include "compare/regress/failure_report.h"
#include "compare/regress/regress.h"
#include "compare/run/parallel.h"

namespace clothcmp::cli {
namespace {

namespace fs = std::filesystem;

struct RegressArguments {
  std::vector<std::string> scenes;
  std::string baselines = "tests/baselines";
  bool update = false;
  bool remeasure = false;
  std::vector<std::string> spread_from;
  std::string tolerance = "exact";
  std::string junit;
  std::string output_dir = "out/regress";
  int threads = 0;
};

const std::vector<std::string> kCanonicalScenes = {"scenes/drape_sphere.json",
                                                   "scenes/drape_plane.json"};

ToleranceClass parse_tolerance(const std::string& text) {
  for (ToleranceClass c :
       {ToleranceClass::exact, ToleranceClass::tight, ToleranceClass::measured}) {
    if (text == tolerance_class_name(c)) return c;
  }
  throw BadInput("--tolerance: expected exact, tight or measured, got \"" + text + "\"");
}

// The request of the flags, checked in the order the messages are given.
RegressRequest regress_request(const RegressArguments& args, const GlobalFlags& flags) {
  RegressRequest request;
  request.strictest = parse_tolerance(args.tolerance);
  if (!args.update && !args.spread_from.empty()) {
    throw BadInput("--spread-from: only with --update (it sets the bands a baseline keeps)");
  }
  if (args.remeasure && !args.update) {
    throw BadInput("--remeasure: only with --update (it drops the spreads a baseline kept)");
  }
  if (args.update && args.tolerance != "exact") {
    throw BadInput("--tolerance: not with --update (an update checks nothing)");
  }
  request.scenes =
      regress_scenes(scene_files(args.scenes.empty() ? kCanonicalScenes : args.scenes, "regress"));
  request.output_dir = args.output_dir;
  check_output_dir(request.output_dir);
  if (!args.junit.empty() && fs::is_directory(args.junit)) {
    throw BadInput("--junit: " + args.junit + " is a directory; expected a file name");
  }
  request.baselines = args.baselines;
  if (request.baselines.empty() ||
      (fs::exists(request.baselines) && !fs::is_directory(request.baselines))) {
    throw BadInput("--baselines: " + request.baselines.string() + " is not a directory");
  }
  request.limits = flags.limits(request.output_dir);
  request.threads = worker_threads(args.threads);
  request.update = args.update;
  request.remeasure = args.remeasure;
  request.spread_from.assign(args.spread_from.begin(), args.spread_from.end());
  request.junit = args.junit;
  request.progress = flags.progress();
  return request;
}

// A scene as soon as it is done: what its update changed (with -q in one line), or its
// failures, one line per figure, with the notes first.
void print_scene(const RegressSceneOutcome& scene, bool update, bool quiet) {
  if (update) {
    if (quiet) {
      std::printf("%s\n", scene.summary.c_str());
    } else {
      for (const std::string& line : scene.changes) std::printf("%s\n", line.c_str());
    }
    return;
  }
  for (const std::string& line : failure_report(scene.check)) std::printf("%s\n", line.c_str());
}

// After every scene: the pictures and the page written of the failures, and what failed
// in each scene in one line.
void print_failure_files(const RegressOutcome& outcome) {
  for (const RegressSceneOutcome& scene : outcome.scenes) {
    for (const fs::path& picture : scene.check.pictures) {
      std::printf("%s: picture of the first frame out of band: %s\n", scene.name.c_str(),
                  picture.string().c_str());
    }
  }
  if (!outcome.failures_page.empty()) {
    std::printf("regress: each failed figure against its band: %s\n",
                outcome.failures_page.string().c_str());
  }
  for (const RegressSceneOutcome& scene : outcome.scenes) {
    const std::string summary = failure_summary(scene.check);
    if (!summary.empty()) std::printf("%s\n", summary.c_str());
  }
}

int regress(const RegressArguments& args, const GlobalFlags& flags) {
  RegressRequest request = regress_request(args, flags);
  request.on_note = [](const std::string& note) {
    std::fprintf(stderr, "clothcmp: note: %s\n", note.c_str());
  };
  request.on_scene = [&args, &flags](const RegressSceneOutcome& scene) {
    print_scene(scene, args.update, flags.quiet);
  };
  const RegressOutcome outcome = run_regress(request);

  const std::size_t scenes = request.scenes.size();
  if (args.update) {
    if (!flags.quiet) {
      std::printf("regress: wrote %zu baseline%s in %s (commit %s%s)\n", scenes,
                  scenes == 1 ? "" : "s", request.baselines.string().c_str(),
                  outcome.commit.commit.substr(0, 12).c_str(),
                  outcome.commit.dirty ? ", uncommitted changes" : "");
    }
    return kDone;
  }
  const std::string skipped = outcome.unchecked > 0
                                  ? " (" + std::to_string(outcome.unchecked) +
                                        " report-only or not checked at --tolerance " +
                                        args.tolerance + ")"
                                  : "";
  if (outcome.failures > 0) {
    print_failure_files(outcome);
    std::printf("regress: %zu of %zu checks failed in %zu of %zu scenes%s\n", outcome.failures,
                outcome.checked, outcome.failed_scenes, scenes, skipped.c_str());
    return kFailed;
  }
  if (!flags.quiet) {
    std::printf("regress: %zu scene%s, %zu checks passed%s\n", scenes, scenes == 1 ? "" : "s",
                outcome.checked, skipped.c_str());
  }
  return kDone;
}

}  // namespace

Command add_regress(CLI::App& app, GlobalFlags& flags) {
  auto args = std::make_shared<RegressArguments>();
  CLI::App* cmd = app.add_subcommand(
      "regress", "Rerun scenes and check every figure against its stored baseline");
  cmd->add_option("scenes", args->scenes,
                  "Scene files or directories of them (default scenes/drape_sphere.json "
                  "scenes/drape_plane.json)");
  cmd->add_option("--baselines", args->baselines,
                  "Directory of baselines, one per scene name (default tests/baselines)");
  cmd->add_flag("--update", args->update,
                "Rewrite the baselines from this run and print what changed (needs a commit)");
  cmd->add_option("--spread-from", args->spread_from,
                  "With --update: baselines made by other builds (e.g. build/clothcmp-float), "
                  "whose differences set the measured bands");
  cmd->add_flag("--remeasure", args->remeasure,
                "With --update: drop the stored spreads; the bands come from --spread-from only");
  cmd->add_option("--tolerance", args->tolerance,
                  "The strictest class checked: exact (all), tight, or measured (what holds "
                  "across builds)");
  cmd->add_option("--junit", args->junit,
                  "Also write JUnit XML: one testcase per scene and figure");
  add_output_flag(cmd, args->output_dir, "Where pictures of failures go (default out/regress)");
  add_threads_flag(cmd, args->threads);
  add_quiet_flag(cmd, flags,
                 "No progress bar; print only failures; with --update one line per scene");
  add_resource_flags(cmd, flags);
  return {cmd, [args, &flags] { return regress(*args, flags); }};
}

}  // namespace clothcmp::cli
