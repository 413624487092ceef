#include "compare/verdict/compare_scene.h"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <utility>

#include "compare/comparison/pictures.h"
#include "compare/comparison/report.h"
#include "compare/comparison/warnings.h"
#include "compare/run/output_dir.h"
#include "compare/run/run.h"
#include "compare/run/solvers.h"
#include "compare/verdict/headline.h"
#include "compare/verdict/verdict_tables.h"
#include "core/file_set.h"
#include "core/run_files.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;

// What compare writes beside metrics.csv: pictures, report, summaries (a generous bound).
constexpr std::uint64_t kCompareOutputBytes = 64ull << 20;

// A run's refinement levels: none with no_refine, else its own refine=N or the command's.
int refinement_levels(const RunSpec& spec, int levels, bool no_refine) {
  return no_refine ? 0 : spec.refine >= 0 ? spec.refine : levels;
}

// The levels of runs that do not set their own: --refine, else the scene's.
int default_levels(const CompareRequest& request) {
  return request.no_refine     ? 0
         : request.refine >= 0 ? request.refine
                               : request.scene.compare.refine;
}

bool is_bullet_deformable(const RunSpec& spec) { return spec.solver == "bullet-deformable"; }

// Whether the matched runs go with this comparison (asked for, or a bullet-deformable run
// is compared and they were not refused).
bool with_matched(const CompareRequest& request) {
  if (request.no_matched || !request.saved_runs.empty()) return false;
  return request.matched ||
         std::any_of(request.runs.begin(), request.runs.end(), is_bullet_deformable);
}

// The twin's levels when it refines in place of the bullet-deformable run `spec`: two at
// least (an observed order), 0 when the twin does not apply.
int twin_levels(const CompareRequest& request, const RunSpec& spec, int levels) {
  if (!with_matched(request) || request.no_twin || !is_bullet_deformable(spec)) return 0;
  const int own = refinement_levels(spec, levels, request.no_refine);
  return own == 0 ? 0 : std::max(own, 2);
}

// The runs a comparison will simulate, as the estimate sees them: each requested run, its
// refinements (the same cloth, more steps) and the matched runs.
ResourceNeed compare_need(const CompareRequest& request, int levels) {
  std::vector<RunSpec> specs;
  const auto add = [&specs](const RunSpec& spec, int refine) {
    for (int level = 0; level <= refine; ++level) specs.push_back(spec);
  };
  int matched_levels = levels;
  for (const RunSpec& spec : request.runs) {
    const int twin = twin_levels(request, spec, levels);
    if (twin > 0) matched_levels = twin;
    add(spec, twin > 0 ? 0 : refinement_levels(spec, levels, request.no_refine));
  }
  if (with_matched(request)) {
    for (const RunSpec& spec : matched_specs(matched_levels)) {
      add(spec, refinement_levels(spec, matched_levels, request.no_refine));
    }
  }
  const std::vector<RunFootprint> runs = footprints(request.scene, specs);
  // metrics.csv: a row of about 2 kB per frame and pair.
  const std::uint64_t per_run = static_cast<std::uint64_t>(request.scene.frame_count() + 1) * 2048;
  return runs_need(runs, request.threads, true, true, per_run, kCompareOutputBytes);
}

// The pictures drawn: the request's options, the scene's frames when it names none.
PictureOptions picture_options(const CompareRequest& request) {
  PictureOptions options = request.picture_options;
  if (options.frames.empty()) options.frames = request.scene.compare.picture_frames;
  return options;
}

// Who chose the frames drawn, for the message when one is not a frame of the runs.
std::string frames_source(const CompareRequest& request) {
  return request.picture_options.frames.empty() ? "the scene's compare.frames" : "--frames";
}

