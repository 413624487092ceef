// The one figure vocabulary (core/figure_table.h): every figure has a unique name and a unit;
// compare's columns, regress's figures and the sweep's measures are its rows; the names
// regress used before (kOldFigureNames) read as the table's, in a scene's tolerances and in
// a stored baseline, which then compares equal to the same baseline written with the names
// of now.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <string_view>

#include "compare/figures/figures.h"
#include "compare/regress/baseline.h"
#include "compare/regress/regress.h"
#include "compare/sweep/measure.h"
#include "core/figure_table.h"
#include "core/scene.h"
#include "tests/scratch_dir.h"
#include "tests/test_files.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;

const fs::path kStoredBaseline =
    fs::path(CLOTHCMP_SOURCE_DIR) / "tests" / "baselines" / "drape_sphere_small";

// `text` with every `from` replaced by `to`; `count` says how many there were.
std::string replaced(std::string text, const std::string& from, const std::string& to, int& count) {
  count = 0;
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
    ++count;
  }
  return text;
}

TEST(FigureTable, EveryFigureHasAUniqueNameALabelAndAUnit) {
  std::set<std::string_view> names;
  for (std::size_t i = 0; i < kFigureTable.size(); ++i) {
    const Figure& f = kFigureTable[i];
    EXPECT_EQ(static_cast<std::size_t>(f.id), i) << f.name;
    EXPECT_FALSE(f.name.empty()) << i;
    EXPECT_TRUE(names.insert(f.name).second) << f.name << " is in the table twice";
    EXPECT_FALSE(f.label.empty()) << f.name;
    EXPECT_FALSE(f.unit.si.empty()) << f.name;
    EXPECT_FALSE(f.unit.shown.empty()) << f.name;
    EXPECT_GT(f.unit.scale, 0.0) << f.name;
    // A figure of each collider or kind says where its instance goes, in name and label.
    EXPECT_EQ(f.name.find("{}") != std::string_view::npos,
              f.label.find("{}") != std::string_view::npos)
        << f.name;
    EXPECT_EQ(find_figure(f.name), &f) << f.name;
  }
  EXPECT_EQ(find_figure("no_such_figure"), nullptr);
}

TEST(FigureTable, OnlyTheVertexDistancesAreFoldSensitive) {
  for (const Figure& f : kFigureTable) {
    const bool pairs_vertices = f.id == FigureId::rms || f.id == FigureId::mean ||
                                f.id == FigureId::max || f.id == FigureId::max_vertex;
    EXPECT_EQ(f.fold_insensitive, !pairs_vertices) << f.name;
    if (f.of == FigureOf::run) {
      EXPECT_TRUE(f.fold_insensitive) << f.name;
    }
  }
}

TEST(FigureTable, EveryOldRegressNameMapsToATableFigure) {
  std::set<std::string_view> old_names;
  for (const OldFigureName& old : kOldFigureNames) {
    EXPECT_TRUE(old_names.insert(old.name).second) << old.name;
    const Figure* now = find_figure(old.name);
    ASSERT_NE(now, nullptr) << old.name;
    EXPECT_EQ(now, &figure(old.figure)) << old.name;
    EXPECT_EQ(current_figure_name(old.name), now->name) << old.name;
    EXPECT_NE(old.name, now->name) << "an old name is not a name of now";
    // Regress kept it, so regress keeps the figure it names now.
    const bool kept = std::find(std::begin(kRegressPairFigures), std::end(kRegressPairFigures),
                                old.figure) != std::end(kRegressPairFigures) ||
                      std::find(std::begin(kRegressRunFigures), std::end(kRegressRunFigures),
                                old.figure) != std::end(kRegressRunFigures);
    EXPECT_TRUE(kept) << old.name;
  }
  EXPECT_EQ(current_figure_name("vertex_rms"), "rms");
  EXPECT_EQ(current_figure_name("vertex_max"), "max");
  EXPECT_EQ(current_figure_name("elastic"), "elastic");
  EXPECT_EQ(current_figure_name("final_state"), "final_state");  // not a figure: as it is
}

TEST(FigureTable, CompareRowsAreTableFiguresOfTheirKind) {
  for (const PairFigure& row : pair_figures()) {
    const Figure& f = figure(row.text.id);
    EXPECT_EQ(f.of, FigureOf::pair) << f.name;
    EXPECT_EQ(row.text.name, f.name);
    EXPECT_EQ(row.text.label, f.label);
    EXPECT_EQ(row.text.unit.si, f.unit.si) << f.name;
    EXPECT_EQ(row.text.is_index, f.is_index) << f.name;
    EXPECT_EQ(find_pair_figure(f.id), &row) << f.name;
  }
  for (const RunFigure& row : run_figures()) {
    const Figure& f = figure(row.text.id);
    EXPECT_EQ(f.of, FigureOf::run) << f.name;
    EXPECT_EQ(row.text.name, f.name);
    EXPECT_EQ(row.text.label, f.label);
    EXPECT_EQ(row.text.unit.si, f.unit.si) << f.name;
    EXPECT_EQ(find_run_figure(f.id), &row) << f.name;
  }
}

TEST(FigureTable, RegressFiguresAreTableFiguresOfTheirKind) {
  for (const FigureId id : kRegressPairFigures) {
    EXPECT_EQ(figure(id).of, FigureOf::pair) << figure(id).name;
    EXPECT_NE(find_pair_figure(id), nullptr) << figure(id).name << ": compare computes it";
  }
  for (const FigureId id : kRegressRunFigures) {
    EXPECT_EQ(figure(id).of, FigureOf::run) << figure(id).name;
  }
}

