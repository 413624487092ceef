// `clothcmp compare SCENE [--solvers SPEC,...] | [--runs DIR,...]`: several runs of one
// scene side by side, the first the one the others are compared with.
#include <cstdio>
#include <memory>
#include <optional>

#include "compare/cli/command.h"
#include "compare/cli/picture_flags.h"
#include "compare/comparison/compare.h"
#include "compare/verdict/matched.h"
#include "compare/run/parallel.h"
#include "compare/verdict/refinement.h"
#include "compare/comparison/report.h"
#include "compare/comparison/warnings.h"
#include "core/run_files.h"

namespace clothcmp::cli {
namespace {

// What compare writes beside metrics.csv: pictures, report, summaries (a generous bound).
constexpr std::uint64_t kCompareOutputBytes = 64ull << 20;

// A run's refinement levels: none with --no-refine, else its own refine=N or the command's.
int refinement_levels(const RunSpec& spec, int levels, bool no_refine) {
  return no_refine ? 0 : spec.refine >= 0 ? spec.refine : levels;
}

// The runs a comparison will simulate, as the estimate sees them: each requested run, its
// refinements (the same cloth, more steps) and --matched's runs.
ResourceNeed compare_need(const SceneDef& scene, const std::vector<RunSpec>& requested, int levels,
                          bool no_refine, bool matched, int threads) {
  std::vector<RunSpec> specs;
  for (const RunSpec& spec : requested) {
    const int refine = refinement_levels(spec, levels, no_refine);
    for (int level = 0; level <= refine; ++level) specs.push_back(spec);
  }
  if (matched) {
    for (const RunSpec& spec : matched_specs(levels)) {
      const int refine = refinement_levels(spec, levels, no_refine);
      for (int level = 0; level <= refine; ++level) specs.push_back(spec);
    }
  }
  const std::vector<RunFootprint> runs = footprints(scene, specs);
  // metrics.csv: a row of about 2 kB per frame and pair.
  const std::uint64_t per_run = static_cast<std::uint64_t>(scene.frame_count() + 1) * 2048;
  return runs_need(runs, threads, true, true, per_run, kCompareOutputBytes);
}

struct CompareArguments {
  std::string scene;
  std::string output_dir;
  std::vector<std::string> solvers;
  std::vector<std::string> runs;
  int threads = 0;
  int refine = -1;  // -1: the scene's compare.refine
  bool no_refine = false;
  bool matched = false;
  PictureFlags pictures;
};

int compare(const CompareArguments& args, const GlobalFlags& flags) {
  const bool progress = flags.progress();
  const std::filesystem::path output_dir = args.output_dir.empty()
                                               ? default_output_dir(args.scene, "compare")
                                               : std::filesystem::path(args.output_dir);
  const int threads = worker_threads(args.threads);
  PictureOptions picture_options = args.pictures.options(progress);
  const SceneDef scene = load_scene(args.scene);
  if (picture_options.frames.empty()) picture_options.frames = scene.compare.picture_frames;
  // Who chose the frames drawn, for the message when one is not a frame of the runs.
  const std::string frames_source =
      args.pictures.frames.empty() ? "the scene's compare.frames" : "--frames";
  check_output_dir(output_dir);

  std::vector<SampledRun> runs;
  std::shared_ptr<const Model> model;
  std::vector<RunRefinement> refinement;
  MatchedReport matched;
  std::vector<RunRecord> failed_elsewhere;  // refinement and matched runs that failed
  std::optional<OutputLock> lock;           // taken once the input has been checked
  const ResourceLimits limits = flags.limits(output_dir);
  if (args.runs.empty()) {
    const std::vector<RunSpec> requested = requested_runs(args.solvers, scene);
    const int levels = args.no_refine ? 0 : args.refine >= 0 ? args.refine : scene.compare.refine;
    check_resources(compare_need(scene, requested, levels, args.no_refine, args.matched, threads),
                    limits, "this comparison");
    std::vector<PreparedRun> prepared = prepare_runs(requested, scene);
    if (prepared.size() < 2) throw BadInput("--solvers: expected at least two runs");
    const std::size_t compared = prepared.size();
    if (args.no_refine) {
      for (PreparedRun& run : prepared) run.spec.refine = 0;
    }
    std::size_t bullet = compared;  // the deformable run --matched is measured against
    if (args.matched) {
      for (std::size_t i = 0; i < compared && bullet == compared; ++i) {
        if (prepared[i].spec.solver == "bullet-deformable") bullet = i;
      }
      if (bullet == compared) {
        throw BadInput("--matched: expected a bullet-deformable run among the runs compared");
      }
      std::vector<RunSpec> specs;
      for (const PreparedRun& run : prepared) specs.push_back(run.spec);
      for (RunSpec& spec : matched_specs(levels)) specs.push_back(std::move(spec));
      prepared = prepare_runs(specs, scene);  // checks the labels are unique
    }
    check_comparable(prepared);
    model = prepared.front().model;
    if (!args.pictures.no_pictures) {
      check_picture_frames(model->frame_count, picture_options.frames, frames_source);
    }
    const RefinementPlan plan = plan_refinement(std::move(prepared), levels);
    lock.emplace(output_dir);
    std::vector<SampledRun> all = run_solvers(plan.runs, threads, progress);
    refinement = measure_refinement(plan, all, threads);
    if (plan.runs.size() == plan.compared) refinement.clear();  // nothing was refined
    if (args.matched) {
      std::vector<SampledRun> against = {all[bullet]};
      against.insert(against.end(), all.begin() + compared, all.begin() + plan.compared);
      matched = matched_report(compare_runs(*against.front().model, against, threads), refinement);
    }
    for (std::size_t k = compared; k < all.size(); ++k) {
      if (all[k].record.failure.failed) failed_elsewhere.push_back(all[k].record);
    }
    all.resize(compared);  // the runs compared come first
    runs = std::move(all);
  } else {
    if (args.runs.size() < 2) throw BadInput("--runs: expected at least two run directories");
    check_resources(saved_runs_need(scene, args.runs.size(), threads, kCompareOutputBytes), limits,
                    "this comparison");
    model = std::make_shared<const Model>(build_model(scene));
    for (const std::string& dir : args.runs) runs.push_back(load_run(dir, *model));
    if (!args.pictures.no_pictures) {
      check_picture_frames(runs, picture_options.frames, frames_source);
    }
    lock.emplace(output_dir);
  }

  const std::vector<PairSeries> pairs = compare_runs(*model, runs, threads);
  write_file_atomically(output_dir / "metrics.csv", metrics_csv(pairs));
  nlohmann::json summary = compare_summary(scene, *model, runs, pairs);
  if (!refinement.empty()) {
    write_file_atomically(output_dir / "refinement.csv", metrics_csv(refinement_pairs(refinement)));
    summary["refinement"] = refinement_json(refinement, pairs);
  }
  if (args.matched) summary["matched"] = matched_json(matched);
  const std::vector<std::string> warnings = comparison_warnings(scene, runs);
  summary["warnings"] = warnings;
  write_file_atomically(output_dir / "summary.json", summary.dump(2) + "\n");
  std::vector<ReportImage> images;
  if (!args.pictures.no_pictures) images = draw_pictures(*model, runs, picture_options, output_dir);
  write_file_atomically(output_dir / "report.html",
                        report_html(scene, *model, runs, pairs, images,
                                    warnings_html(warnings) + verdict_html(refinement, pairs) +
                                        matched_html(matched)));
  if (!flags.quiet) {
    const std::string verdict = verdict_table(refinement, pairs) + matched_table(matched);
    std::string notes;
    for (const std::string& w : warnings) notes += "warning: " + w + "\n";
    if (!args.runs.empty()) {
      notes +=
          "note: saved runs have no error bars (compare simulates and refines them when "
          "given --solvers instead of --runs)\n";
    }
    std::printf("%s\n%s%s%s%swrote %s\n", summary_table(runs, pairs).c_str(), verdict.c_str(),
                verdict.empty() ? "" : "\n", notes.c_str(), notes.empty() ? "" : "\n",
                output_dir.string().c_str());
  }
  // Every run simulated counts, its refinements and matched runs too: a failure at a
  // smaller step is numerical trouble the error bars cannot hide.
  std::vector<const RunRecord*> failed;
  for (const SampledRun& run : runs) {
    if (run.record.failure.failed) failed.push_back(&run.record);
  }
  for (const RunRecord& record : failed_elsewhere) failed.push_back(&record);
  for (const RunRecord* record : failed) {
    std::fprintf(stderr, "clothcmp: %s\n", failure_line(*record).c_str());
  }
  return failed.empty() ? kDone : kRunFailed;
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
  cmd->add_option("--threads", args->threads, "Runs at once (default and at most: one per core)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--refine", args->refine,
                  "Error bars: rerun each run with its step halved, quartered... N times "
                  "(default: the scene's compare.refine, else 0; a run's refine=N wins)")
      ->check(CLI::Range(0, kMaxRefineLevels));
  cmd->add_flag("--no-refine", args->no_refine, "No step refinement, no error bars");
  cmd->add_flag("--matched", args->matched,
                "Also run mycloth with the model of the bullet-deformable run (symplectic Euler, "
                "its drag, no cap) and with one CS184 term at a time switched back on");
  args->pictures.add_to(cmd);
  cmd->add_flag("--no-pictures", args->pictures.no_pictures, "Skip the pictures");
  cmd->add_flag("-q,--quiet", flags.quiet, "No progress bar or table");
  add_resource_flags(cmd, flags);
  return {cmd, [args, &flags] { return compare(*args, flags); }};
}

}  // namespace clothcmp::cli
