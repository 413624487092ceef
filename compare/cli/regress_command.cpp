// `clothcmp regress [SCENES...]`: reruns each scene's RunSpecs and checks every figure
// against its baseline (tests/baselines/<scene>/), each by its tolerance class; exits 1
// naming what moved, with a picture of it. `--update` rewrites the baselines and says what
// changed; `--junit FILE` writes one testcase per scene and figure (docs/regress.md).
#include <cstdio>
#include <memory>

#include "compare/regress/baseline.h"
#include "compare/cli/command.h"
#include "compare/run/parallel.h"
#include "compare/run/program.h"
#include "compare/regress/regress.h"
#include "core/run_files.h"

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

// The commit a new baseline records: HEAD of the work tree holding `dir`, and whether
// tracked files differ from it. Throws BadInput when there is no commit to record.
Provenance commit_of(const fs::path& dir) {
  fs::path where = fs::absolute(dir);
  while (!where.empty() && !fs::is_directory(where) && where != where.parent_path()) {
    where = where.parent_path();
  }
  const fs::path git = find_program("git");
  const std::string refuse = "--update: " + dir.string() +
                             " is not in a git work tree with a commit; a baseline records the "
                             "commit that made it, so commit first";
  if (git.empty()) throw BadInput(refuse + " (git is not installed)");
  const std::optional<std::string> head =
      program_output(git, {"-C", where.string(), "rev-parse", "--verify", "HEAD"});
  if (!head || head->size() < 40) throw BadInput(refuse);
  Provenance p;
  p.commit = head->substr(0, 40);
  const std::optional<std::string> status =
      program_output(git, {"-C", where.string(), "status", "--porcelain", "--untracked-files=no"});
  p.dirty = !status || !status->empty();
  return p;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

int regress(const RegressArguments& args, const GlobalFlags& flags) {
  const ToleranceClass strictest = parse_tolerance(args.tolerance);
  if (!args.update && !args.spread_from.empty()) {
    throw BadInput("--spread-from: only with --update (it sets the bands a baseline keeps)");
  }
  if (args.remeasure && !args.update) {
    throw BadInput("--remeasure: only with --update (it drops the spreads a baseline kept)");
  }
  if (args.update && args.tolerance != "exact") {
    throw BadInput("--tolerance: not with --update (an update checks nothing)");
  }
  const std::vector<std::string> files =
      scene_files(args.scenes.empty() ? kCanonicalScenes : args.scenes, "regress");
  std::vector<std::string> names;
  for (const std::string& file : files) {
    const std::string name = fs::path(file).stem().string();
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      throw BadInput(file + ": a second scene named \"" + name +
                     "\"; a baseline is kept per scene name, so give scenes distinct names");
    }
    names.push_back(name);
  }
  const fs::path baselines = args.baselines;
  const fs::path output_dir = args.output_dir;
  check_output_dir(output_dir);
  if (!args.junit.empty() && fs::is_directory(args.junit)) {
    throw BadInput("--junit: " + args.junit + " is a directory; expected a file name");
  }
  if (baselines.empty() || (fs::exists(baselines) && !fs::is_directory(baselines))) {
    throw BadInput("--baselines: " + baselines.string() + " is not a directory");
  }

  // Everything that can be refused is refused before anything is simulated.
  Provenance commit;
  std::vector<RegressResult> stored(files.size());
  std::vector<bool> has_stored(files.size(), false);
  std::vector<std::vector<RegressResult>> spreads(files.size());
  const ResourceLimits limits = flags.limits(output_dir);
  const int threads = worker_threads(args.threads);
  for (std::size_t i = 0; i < files.size(); ++i) {
    const SceneDef scene = load_scene(files[i]);
    std::vector<RunSpec> specs = scene.compare.runs;
    if (specs.empty()) specs = default_runs("regress's default runs");
    check_resources(runs_need(footprints(scene, specs), threads, true, true, 0, 64ull << 20),
                    limits, files[i] + ": checking it");
    const fs::path dir = baseline_dir(baselines, names[i]);
    if (!args.update) {
      stored[i] = read_baseline(dir);
      has_stored[i] = true;
      continue;
    }
    if (fs::exists(dir / "baseline.json")) {
      // An update is how a damaged baseline is replaced: say so, and write a new one.
      try {
        stored[i] = read_baseline(dir);
        has_stored[i] = true;
      } catch (const BadInput& error) {
        std::fprintf(stderr, "clothcmp: note: replacing an unreadable baseline: %s\n",
                     error.what());
      }
    }
    for (const std::string& other : args.spread_from) {
      spreads[i].push_back(read_baseline(baseline_dir(other, names[i])));
    }
  }
  if (args.update) commit = commit_of(baselines);

  MeasureOptions measure;
  measure.threads = threads;
  measure.progress = flags.progress();
  std::vector<SceneCheck> checks;
  std::size_t failures = 0, checked = 0, unchecked = 0;
  std::vector<std::string> failed_scenes;
  for (std::size_t i = 0; i < files.size(); ++i) {
    MeasuredScene now = measure_scene(files[i], measure);
    if (args.update) {
      RegressResult& result = now.result;
      result.provenance.commit = commit.commit;
      result.provenance.dirty = commit.dirty;
      result.provenance.date = utc_now();
      if (has_stored[i] && !args.remeasure) keep_spread(result, stored[i]);
      for (const RegressResult& other : spreads[i]) add_spread(result, other);
      const std::vector<std::string> lines =
          has_stored[i] ? update_changes(stored[i], result)
                        : std::vector<std::string>{names[i] + ": new baseline"};
      write_baseline(baseline_dir(baselines, names[i]), result);
      if (!flags.quiet) {
        for (const std::string& line : lines) std::printf("%s\n", line.c_str());
      }
      continue;
    }
    SceneCheck check = check_against_baseline(stored[i], now.result, strictest);
    for (const FigureCheck& c : check.checks) (c.checked ? checked : unchecked) += 1;
    if (check.failures() > 0) {
      failures += check.failures();
      failed_scenes.push_back(names[i]);
      check.pictures = write_failure_pictures(check, stored[i], now, output_dir);
      for (const std::string& note : check.notes)
        std::printf("%s: note: %s\n", names[i].c_str(), note.c_str());
      for (const std::string& line : failure_lines(check)) std::printf("%s\n", line.c_str());
      for (const fs::path& picture : check.pictures) {
        std::printf("%s: picture of the first frame out of band: %s\n", names[i].c_str(),
                    picture.string().c_str());
      }
    }
    checks.push_back(std::move(check));
  }
  if (args.update) {
    if (!flags.quiet) {
      std::printf("regress: wrote %zu baseline%s in %s (commit %s%s)\n", files.size(),
                  files.size() == 1 ? "" : "s", baselines.string().c_str(),
                  commit.commit.substr(0, 12).c_str(), commit.dirty ? ", uncommitted changes" : "");
    }
    return kDone;
  }
  if (!args.junit.empty()) write_file_atomically(args.junit, junit_xml(checks));
  const std::string skipped = unchecked > 0 ? " (" + std::to_string(unchecked) +
                                                  " report-only or not checked at --tolerance " +
                                                  args.tolerance + ")"
                                            : "";
  if (failures > 0) {
    std::printf("regress: %zu of %zu checks failed in %zu of %zu scenes%s\n", failures, checked,
                failed_scenes.size(), files.size(), skipped.c_str());
    return kFailed;
  }
  if (!flags.quiet) {
    std::printf("regress: %zu scene%s, %zu checks passed%s\n", files.size(),
                files.size() == 1 ? "" : "s", checked, skipped.c_str());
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
  cmd->add_option("-o,--output", args->output_dir,
                  "Where pictures of failures go (default out/regress)");
  cmd->add_option("--threads", args->threads, "Runs at once (default and at most: one per core)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("-q,--quiet", flags.quiet, "No progress bar; print only failures");
  add_resource_flags(cmd, flags);
  return {cmd, [args, &flags] { return regress(*args, flags); }};
}

}  // namespace clothcmp::cli
