// The figure tables (compare/figures/figures.h): names are unique; metrics.csv's and frames.csv's
// headers, summary.json's keys and the report's labels and units all come from the
// tables; max strain means the same in frames.csv and metrics.csv; CSV fields are quoted
// per RFC 4180.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/comparison/report.h"
#include "compare/figures/figures.h"
#include "compare/run/run.h"
#include "compare/run/solvers.h"
#include "core/energy.h"
#include "core/metrics.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "tests/csv_reader.h"

namespace clothcmp {
namespace {

using test_csv::parse_csv;

std::string header_line(const std::string& csv) { return csv.substr(0, csv.find('\n')); }

// A small cloth with two spheres and two planes (a layout with every kind of expansion).
SceneDef two_of_each_scene() {
  SceneDef scene;
  scene.cloth.num_width_points = 5;
  scene.cloth.num_height_points = 4;
  scene.spheres.push_back({Vec3(0.5, -0.2, 0.5), 0.2, 0.3});
  scene.spheres.push_back({Vec3(0.2, -0.5, 0.2), 0.1, 0.3});
  scene.planes.push_back({Vec3(0.0, -0.4, 0.0), Vec3::UnitY(), 0.5});
  scene.planes.push_back({Vec3(0.0, 0.0, -2.0), Vec3::UnitZ(), 0.5});
  scene.simulation.duration = 4.0 / 90.0;
  return scene;
}

StateMetrics layout_of(const Model& model) {
  return state_metrics(model, {model.initial_positions, {}});
}

std::vector<std::string> names_of(const std::vector<MetricsColumn>& columns) {
  std::vector<std::string> names;
  for (const MetricsColumn& c : columns) names.push_back(c.name);
  return names;
}

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ",") + name;
  return text;
}

TEST(FigureTables, EveryNameIsUniqueAndEveryRowIsComplete) {
  std::set<std::string> patterns;
  for (const PairFigure& row : pair_figures()) {
    EXPECT_TRUE(patterns.insert(std::string(row.text.name)).second) << row.text.name;
    EXPECT_FALSE(row.text.label.empty()) << row.text.name;
    EXPECT_FALSE(row.text.unit.si.empty()) << row.text.name;
    EXPECT_NE(row.value, nullptr) << row.text.name;
    EXPECT_TRUE(!row.shown || !row.text.quantity.empty()) << row.text.name;
  }
  for (const RunFigure& row : run_figures()) {
    EXPECT_TRUE(patterns.insert(std::string(row.text.name)).second) << row.text.name;
    EXPECT_FALSE(row.text.label.empty()) << row.text.name;
    EXPECT_FALSE(row.text.unit.si.empty()) << row.text.name;
    EXPECT_NE(row.value, nullptr) << row.text.name;
    EXPECT_TRUE(!row.plotted || !row.text.quantity.empty()) << row.text.name;
    // An expanded row says where its instance goes, in its name and in its label.
    const bool expanded = row.expand != Expand::once;
    EXPECT_EQ(row.text.name.find("{}") != std::string_view::npos, expanded) << row.text.name;
    EXPECT_EQ(row.text.label.find("{}") != std::string_view::npos, expanded) << row.text.name;
  }

  // Expanded for two spheres, two planes and every spring kind, the columns of each file
  // are still unique, and none is a key column.
  const Model model = build_model(two_of_each_scene());
  const StateMetrics layout = layout_of(model);
  std::vector<std::string> metrics = names_of(metrics_columns(layout));
  std::vector<std::string> frames;
  for (const RunColumn& c : run_columns(RunView::record)) frames.push_back(c.name);
  for (const std::vector<std::string>* names : {&metrics, &frames}) {
    std::set<std::string> seen = {"frame", "time", "a", "b"};
    for (const std::string& name : *names) EXPECT_TRUE(seen.insert(name).second) << name;
  }
  for (const char* name : {"penetration_sphere1_a", "penetration_plane1_b", "strain_mean_bending_a",
                           "strain_max_shearing_b"}) {
    EXPECT_NE(std::find(metrics.begin(), metrics.end(), name), metrics.end()) << name;
  }
  // The columns keep their structured descriptor: no name is parsed back.
  for (const MetricsColumn& c : metrics_columns(layout)) {
    if (c.name == "penetration_plane1_a") {
      EXPECT_EQ(c.of, Of::a);
      EXPECT_EQ(c.run.row->expand, Expand::per_plane);
      EXPECT_EQ(c.run.instance, 1);
      EXPECT_EQ(c.label(), "penetration below plane 1");
    }
    if (c.name == "strain_max_shearing_b") {
      EXPECT_EQ(c.of, Of::b);
      EXPECT_EQ(c.run.instance, static_cast<int>(SpringKind::shearing));
    }
  }
}

