// The report's plots show where runs differ: an automatic log axis for values spanning
// decades, a trace lying on another drawn dashed and named in the legend, shaded x ranges
// (a run's phases) and error bands where they are finite; and report_html draws the first
// run's phases in every plot and the error bands it is given around the pair figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "compare/comparison/report.h"
#include "compare/draw/plot.h"
#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {
namespace {

PlotSeries trace(const std::string& name, std::size_t colour, const std::vector<double>& xs,
                 const std::vector<double>& ys) {
  PlotSeries series;
  series.name = name;
  series.colour = palette_colour(Palette::runs, colour);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    PlotPoint& point = series.points.emplace_back();
    point.x = xs[i];
    point.y = ys[i];
  }
  return series;
}

// An energy-like plot against time: one series of `values`, one per 0.01 s.
Plot energy_plot(const std::vector<double>& values) {
  Plot plot;
  plot.title = "Kinetic energy";
  plot.x = {"time (s)", AxisScale::linear, true};
  plot.y = {"energy (J)", AxisScale::automatic};
  std::vector<double> times;
  for (std::size_t i = 0; i < values.size(); ++i) times.push_back(0.01 * static_cast<double>(i));
  plot.series.push_back(trace("mycloth", 0, times, values));
  return plot;
}

// From `from` to `to` (> 0), geometrically, in `n` steps.
std::vector<double> geometric(double from, double to, int n) {
  std::vector<double> values;
  for (int i = 0; i < n; ++i) values.push_back(from * std::pow(to / from, i / (n - 1.0)));
  return values;
}

std::vector<std::string> all(const std::string& text, const std::string& pattern) {
  const std::regex re(pattern);
  std::vector<std::string> found;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    found.push_back((*it)[1].str());
  }
  return found;
}

std::vector<std::string> tick_labels(const std::string& svg) {
  return all(svg, R"re(<text class="tick"[^>]*>([^<]*)</text>)re");
}

struct FrameBox {
  double left = 0, top = 0, right = 0, bottom = 0;
};
FrameBox frame_of(const std::string& svg) {
  const std::regex re(R"re(<rect class="frame" x="([0-9.]+)" y="([0-9.]+)" width="([0-9.]+)")re"
                      R"re( height="([0-9.]+)")re");
  std::smatch m;
  EXPECT_TRUE(std::regex_search(svg, m, re));
  if (m.empty()) return {};
  const double x = std::stod(m[1]), y = std::stod(m[2]);
  return {x, y, x + std::stod(m[3]), y + std::stod(m[4])};
}

// The (x, y) pairs of a points="..." attribute.
std::vector<std::array<double, 2>> points_of(const std::string& points) {
  std::vector<std::array<double, 2>> out;
  const std::regex re("(-?[0-9.]+),(-?[0-9.]+)");
  for (auto it = std::sregex_iterator(points.begin(), points.end(), re);
       it != std::sregex_iterator(); ++it) {
    out.push_back({std::stod((*it)[1]), std::stod((*it)[2])});
  }
  return out;
}

