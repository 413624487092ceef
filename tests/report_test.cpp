// report.html: its content on small synthetic runs (one plot per figure, escaping,
// inline pictures, no external reference, determinism, plots inside their axes), and the
// page opened in headless Chromium: no console error, every picture and plot has a size.
#include "compare/comparison/report.h"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace clothcmp {
namespace {

SceneDef small_scene() {
  SceneDef scene;
  scene.source = "scenes/<odd & name>.json";
  scene.cloth.num_width_points = 5;
  scene.cloth.num_height_points = 4;
  scene.spheres.push_back({Vec3(0.5, -0.2, 0.5), 0.2, 0.3});
  scene.planes.push_back({Vec3(0.0, -0.4, 0.0), Vec3::UnitY(), 0.5});
  scene.simulation.duration = 10.0 / 90.0;
  return scene;
}

// The cloth falling freely, `fall_scale` times faster than gravity would drop it, with
// an x wave so the strain changes; `frames` output frames from 0.
SampledRun falling_run(const Model& model, const std::string& solver, double fall_scale,
                       int frames) {
  constexpr int kStepsPerFrame = 10;
  SampledRun run;
  run.record.label = solver;
  run.record.solver = solver;
  run.record.spec = solver;
  run.record.settings = {{"dt", model.frame_interval / kStepsPerFrame},
                         {"note", "<b>bold</b> & more"}};
  run.record.wall_seconds = 0.25 * fall_scale;
  run.record.steps = static_cast<std::int64_t>(frames - 1) * kStepsPerFrame;
  for (int k = 0; k < frames; ++k) {
    const double t = k * model.frame_interval;
    std::vector<Vec3> x = model.initial_positions;
    std::vector<Vec3> v(x.size(), Vec3::Zero());
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i].y() -= 0.5 * 9.8 * fall_scale * t * t;
      x[i].x() *= 1.0 + 0.01 * fall_scale * k;
      v[i].y() = -9.8 * fall_scale * t;
    }
    run.record.samples.push_back({k, t, energies(model, x, v), state_figures(model, x)});
    run.positions.push_back(std::move(x));
    run.velocities.push_back(std::move(v));
  }
  return run;
}

// A real PNG of the given size (a colour gradient), encoded with libpng.
std::string png_image(int width, int height) {
  std::string bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_set_write_fn(
      png, &bytes,
      [](png_structp p, png_bytep data, png_size_t n) {
        static_cast<std::string*>(png_get_io_ptr(p))
            ->append(reinterpret_cast<const char*>(data), n);
      },
      [](png_structp) {});
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  std::vector<png_byte> line(3 * width);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      line[3 * x] = static_cast<png_byte>(255 * x / std::max(1, width - 1));
      line[3 * x + 1] = static_cast<png_byte>(255 * y / std::max(1, height - 1));
      line[3 * x + 2] = 128;
    }
    png_write_row(png, line.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

struct Fixture {
  SceneDef scene = small_scene();
  Model model = build_model(scene);
  std::vector<SampledRun> runs;
  std::vector<PairSeries> pairs;
  std::vector<ReportImage> images;

  Fixture() {
    const int frames = model.frame_count + 1;
    runs.push_back(falling_run(model, "mycloth", 1.0, frames));
    runs.push_back(falling_run(model, "bullet-classic", 1.2, frames));
    SampledRun failed = falling_run(model, "evil<&>\"solver", 1.5, frames / 2);
    failed.record.failure = Failure::at(0.05, 7, "non-finite <position>", "non_finite");
    runs.push_back(std::move(failed));
    pairs = compare_runs(model, runs, 1);
    images.push_back({"frame 0 <first>", png_image(6, 4)});
    images.push_back({"frame 10", png_image(3, 5)});
  }

  std::string html() const { return report_html(scene, model, runs, pairs, images); }
};

// Spring kinds that carry force: those whose strain is measured and plotted.
int enabled_kinds(const Model& model) {
  int kinds = 0;
  for (int k = 0; k < kSpringKindCount; ++k) {
    if (model.kind_enabled[k] && model.kind_stiffness[k] > 0.0) ++kinds;
  }
  return kinds;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(Base64, MatchesRfc4648Vectors) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64_encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode(std::string("\x00\xff\xfe\x80", 4)), "AP/+gA==");
}

TEST(HtmlEscape, EscapesEveryMarkupCharacter) {
  EXPECT_EQ(html_escape("<a href='x'>&\"</a>"), "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;");
  EXPECT_EQ(html_escape("plain text 1.5 m"), "plain text 1.5 m");
}

