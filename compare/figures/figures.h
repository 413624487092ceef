#pragma once
// The figures `clothcmp compare` and `clothcmp run` report: per figure of the one table
// (core/figure_table.h: its name, label and unit), how the report and the terminal show it
// and how it is computed. metrics.csv, frames.csv, summary.json, report.html and the closing
// table of `clothcmp compare` all iterate these tables, so adding a figure is adding a row
// there and here. The formulas are in docs/metrics.md (code: core/metrics.h).
//
// Two tables: pair figures, of one frame of a pair of runs (PairMetrics), and run
// figures, of one frame of one run (energies and the state's figures). A run figure row
// may expand into one column per collider or per spring kind; each column keeps its row
// and its instance (collider index or SpringKind), so nothing is parsed back from names.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/energy.h"
#include "core/figure_table.h"
#include "core/metrics.h"

namespace clothcmp {

// The part of the report a figure belongs to.
enum class FigureGroup { distance, energy, contact, strain, shape };

// What people read about a figure. `id` is its row of the one table; name, label, unit and
// is_index are that row's (figure_text). In `name` and `label`, "{}" stands for the instance
// of an expanded row: the collider's index or the spring kind's name.
struct FigureText {
  FigureId id = FigureId::rms;
  std::string_view name;   // CSV column and summary.json key, e.g. "penetration_sphere{}"
  std::string_view label;  // e.g. "penetration into sphere {}"
  FigureUnit unit;
  FigureGroup group = FigureGroup::distance;
  std::string_view quantity;  // a plot's vertical axis, e.g. "distance", "energy"
  bool is_index = false;      // an index (a vertex), not a value: written as an integer,
                              // not plotted, no maximum over time
};
// The text of the table's row `id`, in the report's `group`, plotted against `quantity`.
constexpr FigureText figure_text(FigureId id, FigureGroup group, std::string_view quantity) {
  const Figure& row = figure(id);
  return {id, row.name, row.label, row.unit, group, quantity, row.is_index};
}

// A figure of one frame of a pair of runs a and b.
struct PairFigure {
  FigureText text;
  double (*value)(const PairMetrics& m) = nullptr;
  bool shown = false;  // plotted in report.html (a line per pair) and in the terminal table
};

// What a run figure is computed from.
enum class RunSource {
  energies,  // the state's energies: every output
  record,    // the run's own figures (StateFigures): frames.csv, the tables of runs
  metrics,   // the comparison's figures of the state (StateMetrics): metrics.csv,
             // summary.json and the report's plots
};
// Which of those an output has: a run's record (FrameSample) or the comparison's metrics.
enum class RunView { record, metrics };

// One frame of one run, as the run figures read it; `record` or `metrics` may be null when
// the view does not have it.
struct RunFrame {
  Energies energies;
  double initial_total = 0.0;             // J, the run's total energy at frame 0
  const StateFigures* record = nullptr;   // RunView::record
  const StateMetrics* metrics = nullptr;  // RunView::metrics
};

// How a run figure row expands into columns.
enum class Expand { once, per_sphere, per_plane, per_spring_kind };

// A figure of one frame of one run. In metrics.csv it appears as <name>_a and <name>_b.
struct RunFigure {
  FigureText text;
  RunSource source = RunSource::energies;
  Expand expand = Expand::once;
  double (*value)(const RunFrame& frame, int instance) = nullptr;
  bool plotted = false;     // one plot per column in report.html, a line per run (metrics view)
  bool headline = false;    // in the tables of runs at their last frame (record view)
  bool difference = false;  // metrics.csv also has <name>_diff, b - a
  bool relative_difference = false;  // and <name>_diff_relative, (b - a) / a's initial total
};

// The tables, in the order of the CSV columns.
const std::vector<PairFigure>& pair_figures();
const std::vector<RunFigure>& run_figures();
// The row of the table's figure `id`, or null when compare does not report it.
const PairFigure* find_pair_figure(FigureId id);
const RunFigure* find_run_figure(FigureId id);

// One run figure column: a row of run_figures() with its instance.
struct RunColumn {
  const RunFigure* row = nullptr;
  int instance = 0;   // collider index or SpringKind; 0 for Expand::once
  std::string name;   // "kinetic", "penetration_sphere0", "strain_max_structural"
  std::string label;  // "kinetic energy", "penetration into sphere 0"
  double value(const RunFrame& frame) const { return row->value(frame, instance); }
};

// The run figures `view` can compute, expanded for the colliders and the spring kinds that
// `layout` has (any state of the model measured: its collider and kind counts).
std::vector<RunColumn> run_columns(RunView view, const StateMetrics& layout = {});

// What a metrics.csv column is of.
enum class Of {
  pair,                 // the pair
  a,                    // run a, suffix _a
  b,                    // run b, suffix _b
  difference,           // b - a, suffix _diff
  relative_difference,  // (b - a) / a's initial total energy, suffix _diff_relative
};

// One frame of a pair, as the metrics columns read it.
struct PairFrame {
  const PairMetrics& metrics;
  double initial_total_a = 0.0;  // J, at frame 0
  double initial_total_b = 0.0;  // J
};

// One column of metrics.csv, and one key of a pair's figures in summary.json.
struct MetricsColumn {
  Of of = Of::pair;
  const PairFigure* pair = nullptr;  // the row when of == Of::pair
  RunColumn run;                     // the row and instance otherwise
  std::string name;                  // "rms", "kinetic_a", "total_diff_relative"
  const FigureText& text() const { return pair ? pair->text : run.row->text; }
  std::string label() const { return pair ? std::string(pair->text.label) : run.label; }
  FigureUnit unit() const;  // kRatio for a relative difference, else the row's
  double value(const PairFrame& frame) const;
};

// Every metrics.csv column after frame, time, a and b: the pair figures, run a's figures,
// run b's, then the differences. `layout` is any state of the model the pairs measure.
std::vector<MetricsColumn> metrics_columns(const StateMetrics& layout);

// A value as the files write it: shortest round-trip decimal, an index as an integer.
std::string format_value(const FigureText& text, double value);

// A label with the first letter upper case, for a title.
std::string capitalised(std::string_view label);

// One CSV field per RFC 4180: quoted, with quotes doubled, when it holds a comma, a quote
// or a line break; as is otherwise.
std::string csv_field(std::string_view text);
// Fields joined by commas, each as csv_field, ended by "\n".
std::string csv_row(const std::vector<std::string>& fields);

}  // namespace clothcmp
