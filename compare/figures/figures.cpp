#include "compare/figures/figures.h"

#include <cctype>
#include <cmath>
#include <cstddef>

#include "core/model.h"
#include "core/run_files.h"

namespace clothcmp {

const std::vector<PairFigure>& pair_figures() {
  static const std::vector<PairFigure> kTable = {
      {.text = figure_text(FigureId::rms, FigureGroup::distance, "distance"),
       .value = [](const PairMetrics& m) { return m.vertex.rms; },
       .shown = true},
      {.text = figure_text(FigureId::mean, FigureGroup::distance, "distance"),
       .value = [](const PairMetrics& m) { return m.vertex.mean; }},
      {.text = figure_text(FigureId::max, FigureGroup::distance, "distance"),
       .value = [](const PairMetrics& m) { return m.vertex.max; },
       .shown = true},
      {.text = figure_text(FigureId::max_vertex, FigureGroup::distance, "vertex"),
       .value = [](const PairMetrics& m) { return static_cast<double>(m.vertex.max_vertex); }},
      {.text = figure_text(FigureId::chamfer, FigureGroup::distance, "distance"),
       .value = [](const PairMetrics& m) { return m.surface.chamfer; },
       .shown = true},
      {.text = figure_text(FigureId::hausdorff, FigureGroup::distance, "distance"),
       .value = [](const PairMetrics& m) { return m.surface.hausdorff; },
       .shown = true},
      {.text = figure_text(FigureId::centre_offset, FigureGroup::distance, "distance"),
       .value = [](const PairMetrics& m) { return m.centre_offset; },
       .shown = true},
  };
  return kTable;
}

const std::vector<RunFigure>& run_figures() {
  static const std::vector<RunFigure> kTable = {
      {.text = figure_text(FigureId::kinetic, FigureGroup::energy, "energy"),
       .value = [](const RunFrame& f, int) { return f.energies.kinetic; },
       .plotted = true,
       .headline = true,
       .difference = true},
      {.text = figure_text(FigureId::gravitational, FigureGroup::energy, "energy"),
       .value = [](const RunFrame& f, int) { return f.energies.gravitational; },
       .plotted = true,
       .difference = true},
      {.text = figure_text(FigureId::elastic, FigureGroup::energy, "energy"),
       .value = [](const RunFrame& f, int) { return f.energies.elastic; },
       .plotted = true,
       .difference = true},
      {.text = figure_text(FigureId::total, FigureGroup::energy, "energy"),
       .value = [](const RunFrame& f, int) { return f.energies.total(); },
       .plotted = true,
       .headline = true,
       .difference = true,
       .relative_difference = true},
      {.text = figure_text(FigureId::dissipated, FigureGroup::energy, "energy"),
       .value = [](const RunFrame& f, int) { return f.initial_total - f.energies.total(); },
       .difference = true},
      {.text = figure_text(FigureId::centre_height, FigureGroup::shape, "height"),
       .source = RunSource::metrics,
       .value = [](const RunFrame& f, int) { return f.metrics->centre_height; },
       .plotted = true,
       .difference = true},
      {.text = figure_text(FigureId::drape_coefficient, FigureGroup::shape, "ratio"),
       .source = RunSource::metrics,
       .value = [](const RunFrame& f, int) { return f.metrics->drape_coefficient; },
       .plotted = true,
       .difference = true},
      {.text = figure_text(FigureId::contact_sphere, FigureGroup::contact, "fraction"),
       .source = RunSource::metrics,
       .expand = Expand::per_sphere,
       .value = [](const RunFrame& f, int i) { return f.metrics->sphere_contact[i]; },
       .plotted = true,
       .difference = true},
      {.text = figure_text(FigureId::contact_plane, FigureGroup::contact, "fraction"),
       .source = RunSource::metrics,
       .expand = Expand::per_plane,
       .value = [](const RunFrame& f, int i) { return f.metrics->plane_contact[i]; },
       .plotted = true,
       .difference = true},
      {.text = figure_text(FigureId::min_height, FigureGroup::shape, "height"),
       .source = RunSource::record,
       .value = [](const RunFrame& f, int) { return f.record->min_height; }},
      {.text = figure_text(FigureId::max_strain, FigureGroup::strain, "strain"),
       .source = RunSource::record,
       .value = [](const RunFrame& f, int) { return f.record->max_strain; },
       .headline = true},
      {.text = figure_text(FigureId::max_penetration, FigureGroup::contact, "depth"),
       .source = RunSource::record,
       .value = [](const RunFrame& f, int) { return f.record->max_penetration; },
       .headline = true},
      {.text = figure_text(FigureId::penetration_sphere, FigureGroup::contact, "depth"),
       .source = RunSource::metrics,
       .expand = Expand::per_sphere,
       .value = [](const RunFrame& f, int i) { return f.metrics->penetration.spheres[i].depth; },
       .plotted = true},
      {.text = figure_text(FigureId::penetration_plane, FigureGroup::contact, "depth"),
       .source = RunSource::metrics,
       .expand = Expand::per_plane,
       .value = [](const RunFrame& f, int i) { return f.metrics->penetration.planes[i].depth; },
       .plotted = true},
      {.text = figure_text(FigureId::strain_max, FigureGroup::strain, "strain"),
       .source = RunSource::metrics,
       .expand = Expand::per_spring_kind,
       .value = [](const RunFrame& f, int k) { return f.metrics->strain[k].max; },
       .plotted = true},
      {.text = figure_text(FigureId::strain_mean, FigureGroup::strain, "strain"),
       .source = RunSource::metrics,
       .expand = Expand::per_spring_kind,
       .value = [](const RunFrame& f, int k) { return f.metrics->strain[k].mean; }},
  };
  return kTable;
}

const PairFigure* find_pair_figure(FigureId id) {
  for (const PairFigure& row : pair_figures()) {
    if (row.text.id == id) return &row;
  }
  return nullptr;
}

const RunFigure* find_run_figure(FigureId id) {
  for (const RunFigure& row : run_figures()) {
    if (row.text.id == id) return &row;
  }
  return nullptr;
}

namespace {

bool readable(RunSource source, RunView view) {
  switch (source) {
    case RunSource::energies:
      return true;
    case RunSource::record:
      return view == RunView::record;
    case RunSource::metrics:
      return view == RunView::metrics;
  }
  return false;
}

// The instances a row expands into, for the colliders and kinds `layout` measured.
std::vector<int> instances(Expand expand, const StateMetrics& layout) {
  std::vector<int> result;
  const auto count = [&](std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) result.push_back(static_cast<int>(i));
  };
  switch (expand) {
    case Expand::once:
      result.push_back(0);
      break;
    case Expand::per_sphere:
      count(layout.penetration.spheres.size());
      break;
    case Expand::per_plane:
      count(layout.penetration.planes.size());
      break;
    case Expand::per_spring_kind:
      for (int k = 0; k < kSpringKindCount; ++k) {
        if (layout.strain[k].enabled) result.push_back(k);
      }
      break;
  }
  return result;
}

std::string instance_text(Expand expand, int instance) {
  if (expand == Expand::per_spring_kind) {
    return spring_kind_name(static_cast<SpringKind>(instance));
  }
  return std::to_string(instance);
}

// `pattern` with its "{}" replaced by `instance`.
std::string with_instance(std::string_view pattern, const std::string& instance) {
  std::string text(pattern);
  const std::size_t at = text.find("{}");
  if (at != std::string::npos) text.replace(at, 2, instance);
  return text;
}

}  // namespace