// The runs a simulated comparison prepares: the requested ones, then the matched ones.
struct PreparedComparison {
  std::vector<PreparedRun> runs;
  std::size_t compared = 0;  // runs[0, compared) are the runs compared
  bool matched = false;      // runs[compared] is mycloth-matched, then its term runs
  std::size_t bullet = 0;    // with `matched`: the bullet-deformable run it is measured against
  bool twin = false;         // the matched run refines in place of runs[bullet]
};

// The matched runs at the Bullet run's step and on its scene variant, so that the twin
// is the same discrete model.
std::vector<RunSpec> matched_like(const PreparedRun& bullet, int levels) {
  std::vector<RunSpec> specs = matched_specs(levels);
  const nlohmann::json& steps = bullet.options.at(bullet.entry->steps_option);
  for (RunSpec& spec : specs) {
    spec.options.emplace_back("steps_per_frame", steps);
    spec.scene_patch = bullet.spec.scene_patch;
  }
  return specs;
}

PreparedComparison prepare_comparison(const CompareRequest& request, int levels) {
  PreparedComparison out;
  out.runs = prepare_runs(request.runs, request.scene);
  if (out.runs.size() < 2) throw BadInput("--solvers: expected at least two runs");
  out.compared = out.runs.size();
  if (request.no_refine) {
    for (PreparedRun& run : out.runs) run.spec.refine = 0;
  }
  if (!with_matched(request)) return out;
  out.bullet = out.compared;
  for (std::size_t i = 0; i < out.compared && out.bullet == out.compared; ++i) {
    if (is_bullet_deformable(out.runs[i].spec)) out.bullet = i;
  }
  if (out.bullet == out.compared) {
    throw BadInput("--matched: expected a bullet-deformable run among the runs compared");
  }
  out.matched = true;
  int matched_levels = levels;
  if (const int twin = twin_levels(request, out.runs[out.bullet].spec, levels); twin > 0) {
    out.twin = true;
    matched_levels = twin;
    out.runs[out.bullet].spec.refine = 0;  // the twin's refinement stands in for Bullet's
  }
  std::vector<RunSpec> specs;
  for (const PreparedRun& run : out.runs) specs.push_back(run.spec);
  for (RunSpec& spec : matched_like(out.runs[out.bullet], matched_levels)) {
    specs.push_back(std::move(spec));
  }
  out.runs = prepare_runs(specs, request.scene);  // checks the labels are unique
  return out;
}

// Bad names in the scene's compare.tolerance are bad input, found before any run or lock:
// the figures are those of the model's colliders.
void check_tolerances(const CompareRequest& request, const Model& model) {
  const StateMetrics layout = state_metrics(model, StateView{model.initial_positions, {}});
  check_tolerance_names(request.scene, metrics_columns(layout));
}

// The twin of the Bullet run: its refinement is the matched run's, where the matched run
// follows it (pairs.front(): Bullet against the matched run).
void adopt_twin(std::vector<RunRefinement>& refinement, const std::string& bullet,
                const std::string& twin, const PairSeries& twin_gap) {
  const RunRefinement* source = nullptr;
  for (const RunRefinement& run : refinement) {
    if (run.label == twin) source = &run;
  }
  for (RunRefinement& run : refinement) {
    if (run.label != bullet || source == nullptr) continue;
    run.twin = twin;
    run.levels = source->levels;
    run.steps = source->steps;
    run.expected_order = source->expected_order;
    run.failure = source->failure;
    run.twin_gap = twin_gap;
  }
}

