// The one figure vocabulary (core/figure_table.h): every figure has a unique name and a unit,
// and compare's columns are its rows.
#include <gtest/gtest.h>

#include <set>
#include <string_view>

#include "compare/figures/figures.h"
#include "core/figure_table.h"

namespace clothcmp {
namespace {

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

}  // namespace
}  // namespace clothcmp