TEST(Report, HasOnePlotPerFigure) {
  const Fixture f;
  const std::string html = f.html();
  const int kinds = enabled_kinds(f.model);
  ASSERT_GT(kinds, 0);
  const std::size_t colliders = f.model.spheres.size() + f.model.planes.size();
  // 4 energy terms, 5 position differences, two per collider (penetration, contact), one
  // per spring kind, two shape figures (centre-of-mass height, drape coefficient).
  EXPECT_EQ(count(html, "<svg class=\"plot\""), 4 + 5 + 2 * colliders + kinds + 2);
  EXPECT_EQ(count(html, "<svg"), count(html, "</svg>"));
  EXPECT_EQ(count(html, "<svg"), count(html, "<svg class=\"plot\""));
}

TEST(Report, EscapesNamesAndSettings) {
  const Fixture f;
  const std::string html = f.html();
  EXPECT_EQ(html.find("evil<&>"), std::string::npos);
  EXPECT_NE(html.find("evil&lt;&amp;&gt;&quot;solver"), std::string::npos);
  EXPECT_EQ(html.find("<b>bold"), std::string::npos);
  EXPECT_NE(html.find("&lt;b&gt;bold&lt;/b&gt; &amp; more"), std::string::npos);
  EXPECT_EQ(html.find("<odd & name>"), std::string::npos);
  EXPECT_NE(html.find("scenes/&lt;odd &amp; name&gt;.json"), std::string::npos);
  EXPECT_EQ(html.find("<first>"), std::string::npos);
  EXPECT_NE(html.find("non-finite &lt;position&gt;"), std::string::npos);
}

TEST(Report, EmbedsImagesAndReferencesNothingOutside) {
  const Fixture f;
  const std::string html = f.html();
  for (const ReportImage& image : f.images) {
    EXPECT_NE(html.find("src=\"data:image/png;base64," + base64_encode(image.png_bytes) + "\""),
              std::string::npos);
  }
  EXPECT_EQ(count(html, "<img "), f.images.size());
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
}

TEST(Report, ShowsEverySolverSettingsAndSummaryRows) {
  const Fixture f;
  const std::string html = f.html();
  for (const SampledRun& run : f.runs)
    EXPECT_NE(html.find(html_escape(run.record.solver)), std::string::npos);
  EXPECT_NE(html.find("&quot;dt&quot;"), std::string::npos);
  EXPECT_NE(html.find("failed at t = 0.05 s, vertex 7"), std::string::npos);
  EXPECT_NE(html.find("(failed)"), std::string::npos);  // the failed run's legend entry
  // One summary table per pair, each with the pair's figures.
  EXPECT_EQ(count(html, "<td>RMS vertex distance</td>"), f.pairs.size());
  EXPECT_EQ(count(html, "<td>Hausdorff distance</td>"), f.pairs.size());
  EXPECT_EQ(count(html, "<td>penetration into sphere 0</td>"), 2 * f.pairs.size());  // of a, of b
}

TEST(Report, IsDeterministic) {
  const Fixture f;
  EXPECT_EQ(f.html(), f.html());
  const Fixture g;
  EXPECT_EQ(f.html(), g.html());
}

