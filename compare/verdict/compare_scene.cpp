#include "compare/verdict/compare_scene.h"

#include <cstdint>
#include <optional>
#include <utility>

#include "compare/comparison/report.h"
#include "compare/comparison/warnings.h"
#include "compare/run/output_dir.h"
#include "compare/run/run.h"
#include "compare/run/solvers.h"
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

// The runs a comparison will simulate, as the estimate sees them: each requested run, its
// refinements (the same cloth, more steps) and the matched runs.
ResourceNeed compare_need(const CompareRequest& request, int levels) {
  std::vector<RunSpec> specs;
  const auto add = [&specs, &request, levels](const RunSpec& spec) {
    const int refine = refinement_levels(spec, levels, request.no_refine);
    for (int level = 0; level <= refine; ++level) specs.push_back(spec);
  };
  for (const RunSpec& spec : request.runs) add(spec);
  if (request.matched) {
    for (const RunSpec& spec : matched_specs(levels)) add(spec);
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
  std::size_t bullet = 0;    // with `matched`: the bullet-deformable run it is measured against
};

PreparedComparison prepare_comparison(const CompareRequest& request, int levels) {
  PreparedComparison out;
  out.runs = prepare_runs(request.runs, request.scene);
  if (out.runs.size() < 2) throw BadInput("--solvers: expected at least two runs");
  out.compared = out.runs.size();
  if (request.no_refine) {
    for (PreparedRun& run : out.runs) run.spec.refine = 0;
  }
  if (!request.matched) return out;
  out.bullet = out.compared;
  for (std::size_t i = 0; i < out.compared && out.bullet == out.compared; ++i) {
    if (out.runs[i].spec.solver == "bullet-deformable") out.bullet = i;
  }
  if (out.bullet == out.compared) {
    throw BadInput("--matched: expected a bullet-deformable run among the runs compared");
  }
  std::vector<RunSpec> specs;
  for (const PreparedRun& run : out.runs) specs.push_back(run.spec);
  for (RunSpec& spec : matched_specs(levels)) specs.push_back(std::move(spec));
  out.runs = prepare_runs(specs, request.scene);  // checks the labels are unique
  return out;
}

// Simulates the runs, their refinements and the matched runs, and measures the error bars
// and the matched report.
void simulate(const CompareRequest& request, std::optional<OutputLock>& lock, CompareOutcome& out) {
  const int levels = request.no_refine     ? 0
                     : request.refine >= 0 ? request.refine
                                           : request.scene.compare.refine;
  check_resources(compare_need(request, levels), request.limits, "this comparison");
  PreparedComparison prepared = prepare_comparison(request, levels);
  const std::size_t compared = prepared.compared;
  check_comparable(prepared.runs);
  out.model = prepared.runs.front().model;
  if (request.pictures) {
    check_picture_frames(out.model->frame_count, picture_options(request).frames,
                         frames_source(request));
  }
  const RefinementPlan plan = plan_refinement(std::move(prepared.runs), levels);
  lock.emplace(request.output_dir);  // the input is checked
  std::vector<SampledRun> all = run_solvers(plan.runs, request.threads, request.progress);
  out.refinement = measure_refinement(plan, all, request.threads);
  if (plan.runs.size() == plan.compared) out.refinement.clear();  // nothing was refined
  if (request.matched) {
    std::vector<SampledRun> against = {all[prepared.bullet]};
    against.insert(against.end(), all.begin() + compared, all.begin() + plan.compared);
    out.matched = matched_report(compare_runs(*against.front().model, against, request.threads),
                                 out.refinement);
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
  check_resources(saved_runs_need(request.scene, request.saved_runs.size(), request.threads,
                                  kCompareOutputBytes),
                  request.limits, "this comparison");
  out.model = std::make_shared<const Model>(build_model(request.scene));
  for (const fs::path& dir : request.saved_runs) out.runs.push_back(load_run(dir, *out.model));
  if (request.pictures) {
    check_picture_frames(out.runs, picture_options(request).frames, frames_source(request));
  }
  lock.emplace(request.output_dir);  // the input is checked
  for (const SampledRun& run : out.runs) {
    if (run.record.failure.failed) out.failures.push_back(failure_line(run.record));
  }
}

// metrics.csv, refinement.csv, summary.json, the pictures and report.html.
void write_outputs(const CompareRequest& request, const CompareOutcome& out) {
  const fs::path& dir = request.output_dir;
  write_file_atomically(dir / "metrics.csv", metrics_csv(out.pairs));
  nlohmann::json summary = compare_summary(request.scene, *out.model, out.runs, out.pairs);
  if (!out.refinement.empty()) {
    write_file_atomically(dir / "refinement.csv", metrics_csv(refinement_pairs(out.refinement)));
    summary["refinement"] = refinement_json(out.refinement, out.pairs);
  }
  if (request.matched) summary["matched"] = matched_json(out.matched);
  summary["warnings"] = out.warnings;
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  std::vector<ReportImage> images;
  if (request.pictures) {
    images = draw_pictures(*out.model, out.runs, picture_options(request), dir);
  }
  const std::string sections = warnings_html(out.warnings) +
                               verdict_html(out.refinement, out.pairs) + matched_html(out.matched);
  write_file_atomically(dir / "report.html", report_html(request.scene, *out.model, out.runs,
                                                         out.pairs, images, sections));
}

std::string terminal_text(const CompareRequest& request, const CompareOutcome& out) {
  const std::string verdict = verdict_table(out.refinement, out.pairs) + matched_table(out.matched);
  std::string notes;
  for (const std::string& warning : out.warnings) notes += "warning: " + warning + "\n";
  if (!request.saved_runs.empty()) {
    notes +=
        "note: saved runs have no error bars (compare simulates and refines them when "
        "given --solvers instead of --runs)\n";
  }
  return summary_table(out.runs, out.pairs) + "\n" + verdict + (verdict.empty() ? "" : "\n") +
         notes + (notes.empty() ? "" : "\n") + "wrote " + request.output_dir.string() + "\n";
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
  out.warnings = comparison_warnings(request.scene, out.runs);
  write_outputs(request, out);
  out.text = terminal_text(request, out);
  return out;
}

}  // namespace clothcmp