TEST(PlotLogAxis, ChosenForAnEnergySpanningDecadesWithZeroOnTheFloor) {
  std::vector<double> values = {0.0};  // at rest at frame 0
  for (const double v : geometric(300.0, 1e-3, 60)) values.push_back(v);
  const std::string svg = plot_svg(energy_plot(values));
  const std::vector<std::string> ticks = tick_labels(svg);
  for (const char* decade : {"10⁻³", "10⁻²", "10⁻¹", "10⁰", "10¹", "10²", "10³"}) {
    EXPECT_NE(std::find(ticks.begin(), ticks.end(), decade), ticks.end()) << decade;
  }
  EXPECT_NE(svg.find("log scale: values below 10⁻³ (and 0) are drawn on the bottom edge"),
            std::string::npos);
  // The zero sits on the bottom edge; 300 J sits between 10^2 and 10^3 (at 2.48 decades of
  // 6 above the floor).
  const FrameBox f = frame_of(svg);
  const std::vector<std::string> lines = all(svg, R"re(<polyline [^>]*points="([^"]*)")re");
  ASSERT_EQ(lines.size(), 1u);
  const auto points = points_of(lines[0]);
  ASSERT_EQ(points.size(), values.size());
  EXPECT_NEAR(points[0][1], f.bottom, 0.05);
  const double decades = (std::log10(300.0) + 3.0) / 6.0;
  EXPECT_NEAR(points[1][1], f.bottom - decades * (f.bottom - f.top), 0.1);
  EXPECT_NEAR(points.back()[1], f.bottom, 0.05);  // 1e-3 J is the floor itself
}

TEST(PlotLogAxis, NotChosenForValuesWithinTwoDecadesOrBelowZero) {
  const std::string narrow = plot_svg(energy_plot(geometric(1.0, 3.0, 40)));
  EXPECT_EQ(narrow.find("log scale"), std::string::npos);
  EXPECT_EQ(narrow.find("⁰"), std::string::npos);
  const std::vector<std::string> ticks = tick_labels(narrow);
  EXPECT_NE(std::find(ticks.begin(), ticks.end(), "2.0"), ticks.end());

  std::vector<double> signed_values = geometric(1e-3, 300.0, 40);
  signed_values.push_back(-1.0);
  EXPECT_EQ(plot_svg(energy_plot(signed_values)).find("log scale"), std::string::npos);
  // An explicit linear axis stays linear whatever its values.
  Plot linear = energy_plot(geometric(1e-3, 300.0, 40));
  linear.y.scale = AxisScale::linear;
  EXPECT_EQ(plot_svg(linear).find("log scale"), std::string::npos);
}

TEST(PlotOverlap, ATraceOnAnotherIsDashedAndSaysSoInTheLegend) {
  Plot plot = energy_plot(geometric(1.0, 3.0, 40));
  plot.series.push_back(plot.series[0]);
  plot.series[1].name = "bullet-classic";
  plot.series[1].colour = palette_colour(Palette::runs, 1);
  const std::string svg = plot_svg(plot);
  const std::vector<std::string> lines = all(svg, R"re(<polyline ([^>]*)>)re");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].find("stroke-dasharray"), std::string::npos);
  EXPECT_NE(lines[1].find("stroke-dasharray=\"5 5\""), std::string::npos);
  EXPECT_NE(svg.find(">bullet-classic (over mycloth)</text>"), std::string::npos);

  // Within a pixel still counts; a third trace on both is dashed differently.
  for (PlotPoint& p : plot.series[1].points) p.y *= 1.001;
  plot.series.push_back(plot.series[0]);
  plot.series[2].name = "third";
  const std::string three = plot_svg(plot);
  EXPECT_NE(three.find(">third (over mycloth, bullet-classic)</text>"), std::string::npos);
  EXPECT_NE(three.find("stroke-dasharray=\"2 4\""), std::string::npos);
}

TEST(PlotOverlap, SeparateTracesStaySolidAndUnnamed) {
  Plot plot = energy_plot(geometric(1.0, 3.0, 40));
  plot.series.push_back(plot.series[0]);
  plot.series[1].name = "bullet-classic";
  // Together for the first fifth only: apart over most of the plot.
  for (std::size_t i = 8; i < plot.series[1].points.size(); ++i) plot.series[1].points[i].y += 0.5;
  const std::string svg = plot_svg(plot);
  EXPECT_EQ(svg.find("stroke-dasharray"), std::string::npos);
  EXPECT_EQ(svg.find("(over"), std::string::npos);
}

TEST(PlotShading, RangesAreShadedRectsBehindTheSeriesWithTheirLabels) {
  Plot plot = energy_plot(geometric(1.0, 3.0, 101));  // 0 to 1 s
  plot.shaded = {{0.0, 0.2, "fall"},
                 {0.2, 0.3, "impact"},
                 {0.3, 0.8, "settling"},
                 {0.8, 1.0, "rest"},
                 {2.0, 3.0, "beyond the axis"}};
  const std::string svg = plot_svg(plot);
  const FrameBox f = frame_of(svg);
  const std::regex shade_re(
      R"re(<rect x="([0-9.]+)" y="([0-9.]+)" width="([0-9.]+)" height="([0-9.]+)" fill="#[0-9a-f]{6}"><title>([^<]*)</title></rect>)re");
  std::vector<std::string> names;
  double next = f.left;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), shade_re);
       it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    names.push_back(m[5]);
    EXPECT_NEAR(std::stod(m[1]), next, 0.11) << m[5];  // one after the other
    next = std::stod(m[1]) + std::stod(m[3]);
    EXPECT_NEAR(std::stod(m[2]), f.top, 0.05);
    EXPECT_NEAR(std::stod(m[4]), f.bottom - f.top, 0.05);
    EXPECT_LT(m.position(0), svg.find("<polyline")) << "drawn behind the series";
  }
  EXPECT_EQ(names, (std::vector<std::string>{"fall", "impact", "settling", "rest"}));
  EXPECT_NEAR(next, f.right, 0.11);
  const std::vector<std::string> ticks = tick_labels(svg);
  for (const char* label : {"fall", "impact", "settling", "rest"}) {
    EXPECT_NE(std::find(ticks.begin(), ticks.end(), label), ticks.end()) << label;
  }
  EXPECT_EQ(svg.find("beyond the axis"), std::string::npos);
}