// Checks every plot of a page: each polyline point lies inside its axes' frame, no
// coordinate or tick is non-finite; returns the number of points of every line.
std::vector<std::size_t> check_plots(const std::string& html) {
  const std::regex frame_re(R"re(<rect class="frame" x="([0-9.]+)" y="([0-9.]+)")re"
                            R"re( width="([0-9.]+)" height="([0-9.]+)")re");
  const std::regex line_re(R"re(<polyline [^>]*points="([^"]*)")re");
  std::vector<std::size_t> lines;
  for (std::size_t at = html.find("<svg"); at != std::string::npos;
       at = html.find("<svg", at + 1)) {
    const std::string svg = html.substr(at, html.find("</svg>", at) - at);
    EXPECT_EQ(svg.find("nan"), std::string::npos);
    EXPECT_EQ(svg.find("inf"), std::string::npos);
    std::smatch frame;
    if (!std::regex_search(svg, frame, frame_re)) {
      ADD_FAILURE() << "a plot without axes";
      continue;
    }
    const double x0 = std::stod(frame[1]), y0 = std::stod(frame[2]);
    const double x1 = x0 + std::stod(frame[3]), y1 = y0 + std::stod(frame[4]);
    for (auto it = std::sregex_iterator(svg.begin(), svg.end(), line_re);
         it != std::sregex_iterator(); ++it) {
      std::istringstream points((*it)[1].str());
      std::string point;
      std::size_t n = 0;
      while (points >> point) {
        const std::size_t comma = point.find(',');
        EXPECT_NE(comma, std::string::npos) << point;
        if (comma == std::string::npos) break;
        const double x = std::stod(point.substr(0, comma)), y = std::stod(point.substr(comma + 1));
        EXPECT_GE(x, x0 - 0.05);
        EXPECT_LE(x, x1 + 0.05);
        EXPECT_GE(y, y0 - 0.05);
        EXPECT_LE(y, y1 + 0.05);
        ++n;
      }
      lines.push_back(n);
    }
  }
  return lines;
}

TEST(Report, LinesStayInsideTheirAxesWithAPointPerFrame) {
  const Fixture f;
  const std::vector<std::size_t> lines = check_plots(f.html());
  ASSERT_FALSE(lines.empty());
  for (const std::size_t n : lines) {
    EXPECT_TRUE(n == f.runs[0].positions.size() || n == f.runs[2].positions.size()) << n;
  }
}

// Identical runs: every difference is 0 at every frame, and the flat lines still get
// finite axes around them.
TEST(Report, IdenticalRunsGiveFlatDifferencesOnFiniteAxes) {
  Fixture f;
  f.runs.resize(1);
  f.runs.push_back(f.runs[0]);
  f.runs[1].record.solver = "copy";
  f.runs[1].record.label = "copy";
  f.pairs = compare_runs(f.model, f.runs, 1);
  const std::string html = f.html();
  EXPECT_EQ(
      check_plots(html).size(),
      2 * (4 + 2 * (f.model.spheres.size() + f.model.planes.size()) + enabled_kinds(f.model) + 2) +
          5);
  const std::size_t rms = html.find("<td>RMS vertex distance</td>");
  ASSERT_NE(rms, std::string::npos);
  EXPECT_NE(html.find("<td class=\"num\">0</td><td class=\"num\">0</td>", rms), std::string::npos);
}

using test_files::read_text;

// Counts errors from the start of parsing (capture phase, so failed images count too) and
// writes what it measured after load into <body data-probe>, which --dump-dom prints.
constexpr const char* kProbe = R"(<script>
let probeErrors = 0;
addEventListener('error', () => { probeErrors++; }, true);
addEventListener('load', () => {
  const images = Array.from(document.images, (i) => {
    const r = i.getBoundingClientRect();
    return (i.complete ? i.naturalWidth + 'x' + i.naturalHeight : 'incomplete') +
           (r.width > 0 && r.height > 0 ? '' : ' hidden');
  });
  const plots = Array.from(document.querySelectorAll('svg.plot'));
  const shown = plots.filter((s) => {
    const r = s.getBoundingClientRect();
    return r.width > 0 && r.height > 0;
  });
  document.body.dataset.probe = 'errors=' + probeErrors + ' images=' + images.join(',') +
                                ' plots=' + shown.length + '/' + plots.length;
});
</script>
)";

TEST(ReportInChromium, LoadsWithoutConsoleErrorAndEveryImageHasASize) {
  const std::filesystem::path chromium = "/usr/bin/chromium";
  if (!std::filesystem::exists(chromium)) GTEST_SKIP() << chromium << " is not installed";
  const Fixture f;
  std::string html = f.html();
  const std::size_t head = html.find("<head>");
  ASSERT_NE(head, std::string::npos);
  html.insert(head + 6, kProbe);

  const ScratchDir scratch("report_test");
  const std::filesystem::path& dir = scratch.path();
  std::filesystem::create_directories(dir / "profile");
  const std::filesystem::path page = dir / "report.html";
  std::ofstream(page, std::ios::binary) << html;

  // A fresh profile and every background service off, so nothing but the page runs; the
  // virtual time budget lets the load event fire before the DOM is dumped.
  const std::string command =
      "timeout 60 " + chromium.string() +
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --disable-extensions --user-data-dir=" +
      (dir / "profile").string() +
      " --enable-logging=stderr --v=0 --virtual-time-budget=5000 --dump-dom file://" +
      page.string() + " > " + (dir / "dom.html").string() + " 2> " + (dir / "log.txt").string();
  const int status = std::system(command.c_str());
  const std::string dom = read_text(dir / "dom.html");
  const std::string log = read_text(dir / "log.txt");
  ASSERT_EQ(status, 0) << command << "\n" << log;

  // Chromium logs every console message of the page as "...:CONSOLE:<line>] ...".
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_EQ(line.find(":CONSOLE"), std::string::npos) << line;
  }
  const std::regex probe_re("data-probe=\"([^\"]*)\"");
  std::smatch probe;
  ASSERT_TRUE(std::regex_search(dom, probe, probe_re)) << "the page did not finish loading\n"
                                                       << log;
  const int kinds = enabled_kinds(f.model);
  const std::size_t plots =
      4 + 5 + 2 * (f.model.spheres.size() + f.model.planes.size()) + kinds + 2;
  EXPECT_EQ(probe[1].str(),
            "errors=0 images=6x4,3x5 plots=" + std::to_string(plots) + "/" + std::to_string(plots));
}

}  // namespace
}  // namespace clothcmp