// Two runs of a small drape: mycloth and a copy labelled with a comma and quotes, so the
// CSV must quote it.
struct Fixture {
  SceneDef scene;
  std::vector<PreparedRun> prepared;
  std::vector<SampledRun> runs;
  std::vector<PairSeries> pairs;

  Fixture() {
    scene = load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/drape_sphere.json");
    scene.cloth.num_width_points = 10;
    scene.cloth.num_height_points = 10;
    scene.simulation.duration = 0.8;  // past the first contact with the sphere
    prepared = prepare_runs(
        {parse_run_spec("mycloth", "test"), parse_run_spec("mycloth:integrator=xpbd", "test")},
        scene);
    runs = run_solvers(prepared, 2, false);
    pairs = compare_runs(model(), runs, 1);
  }
  const Model& model() const { return *prepared.front().model; }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

TEST(FigureOutputs, CsvHeadersComeFromTheTable) {
  const Fixture& f = fixture();
  const std::vector<MetricsColumn> columns = metrics_columns(f.pairs);
  ASSERT_FALSE(columns.empty());
  const std::string metrics = metrics_csv(f.pairs);
  EXPECT_EQ(header_line(metrics), "frame,time,a,b," + joined(names_of(columns)));

  std::vector<std::string> names;
  for (const RunColumn& c : run_columns(RunView::record)) names.push_back(c.name);
  const std::string frames = frames_csv(f.runs[0].record);
  EXPECT_EQ(header_line(frames), "frame,time," + joined(names));

  // Every row of the tables appears: pair figures once, run figures of a and of b (the
  // metrics view) or in frames.csv (the record view), differences where asked.
  const std::vector<std::string> metric_names = names_of(columns);
  const auto has = [&](const std::string& name) {
    return std::find(metric_names.begin(), metric_names.end(), name) != metric_names.end();
  };
  for (const PairFigure& row : pair_figures()) EXPECT_TRUE(has(std::string(row.text.name)));
  for (const RunColumn& c : run_columns(RunView::metrics, f.pairs[0].metrics[0].a)) {
    EXPECT_TRUE(has(c.name + "_a") && has(c.name + "_b")) << c.name;
    EXPECT_EQ(has(c.name + "_diff"), c.row->difference) << c.name;
    EXPECT_EQ(has(c.name + "_diff_relative"), c.row->relative_difference) << c.name;
  }

  // The names users and tests read are those of before the tables.
  EXPECT_EQ(header_line(frames),
            "frame,time,kinetic,gravitational,elastic,total,dissipated,min_height,max_strain,"
            "max_penetration");
  EXPECT_EQ(header_line(metrics),
            "frame,time,a,b,rms,mean,max,max_vertex,chamfer,hausdorff,centre_offset,kinetic_a,"
            "gravitational_a,elastic_a,total_a,dissipated_a,centre_height_a,drape_coefficient_a,"
            "contact_sphere0_a,penetration_sphere0_a,"
            "strain_max_structural_a,strain_mean_structural_a,strain_max_shearing_a,"
            "strain_mean_shearing_a,strain_max_bending_a,strain_mean_bending_a,kinetic_b,"
            "gravitational_b,elastic_b,total_b,dissipated_b,centre_height_b,drape_coefficient_b,"
            "contact_sphere0_b,penetration_sphere0_b,"
            "strain_max_structural_b,strain_mean_structural_b,strain_max_shearing_b,"
            "strain_mean_shearing_b,strain_max_bending_b,strain_mean_bending_b,kinetic_diff,"
            "gravitational_diff,elastic_diff,total_diff,total_diff_relative,dissipated_diff,"
            "centre_height_diff,drape_coefficient_diff,contact_sphere0_diff");

  // Every row has as many fields as the header.
  for (const std::string* text : {&metrics, &frames}) {
    const std::vector<std::vector<std::string>> rows = parse_csv(*text);
    ASSERT_GT(rows.size(), 1u);
    for (const std::vector<std::string>& row : rows) EXPECT_EQ(row.size(), rows[0].size());
  }
}

TEST(FigureOutputs, SummaryJsonHasEveryValueColumnWithItsUnit) {
  const Fixture& f = fixture();
  const nlohmann::json summary = compare_summary(f.scene, f.model(), f.runs, f.pairs);
  const nlohmann::json& figures = summary["pairs"][0]["figures"];
  std::size_t values = 0;
  for (const MetricsColumn& c : metrics_columns(f.pairs)) {
    if (c.text().is_index) {
      EXPECT_FALSE(figures.contains(c.name)) << c.name;
      continue;
    }
    ++values;
    ASSERT_TRUE(figures.contains(c.name)) << c.name;
    EXPECT_EQ(figures[c.name]["unit"], std::string(c.unit().si)) << c.name;
    EXPECT_TRUE(figures[c.name].contains("last") && figures[c.name].contains("max") &&
                figures[c.name].contains("max_frame"))
        << c.name;
  }
  EXPECT_EQ(figures.size(), values);
  EXPECT_EQ(figures["total_diff_relative"]["unit"], "1");
  EXPECT_EQ(figures["rms"]["unit"], "m");
}

TEST(FigureOutputs, ReportLabelsAndUnitsComeFromTheTable) {
  const Fixture& f = fixture();
  const std::string html = report_html(f.scene, f.model(), f.runs, f.pairs, {});
  // `text` escaped, between `before` and `after`.
  const auto contains = [&](const std::string& before, const std::string& text,
                            const std::string& after) {
    return html.find(before + html_escape(text) + after) != std::string::npos;
  };
  // Plots: a title from the label, an axis from the quantity and the shown unit.
  for (const PairFigure& row : pair_figures()) {
    if (!row.shown) continue;
    EXPECT_TRUE(contains(">", capitalised(row.text.label), "</text>")) << row.text.name;
    EXPECT_TRUE(contains(
        ">", std::string(row.text.quantity) + " (" + std::string(row.text.unit.shown) + ")",
        "</text>"))
        << row.text.name;
  }
  for (const RunColumn& c : run_columns(RunView::metrics, f.pairs[0].metrics[0].a)) {
    if (!c.row->plotted) continue;
    EXPECT_TRUE(contains(">", capitalised(c.label), "</text>")) << c.name;
    EXPECT_TRUE(contains(
        ">", std::string(c.row->text.quantity) + " (" + std::string(c.row->text.unit.shown) + ")",
        "</text>"))
        << c.name;
  }
  // The table of runs: the headline figures, each with its shown unit.
  for (const RunColumn& c : run_columns(RunView::record)) {
    if (!c.row->headline) continue;
    EXPECT_TRUE(
        contains("<th>", c.label + " (" + std::string(c.row->text.unit.shown) + ")", "</th>"))
        << c.name;
  }
  // The tables of pairs: every value column's label and shown unit.
  for (const MetricsColumn& c : metrics_columns(f.pairs)) {
    if (c.text().is_index) continue;
    EXPECT_TRUE(contains("<tr><td>", c.label(), "</td>")) << c.name;
    EXPECT_TRUE(contains("</td><td>", std::string(c.unit().shown), "</td>")) << c.name;
  }
  // No label is made from a column name.
  for (const char* name : {"penetration_", "strain_max_", "strain_mean_", "_diff"}) {
    EXPECT_EQ(html.find(name), std::string::npos) << name;
  }
}

double number_in(const std::vector<std::string>& header, const std::vector<std::string>& row,
                 const std::string& name) {
  const auto at = std::find(header.begin(), header.end(), name);
  EXPECT_NE(at, header.end()) << name;
  return at == header.end() ? NAN : std::stod(row[at - header.begin()]);
}

TEST(FigureOutputs, MaxStrainIsTheSameInFramesCsvAndMetricsCsv) {
  const Fixture& f = fixture();
  const std::vector<std::vector<std::string>> metrics = parse_csv(metrics_csv(f.pairs));
  const StrainFigures layout = f.pairs[0].metrics[0].a.strain;
  for (const char* of : {"a", "b"}) {
    const SampledRun& run = f.runs[of[0] == 'a' ? 0 : 1];
    const std::vector<std::vector<std::string>> frames = parse_csv(frames_csv(run.record));
    ASSERT_EQ(frames.size(), metrics.size());
    bool stretched = false;
    for (std::size_t k = 1; k < frames.size(); ++k) {
      const double frames_max = number_in(frames[0], frames[k], "max_strain");
      double metrics_max = -INFINITY;
      for (int kind = 0; kind < kSpringKindCount; ++kind) {
        if (!layout[kind].enabled) continue;
        const std::string name =
            std::string("strain_max_") + spring_kind_name(static_cast<SpringKind>(kind)) + "_" + of;
        metrics_max = std::max(metrics_max, number_in(metrics[0], metrics[k], name));
      }
      EXPECT_EQ(frames_max, metrics_max) << "frame " << k << " of " << of;
      stretched = stretched || frames_max > 0.01;
    }
    EXPECT_TRUE(stretched) << "the cloth never stretched: the test shows nothing";
  }
}

// A state compressed everywhere: its max strain is negative, the same in both files (it
// was clamped at 0 in frames.csv before the two definitions became one); a kind that
// carries no force (bending at bending_scale 0) is measured in neither.
TEST(FigureOutputs, CompressionAndForcelessKindsMeanTheSameInBothFiles) {
  SceneDef scene = two_of_each_scene();
  scene.mycloth.bending_scale = 0.0;
  ASSERT_TRUE(scene.cloth.enable_bending);
  const Model model = build_model(scene);
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) p *= 0.9;  // every spring 10 % shorter