TEST(FigureTable, SweepMeasuresAreTableFiguresReadAtATime) {
  std::set<std::string_view> names;
  for (const ErrorMeasure m : kAllMeasures) {
    const MeasureDefinition& d = measure_definition(m);
    const Figure& f = figure(d.figure);
    EXPECT_EQ(d.measure, m);
    EXPECT_TRUE(names.insert(d.name).second) << d.name;
    EXPECT_STREQ(measure_name(m), std::string(d.name).c_str());
    EXPECT_EQ(std::string(measure_unit(m)), f.unit.shown) << d.name;
    EXPECT_EQ(measure_scale(m), f.unit.scale) << d.name;
    EXPECT_EQ(fold_insensitive(m), f.fold_insensitive) << d.name;
  }
  EXPECT_EQ(measure_description(ErrorMeasure::rms_mean), "time-averaged RMS vertex distance");
  EXPECT_EQ(measure_description(ErrorMeasure::chamfer_last), "Chamfer distance at the last frame");
  EXPECT_EQ(measure_description(ErrorMeasure::centre_height),
            "time-averaged centre-of-mass height difference");
  EXPECT_EQ(measure_description(ErrorMeasure::drape_last),
            "drape coefficient difference at the last frame");
  EXPECT_EQ(measure_description(ErrorMeasure::rms_settling),
            "RMS vertex distance at the end of the settling");
  EXPECT_FALSE(fold_insensitive(ErrorMeasure::rms_mean));
  EXPECT_TRUE(fold_insensitive(ErrorMeasure::chamfer_last));
  EXPECT_TRUE(fold_insensitive(ErrorMeasure::centre_height));
}

TEST(FigureTable, SceneToleranceOfAnOldNameIsReadAsTheNameOfNow) {
  const SceneDef scene = parse_scene(R"({"cloth": {}, "compare": {"regress": {"classes": {
      "vertex_rms": "measured", "mycloth vs bullet-classic/vertex_max": "report-only",
      "mycloth/elastic": "exact", "picture": "report-only"}}}})",
                                     "old.json");
  const RegressDef& s = scene.compare.regress;
  EXPECT_EQ(figure_class(s, "mycloth vs bullet-deformable", "rms"), ToleranceClass::measured);
  EXPECT_EQ(figure_class(s, "mycloth vs bullet-classic", "max"), ToleranceClass::report_only);
  EXPECT_EQ(figure_class(s, "mycloth", "elastic"), ToleranceClass::exact);
  EXPECT_EQ(figure_class(s, "all runs", "picture"), ToleranceClass::report_only);
  // A table figure regress does not keep is no figure of its tolerances.
  try {
    parse_scene(R"({"cloth": {}, "compare": {"regress": {"classes": {"hausdorff": "tight"}}}})",
                "hausdorff.json");
    ADD_FAILURE() << "a tolerance of hausdorff was accepted";
  } catch (const SceneError& error) {
    EXPECT_NE(std::string(error.what()).find("a figure name"), std::string::npos) << error.what();
  }
}

TEST(FigureTable, ABaselineWrittenWithOldNamesLoadsAndComparesEqual) {
  ScratchDir tmp("figure_table_old_baseline");
  const RegressResult stored = read_baseline(kStoredBaseline);
  const fs::path now_dir = tmp.path() / "now";
  write_baseline(now_dir, stored);  // written with the names of now
  const std::string now_json = test_files::read_text(now_dir / "baseline.json");

  // The same baseline as regress wrote it with the old names.
  const fs::path old_dir = tmp.path() / "old";
  fs::copy(now_dir, old_dir, fs::copy_options::recursive);
  int rms_count = 0, max_count = 0;
  const std::string old_json =
      replaced(replaced(now_json, R"("figure":"rms")", R"("figure":"vertex_rms")", rms_count),
               R"("figure":"max")", R"("figure":"vertex_max")", max_count);
  const int pairs = static_cast<int>(stored.runs.size()) - 1;  // the first run against each other
  ASSERT_EQ(rms_count, pairs) << "one per pair of runs";
  ASSERT_EQ(max_count, pairs);
  test_files::write_text(old_dir / "baseline.json", old_json);

  const RegressResult now = read_baseline(now_dir);
  const RegressResult old = read_baseline(old_dir);
  ASSERT_EQ(old.series.size(), now.series.size());
  for (std::size_t i = 0; i < now.series.size(); ++i) {
    EXPECT_EQ(old.series[i].name(), now.series[i].name());
    EXPECT_EQ(old.series[i].unit, now.series[i].unit) << now.series[i].name();
    EXPECT_EQ(old.series[i].values, now.series[i].values) << now.series[i].name();
    EXPECT_EQ(old.series[i].spreads.size(), now.series[i].spreads.size()) << now.series[i].name();
  }
  ASSERT_NE(old.find("mycloth vs bullet-classic/rms"), nullptr);
  ASSERT_NE(old.find("mycloth vs bullet-deformable/max"), nullptr);
  EXPECT_EQ(old.find("mycloth vs bullet-classic/vertex_rms"), nullptr);
  // Checked against each other at every class, the exact one included, nothing fails.
  for (const auto& [baseline, measured] : {std::pair{&old, &now}, std::pair{&now, &old}}) {
    const SceneCheck check = check_against_baseline(*baseline, *measured);
    EXPECT_EQ(check.failures(), 0u);
    for (const FigureCheck& c : check.checks) EXPECT_TRUE(c.pass) << c.name() << ": " << c.detail;
  }
  // What regress writes of it now has the names of now only.
  write_baseline(tmp.path() / "rewritten", old);
  EXPECT_EQ(test_files::read_text(tmp.path() / "rewritten" / "baseline.json"), now_json);
}

}  // namespace
}  // namespace clothcmp