// Simulates the runs, their refinements and the matched runs, and measures the error bars
// and the matched report.
void simulate(const CompareRequest& request, std::optional<OutputLock>& lock, CompareOutcome& out) {
  const int levels = default_levels(request);
  check_resources(compare_need(request, levels), request.limits, "this comparison");
  PreparedComparison prepared = prepare_comparison(request, levels);
  const std::size_t compared = prepared.compared;
  check_comparable(prepared.runs);
  out.model = prepared.runs.front().model;
  check_tolerances(request, *out.model);
  if (request.pictures) {
    check_picture_frames(out.model->frame_count, picture_options(request).frames,
                         frames_source(request));
  }
  const RefinementPlan plan = plan_refinement(std::move(prepared.runs), levels);
  lock.emplace(request.output_dir);  // the input is checked
  std::vector<SampledRun> all = run_solvers(plan.runs, request.threads, request.progress);
  out.refinement = measure_refinement(plan, all, request.threads);
  if (plan.runs.size() == plan.compared) out.refinement.clear();  // nothing was refined
  if (prepared.matched) {
    std::vector<SampledRun> against = {all[prepared.bullet]};
    against.insert(against.end(), all.begin() + compared, all.begin() + plan.compared);
    const std::vector<PairSeries> pairs =
        compare_runs(*against.front().model, against, request.threads);
    if (prepared.twin && !out.refinement.empty()) {
      adopt_twin(out.refinement, against[0].record.label, against[1].record.label, pairs.front());
    }
    out.matched = matched_report(pairs, out.refinement);
  }
  // Every run simulated counts: the compared ones first, then refinements and matched runs.
  for (const SampledRun& run : all) {
    if (run.record.failure.failed) out.failures.push_back(failure_line(run.record));
  }
  all.resize(compared);  // the runs compared come first
  out.runs = std::move(all);
}

// Reads the saved runs back.
void read_saved_runs(const CompareRequest& request, std::optional<OutputLock>& lock,
                     CompareOutcome& out) {
  if (request.saved_runs.size() < 2) {
    throw BadInput("--runs: expected at least two run directories");
  }
  for (const fs::path& dir : request.saved_runs) {
    std::error_code error;  // an output directory not there yet is none of the runs
    if (fs::equivalent(dir, request.output_dir, error)) {
      throw BadInput("-o " + request.output_dir.string() + ": is the run directory " +
                     dir.string() +
                     " given to --runs, whose summary.json the comparison would replace; "
                     "expected another output directory");
    }
  }
  check_resources(saved_runs_need(request.scene, request.saved_runs.size(), request.threads,
                                  kCompareOutputBytes),
                  request.limits, "this comparison");
  out.model = std::make_shared<const Model>(build_model(request.scene));
  check_tolerances(request, *out.model);
  for (const fs::path& dir : request.saved_runs) out.runs.push_back(load_run(dir, *out.model));
  if (request.pictures) {
    check_picture_frames(out.runs, picture_options(request).frames, frames_source(request));
  }
  lock.emplace(request.output_dir);  // the input is checked
  for (const SampledRun& run : out.runs) {
    if (run.record.failure.failed) out.failures.push_back(failure_line(run.record));
  }
}

VerdictSources sources(const CompareOutcome& out) { return {out.refinement, &out.tolerances}; }

std::vector<PairHeadline> headlines(const CompareRequest& request, const CompareOutcome& out) {
  return pair_headlines(sources(out), out.pairs, out.matched,
                        request.saved_runs.empty() ? request.scene.source : "");
}

// The error bands of the report's plots of pair figures: per pair and shown pair figure,
// e_a + e_b at each frame, NaN where a run has no bar there (not refined, not in the
// asymptotic range, its twin refused). Only the plotted pair figures, so it stays cheap:
// per pair, frame and figure two column_error_bar, each reading two frames of refinement
// pairs already measured (3000 calls per pair for a 3 s scene, a few arithmetic operations
// each).
std::vector<PairErrorBands> report_error_bands(const VerdictSources& sources,
                                               const std::vector<PairSeries>& pairs) {
  std::vector<PairErrorBands> bands;
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  for (const PairSeries& pair : pairs) {
    PairErrorBands& of_pair = bands.emplace_back();
    const RunRefinement* a = sources.run(pair.a);
    const RunRefinement* b = sources.run(pair.b);
    if (a == nullptr || b == nullptr) continue;
    for (const MetricsColumn& column : columns) {
      if (column.of != Of::pair || !column.pair->shown || !has_error_bar(column)) continue;
      std::vector<double>& half_widths = of_pair[std::string(column.pair->text.name)];
      for (std::size_t k = 0; k < pair.metrics.size(); ++k) {
        half_widths.push_back(column_error_bar(*a, column, k).estimate +
                              column_error_bar(*b, column, k).estimate);
      }
    }
  }
  return bands;
}