  const StateFigures figures = state_figures(model, x);
  EXPECT_NEAR(figures.max_strain, -0.1, 1e-12);
  const StrainFigures strain = strain_figures(model, x);
  EXPECT_FALSE(strain[static_cast<int>(SpringKind::bending)].enabled);
  EXPECT_EQ(figures.max_strain, max_strain(strain));

  RunRecord record;
  record.samples.push_back({0, 0.0, energies(model, x, {}), figures});
  const std::vector<std::vector<std::string>> frames = parse_csv(frames_csv(record));
  EXPECT_EQ(number_in(frames[0], frames[1], "max_strain"), figures.max_strain);

  PairSeries pair{"a", "b", {0}, {0.0}, {pair_metrics(model, {x, {}}, {x, {}})}};
  const std::vector<std::vector<std::string>> metrics = parse_csv(metrics_csv({pair}));
  EXPECT_EQ(number_in(metrics[0], metrics[1], "strain_max_structural_a"), figures.max_strain);
  EXPECT_EQ(std::find(metrics[0].begin(), metrics[0].end(), "strain_max_bending_a"),
            metrics[0].end());
}

TEST(Csv, QuotesFieldsWithCommasQuotesAndLineBreaks) {
  EXPECT_EQ(csv_field("mycloth:integrator=xpbd"), "mycloth:integrator=xpbd");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_row({"x", "y,z", "\""}), "x,\"y,z\",\"\"\"\"\n");

  // A pair whose labels hold a comma and quotes reads back as written.
  const Model model = build_model(two_of_each_scene());
  const std::vector<Vec3>& x = model.initial_positions;
  PairSeries pair{"run, \"one\"", "b\"2", {0}, {0.0}, {pair_metrics(model, {x, {}}, {x, {}})}};
  const std::vector<std::vector<std::string>> rows = parse_csv(metrics_csv({pair}));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].size(), rows[0].size());
  EXPECT_EQ(rows[1][2], "run, \"one\"");
  EXPECT_EQ(rows[1][3], "b\"2");
}

}  // namespace
}  // namespace clothcmp