TEST(PlotErrorBand, FilledWhereFiniteAndNotWhereNaN) {
  Plot plot = energy_plot(std::vector<double>(21, 2.0));  // 0 to 0.2 s
  PlotSeries& series = plot.series[0];
  for (std::size_t i = 5; i <= 10; ++i) {
    series.points[i].lower = 1.5;
    series.points[i].upper = 2.5;
  }
  series.points[15].lower = 1.0;  // a lone finite band
  series.points[15].upper = 3.0;
  series.points[16].lower = 1.0;  // upper NaN: no band
  const std::string svg = plot_svg(plot);
  const std::vector<std::string> bands =
      all(svg, R"re(<polygon fill="#1f77b4" fill-opacity="0.2" points="([^"]*)")re");
  ASSERT_EQ(bands.size(), 2u);
  const FrameBox f = frame_of(svg);
  const double px_per_s = (f.right - f.left) / 0.2;
  const auto first = points_of(bands[0]);
  ASSERT_EQ(first.size(), 12u);  // 6 points forward along the lower limits, 6 back
  EXPECT_NEAR(first.front()[0], f.left + 0.05 * px_per_s, 0.05);
  EXPECT_NEAR(first[5][0], f.left + 0.10 * px_per_s, 0.05);
  const auto lone = points_of(bands[1]);
  ASSERT_EQ(lone.size(), 4u);
  EXPECT_NEAR((lone[0][0] + lone[1][0]) / 2, f.left + 0.15 * px_per_s, 0.05);
  // The band widens the axis: 1 and 3 are inside the plot area, and it lies behind the line.
  for (const auto& p : lone) {
    EXPECT_GE(p[1], f.top - 0.05);
    EXPECT_LE(p[1], f.bottom + 0.05);
  }
  EXPECT_LT(svg.find("<polygon"), svg.find("<polyline"));
  EXPECT_EQ(plot_svg(energy_plot(std::vector<double>(21, 2.0))).find("<polygon"),
            std::string::npos);
}

// The figure style draws the same shading and bands into its image.
TEST(PlotImage, DrawsShadedRangesAndErrorBands) {
  if (!std::filesystem::exists(kPlotFont)) GTEST_SKIP() << kPlotFont << " is not installed";
  Plot plot = energy_plot(geometric(1.0, 3.0, 101));  // 0 to 1 s, px 80 to 650
  plot.style = PlotStyle::figure;
  plot.shaded = {{0.0, 0.5, "fall"}};
  for (std::size_t i = 60; i <= 90; ++i) {
    plot.series[0].points[i].lower = plot.series[0].points[i].y - 0.2;
    plot.series[0].points[i].upper = plot.series[0].points[i].y + 0.2;
  }
  const render::Image image = plot_image(plot);
  const auto colour = [&](int x, int y) {
    const std::uint8_t* p = image.pixel(x, y);
    return render::Rgb{p[0], p[1], p[2]};
  };
  EXPECT_EQ(colour(120, 220), kShadeColours[0]);              // inside the shade, off grid and line
  EXPECT_EQ(colour(620, 220), (render::Rgb{255, 255, 255}));  // past it
  // 0.1 (11 px on an axis of 0 to 4 over 450 px) above the line at 0.75 s: the band, the
  // series' colour a fifth over white.
  const double value = std::pow(3.0, 0.75);
  const int y = static_cast<int>(500 - (value + 0.1) / 4.0 * 450);
  const render::Rgb band = colour(80 + static_cast<int>(0.75 * 570), y);
  const render::Rgb series = palette_colour(Palette::runs, 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(band[k], 0.8 * 255 + 0.2 * series[k], 1.0) << k;
}

// Two runs falling onto a plane: free fall, impact on the plane, then at rest on it.
SampledRun drop_run(const Model& model, const std::string& label, double offset) {
  SampledRun run;
  run.record.label = run.record.solver = run.record.spec = label;
  const double floor_y = model.planes.front().point.y();
  for (int k = 0; k <= model.frame_count; ++k) {
    const double t = k * model.frame_interval;
    const double impact = 0.1;
    std::vector<Vec3> x = model.initial_positions;
    std::vector<Vec3> v(x.size(), Vec3::Zero());
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (t < impact) {
        x[i].y() -= 0.5 * 9.8 * t * t;
        v[i].y() = -9.8 * t;
      } else {
        x[i].y() = floor_y + offset;
        v[i].y() = -9.8 * impact * std::exp(-60.0 * (t - impact));
      }
    }
    run.record.samples.push_back({k, t, energies(model, x, v), state_figures(model, x)});
    run.positions.push_back(std::move(x));
    run.velocities.push_back(std::move(v));
  }
  return run;
}

struct DropFixture {
  SceneDef scene;
  Model model;
  std::vector<SampledRun> runs;
  std::vector<PairSeries> pairs;

  DropFixture() {
    scene.cloth.num_width_points = 4;
    scene.cloth.num_height_points = 4;
    scene.planes.push_back({Vec3(0.0, -0.049, 0.0), Vec3::UnitY(), 0.5});
    scene.simulation.duration = 0.5;
    model = build_model(scene);
    runs.push_back(drop_run(model, "mycloth", 0.0));
    runs.push_back(drop_run(model, "bullet-classic", 0.003));
    pairs = compare_runs(model, runs, 1);
  }
};

TEST(ReportPlots, EveryPlotIsShadedWithTheFirstRunsPhases) {
  const DropFixture f;
  const std::string html = report_html(f.scene, f.model, f.runs, f.pairs, {});
  const std::size_t plots = all(html, R"re((<svg class="plot"))re").size();
  ASSERT_GT(plots, 5u);
  for (const char* phase : {"fall", "impact", "settling", "rest"}) {
    EXPECT_EQ(
        all(html, std::string(R"re(fill="#[0-9a-f]{6}"><title>()re") + phase + ")</title>").size(),
        plots)
        << phase;
  }
  EXPECT_NE(html.find("Shaded behind every plot: the phases of mycloth"), std::string::npos);
  // Kinetic energy from 0 through about 0.3 J to rest: a log axis.
  EXPECT_NE(html.find("log scale"), std::string::npos);
}

TEST(ReportPlots, ErrorBandsAroundThePairFiguresGiven) {
  const DropFixture f;
  const std::string plain = report_html(f.scene, f.model, f.runs, f.pairs, {});
  EXPECT_EQ(plain.find("<polygon"), std::string::npos);
  EXPECT_EQ(plain.find("error bar e_a + e_b"), std::string::npos);

  ReportSections sections;
  std::vector<double> half_widths(f.pairs[0].metrics.size(), NAN);
  for (std::size_t k = 10; k < 20; ++k) half_widths[k] = 1e-3;  // m
  sections.error_bands.push_back({{"rms", half_widths}});
  const std::string html = report_html(f.scene, f.model, f.runs, f.pairs, {}, sections);
  ASSERT_EQ(all(html, R"re((<polygon))re").size(), 1u);
  const std::size_t band = html.find("<polygon");
  const std::size_t plot = html.rfind("<svg", band);
  EXPECT_NE(html.find("aria-label=\"RMS vertex distance\"", plot), std::string::npos);
  EXPECT_LT(html.find("aria-label=\"RMS vertex distance\"", plot), band);
  const std::string points = all(html.substr(band), R"re(points="([^"]*)")re").front();
  EXPECT_EQ(points_of(points).size(), 20u);  // frames 10 to 19, forward and back
  EXPECT_NE(html.find("error bar e_a + e_b"), std::string::npos);
}

}  // namespace
}  // namespace clothcmp