// metrics.csv, refinement.csv, summary.json, the pictures and report.html, committed
// together, report.html last (core/file_set.h): a directory never holds the files of two
// comparisons.
void write_outputs(const CompareRequest& request, const CompareOutcome& out,
                   const std::vector<PairHeadline>& conclusion) {
  const fs::path& dir = request.output_dir;
  FileSet files;
  files.add(dir / "metrics.csv", metrics_csv(out.pairs));
  nlohmann::json summary = compare_summary(request.scene, *out.model, out.runs, out.pairs);
  if (!out.refinement.empty()) {
    files.add(dir / "refinement.csv", metrics_csv(refinement_pairs(out.refinement)));
    summary["refinement"] = refinement_json(sources(out), out.pairs);
  } else {
    files.remove_on_commit(dir / "refinement.csv");
  }
  if (!out.matched.figures.empty()) summary["matched"] = matched_json(out.matched);
  summary["warnings"] = out.warnings;
  files.add(dir / "summary.json", summary.dump(2) + "\n");
  std::vector<ReportImage> images;
  ReportSections sections;
  if (request.pictures) {
    const PictureOptions options = picture_options(request);
    images = draw_pictures(*out.model, out.runs, options, dir, files);
    if (files.writes(dir / "animation.mp4")) {
      sections.animation = "animation.mp4";
    } else if (files.writes(dir / "animation")) {
      sections.animation = "animation/";
    }
  } else {
    remove_older_pictures(dir, files);
  }
  sections.summary_card = headlines_html(conclusion);
  sections.verdict = verdict_html(sources(out), out.pairs) + matched_html(out.matched) +
                     warnings_html(out.warnings);
  if (!out.refinement.empty()) sections.error_bands = report_error_bands(sources(out), out.pairs);
  files.add(dir / "report.html",
            report_html(request.scene, *out.model, out.runs, out.pairs, images, sections));
  files.commit();
}

std::string terminal_text(const CompareRequest& request, const CompareOutcome& out,
                          const std::vector<PairHeadline>& conclusion) {
  const std::string verdict = verdict_table(sources(out), out.pairs) + matched_table(out.matched);
  std::string notes;
  for (const std::string& warning : out.warnings) notes += "warning: " + warning + "\n";
  if (!request.saved_runs.empty()) {
    notes +=
        "note: saved runs have no error bars (compare simulates and refines them when "
        "given --solvers instead of --runs)\n";
  }
  return headlines_text(conclusion) + "\n" + summary_table(out.runs, out.pairs) + "\n" + verdict +
         (verdict.empty() ? "" : "\n") + notes + (notes.empty() ? "" : "\n") + "wrote " +
         request.output_dir.string() + "\n";
}

}  // namespace

CompareOutcome compare_scene(const CompareRequest& request) {
  CompareOutcome out;
  std::optional<OutputLock> lock;
  if (request.saved_runs.empty()) {
    simulate(request, lock, out);
  } else {
    read_saved_runs(request, lock, out);
  }
  out.pairs = compare_runs(*out.model, out.runs, request.threads);
  const std::vector<FrameSample>& first = out.runs.front().record.samples;
  out.tolerances = figure_tolerances(request.scene, *out.model,
                                     first.empty() ? Energies{} : first.front().energies);
  out.warnings = comparison_warnings(request.scene, out.runs);
  const std::vector<PairHeadline> conclusion = headlines(request, out);
  write_outputs(request, out, conclusion);
  out.text = terminal_text(request, out, conclusion);
  return out;
}

}  // namespace clothcmp