std::vector<RunColumn> run_columns(RunView view, const StateMetrics& layout) {
  const std::vector<RunFigure>& table = run_figures();
  std::vector<RunColumn> columns;
  // Consecutive rows that expand alike are expanded together, instance by instance, so a
  // kind's figures stay side by side: strain_max_structural, strain_mean_structural, ...
  for (std::size_t first = 0; first < table.size();) {
    std::size_t end = first + 1;
    while (end < table.size() && table[end].expand == table[first].expand &&
           table[first].expand != Expand::once) {
      ++end;
    }
    for (const int instance : instances(table[first].expand, layout)) {
      const std::string text = instance_text(table[first].expand, instance);
      for (std::size_t r = first; r < end; ++r) {
        if (!readable(table[r].source, view)) continue;
        columns.push_back({&table[r], instance, with_instance(table[r].text.name, text),
                           with_instance(table[r].text.label, text)});
      }
    }
    first = end;
  }
  return columns;
}

FigureUnit MetricsColumn::unit() const {
  return of == Of::relative_difference ? kRatio : text().unit;
}

double MetricsColumn::value(const PairFrame& frame) const {
  const PairMetrics& m = frame.metrics;
  const RunFrame a{m.a.energies, frame.initial_total_a, nullptr, &m.a};
  const RunFrame b{m.b.energies, frame.initial_total_b, nullptr, &m.b};
  switch (of) {
    case Of::pair:
      return pair->value(m);
    case Of::a:
      return run.value(a);
    case Of::b:
      return run.value(b);
    case Of::difference:
      return run.value(b) - run.value(a);
    case Of::relative_difference:
      return frame.initial_total_a != 0.0 ? (run.value(b) - run.value(a)) / frame.initial_total_a
                                          : 0.0;
  }
  return NAN;
}

std::vector<MetricsColumn> metrics_columns(const StateMetrics& layout) {
  std::vector<MetricsColumn> columns;
  for (const PairFigure& row : pair_figures()) {
    columns.push_back({Of::pair, &row, {}, std::string(row.text.name)});
  }
  const std::vector<RunColumn> runs = run_columns(RunView::metrics, layout);
  for (const RunColumn& run : runs) columns.push_back({Of::a, nullptr, run, run.name + "_a"});
  for (const RunColumn& run : runs) columns.push_back({Of::b, nullptr, run, run.name + "_b"});
  for (const RunColumn& run : runs) {
    if (run.row->difference) {
      columns.push_back({Of::difference, nullptr, run, run.name + "_diff"});
    }
    if (run.row->relative_difference) {
      columns.push_back({Of::relative_difference, nullptr, run, run.name + "_diff_relative"});
    }
  }
  return columns;
}

std::string format_value(const FigureText& text, double value) {
  if (text.is_index) {
    return std::isfinite(value) ? std::to_string(static_cast<long long>(value))
                                : format_double(value);
  }
  return format_double(value);
}

std::string capitalised(std::string_view label) {
  std::string text(label);
  if (!text.empty()) text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
  return text;
}

std::string csv_field(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  quoted += '"';
  return quoted;
}

std::string csv_row(const std::vector<std::string>& fields) {
  std::string row;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) row += ',';
    row += csv_field(fields[i]);
  }
  row += '\n';
  return row;
}

}  // namespace clothcmp
