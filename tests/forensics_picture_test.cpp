// `clothcmp render RUN_DIR --forensics` on a fake failed run (a 10x10 cloth over CS184's
// sphere, ten states falling, the last with one vertex at NaN and one 1000 km up): the
// picture has its size, its panels differ, the camera still frames the cloth, the failing
// vertex is marked, and runs without forensics or with a broken summary are refused with
// one line and exit 2.
#include "compare/stability/forensics_picture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_process.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "core/text.h"
#include "scratch_dir.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 160, kHeight = 120;
constexpr int kStates = 10;
constexpr int kNanVertex = 55;  // near the middle of the 10x10 grid
constexpr int kFarVertex = 99;  // a corner, flung to y = 1e6 m
constexpr std::int64_t kFirstStep = 100, kStepsApart = 10;

nlohmann::json failed_summary(const fs::path& scene, int vertex, const std::string& rule) {
  return {{"scene", scene.string()},
          {"label", "fake"},
          {"solver", "mycloth"},
          {"status", "failed"},
          {"failure",
           {{"time", (kFirstStep + (kStates - 1) * kStepsApart) / 900.0},
            {"step", kFirstStep + (kStates - 1) * kStepsApart},
            {"vertex", vertex},
            {"rule", rule},
            {"reason", "vertex " + std::to_string(vertex) + " left the scene"},
            {"value", nullptr},
            {"bound", 100.0}}},
          {"forensics", {{"file", "forensics.bin"}, {"states", kStates}}}};
}

// A run directory, removed with the FakeRun: a 10x10 copy of CS184's sphere scene,
// summary.json and forensics.bin.
struct FakeRun {
  explicit FakeRun(const std::string& name)
      : scratch("forensics_test_" + name), dir(scratch.path()) {}
  ScratchDir scratch;
  fs::path dir;
  Model model;
};

FakeRun write_fake_run(const std::string& name, int failing_vertex = kNanVertex,
                       const std::string& rule = "non_finite") {
  FakeRun run(name);
  std::ifstream in(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/sphere.json");
  nlohmann::json scene = nlohmann::json::parse(in);
  scene["cloth"]["num_width_points"] = 10;
  scene["cloth"]["num_height_points"] = 10;
  cli_process::write_text(run.dir / "scene.json", scene.dump(2));
  run.model = build_model(load_scene((run.dir / "scene.json").string()));
  cli_process::write_text(run.dir / "summary.json",
                          failed_summary(run.dir / "scene.json", failing_vertex, rule).dump(2));

  StatesWriter writer(run.dir / "forensics.bin", run.model.vertex_count(), true);
  const std::vector<Vec3> still(run.model.vertex_count(), Vec3::Zero());
  for (int k = 0; k < kStates; ++k) {
    std::vector<Vec3> x = run.model.initial_positions;
    for (Vec3& p : x) {  // falling and sagging towards the sphere
      p.y() -= 0.04 * k + 0.03 * k * std::cos(3.0 * (p.x() - 0.5)) * std::cos(3.0 * (p.z() - 0.5));
    }
    if (k == kStates - 1) {
      x[kNanVertex] = Vec3::Constant(std::nan(""));
      x[kFarVertex].y() = 1e6;
    }
    const std::int64_t step = kFirstStep + k * kStepsApart;
    writer.append(step, step / 900.0, x, still);
  }
  writer.commit();
  return run;
}

ForensicsPictureOptions small_options(int count) {
  ForensicsPictureOptions options;
  options.render.panel_width = kWidth;
  options.render.panel_height = kHeight;
  options.count = count;
  return options;
}

int panel_x(int panel) { return panel * (kWidth + 2); }

bool same(const std::uint8_t* p, const std::array<std::uint8_t, 3>& c) {
  return p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
}

// Pixels of `colour` in one panel of the picture.
int count_colour(const render::Image& image, int panel, const std::array<std::uint8_t, 3>& colour) {
  int n = 0;
  for (int y = forensics_header_height(kHeight); y < image.height; ++y) {
    for (int x = panel_x(panel); x < panel_x(panel) + kWidth; ++x)
      n += same(image.pixel(x, y), colour);
  }
  return n;
}

// Pixels that differ between two panels, below their labels.
int panel_differences(const render::Image& image, int a, int b) {
  int n = 0;
  for (int y = forensics_header_height(kHeight) + kHeight / 3; y < image.height; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const std::uint8_t* p = image.pixel(panel_x(a) + x, y);
      n += !same(image.pixel(panel_x(b) + x, y), {p[0], p[1], p[2]});
    }
  }
  return n;
}

TEST(ForensicsPicture, PicksSpreadEvenlyAndEndWithTheFailingState) {
  EXPECT_EQ(forensics_picks(10, 6), (std::vector<std::size_t>{0, 2, 4, 5, 7, 9}));
  EXPECT_EQ(forensics_picks(30, 6), (std::vector<std::size_t>{0, 6, 12, 17, 23, 29}));
  EXPECT_EQ(forensics_picks(4, 6), (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(forensics_picks(10, 1), (std::vector<std::size_t>{9}));
  EXPECT_EQ(forensics_picks(1, 6), (std::vector<std::size_t>{0}));
}

TEST(ForensicsPicture, BulkBoxIgnoresFarAndNonFiniteVertices) {
  std::vector<Vec3> x;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) x.emplace_back(0.25 * i, 1.0, 0.25 * j);
  }
  x[3].y() = 1e6;
  x[7] = Vec3::Constant(std::nan(""));
  x[8].x() = std::numeric_limits<double>::infinity();
  const render::Box box = bulk_box(x);
  EXPECT_NEAR(box.lo.x(), 0.0, 1e-12);
  EXPECT_NEAR(box.hi.x(), 1.0, 1e-12);
  EXPECT_NEAR(box.hi.y(), 1.0, 1e-12);
  EXPECT_TRUE(bulk_box(std::vector<Vec3>(3, Vec3::Constant(std::nan("")))).empty());
}

TEST(ForensicsPicture, DrawsTheLeadUpWithTheFailingVertexMarked) {
  const FakeRun run = write_fake_run("api");
  const Forensics forensics = read_forensics(run.dir, run.model);
  EXPECT_EQ(forensics.label, "fake");
  EXPECT_EQ(forensics.failure.rule, "non_finite");
  EXPECT_EQ(forensics.failure.vertex, kNanVertex);
  EXPECT_TRUE(std::isnan(forensics.failure.value));
  EXPECT_EQ(forensics.failure.bound, 100.0);
  ASSERT_EQ(forensics.states.size(), static_cast<std::size_t>(kStates));

  const int count = 4;
  const fs::path png = draw_forensics(run.model, forensics, small_options(count), run.dir);
  EXPECT_EQ(png, run.dir / "forensics.png");
  const render::Image image = render::read_png(png);
  EXPECT_EQ(image.width, count * kWidth + (count - 1) * 2);
  EXPECT_EQ(image.height, forensics_header_height(kHeight) + kHeight);
  EXPECT_FALSE(fs::exists(run.dir / "forensics.png.tmp"));

  // The cloth moves between the states drawn.
  for (int i = 0; i + 1 < count; ++i) EXPECT_GT(panel_differences(image, i, i + 1), 200) << i;
  // The failing vertex is marked in every panel: where it is, and in the last panel
  // (where it is NaN) where it last was finite.
  for (int i = 0; i < count; ++i) EXPECT_GT(count_colour(image, i, kFailingVertexColour), 10) << i;
  // The vertex 1000 km up does not shrink the cloth: the last panel shows about as much
  // cloth (anything but the background) as the first.
  const std::array<std::uint8_t, 3> background{40, 43, 48};
  const int area = kWidth * kHeight;
  const int first = area - count_colour(image, 0, background);
  const int last = area - count_colour(image, count - 1, background);
  EXPECT_GT(first, area / 10);
  EXPECT_GT(last, first / 2);

  // Drawn twice, the same bytes.
  EXPECT_EQ(render::encode_png(forensics_picture(run.model, forensics, small_options(count))),
            cli_process::read_text(png));
}

TEST(ForensicsPicture, AVertexFarOffViewIsMarkedOnTheEdge) {
  const FakeRun run = write_fake_run("far", kFarVertex, "escape");
  const Forensics forensics = read_forensics(run.dir, run.model);
  const render::Image image = forensics_picture(run.model, forensics, small_options(2));
  EXPECT_GT(count_colour(image, 1, kFailingVertexColour), 10);
}

TEST(ForensicsPicture, BrokenForensicsAreBadInputNamingTheFileAndField) {
  const FakeRun run = write_fake_run("broken");
  const auto message_of = [&](const nlohmann::json& summary) {
    cli_process::write_text(run.dir / "summary.json", summary.dump());
    try {
      read_forensics(run.dir, run.model);
    } catch (const BadInput& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  nlohmann::json summary = failed_summary(run.dir / "scene.json", kNanVertex, "non_finite");
  nlohmann::json s = summary;
  s["status"] = "ok";
  EXPECT_NE(message_of(s).find("status is \"ok\""), std::string::npos);
  s = summary;
  s.erase("forensics");
  EXPECT_NE(message_of(s).find("summary.json: /forensics: expected an object"), std::string::npos);
  s = summary;
  s["failure"].erase("rule");
  EXPECT_NE(message_of(s).find("summary.json: /failure/rule: expected a string, got nothing"),
            std::string::npos);
  s = summary;
  s["failure"]["step"] = "many";
  EXPECT_NE(message_of(s).find("/failure/step: expected an integer"), std::string::npos);
  s = summary;
  s["failure"]["vertex"] = 100;
  EXPECT_NE(message_of(s).find("/failure/vertex"), std::string::npos);
  s = summary;
  s["forensics"]["file"] = "../../etc/passwd";
  EXPECT_NE(message_of(s).find("/forensics/file"), std::string::npos);
  s = summary;
  s["failure"]["step"] = 123;
  EXPECT_NE(message_of(s).find("failing step 123"), std::string::npos);
  s = summary;
  s["forensics"]["file"] = "missing.bin";
  EXPECT_NE(message_of(s).find("missing.bin: cannot open"), std::string::npos);
}

TEST(ForensicsPicture, CommandWritesThePictureAndRefusesRunsWithoutForensics) {
  const FakeRun run = write_fake_run("cli");
  const fs::path out = run.dir / "pictures";
  const cli_process::Result drawn =
      cli_process::run(CLOTHCMP_BINARY,
                       {"render", run.dir.string(), "--forensics", "--count", "3", "--panel-size",
                        std::to_string(kWidth), std::to_string(kHeight), "-o", out.string()},
                       run.dir);
  ASSERT_EQ(drawn.exit_code, 0) << drawn.err;
  const render::Image image = render::read_png(out / "forensics.png");
  EXPECT_EQ(image.width, 3 * kWidth + 2 * 2);
  EXPECT_EQ(image.height, forensics_header_height(kHeight) + kHeight);

  // A run that did not fail: one line, exit 2, nothing drawn.
  nlohmann::json ok = failed_summary(run.dir / "scene.json", -1, "");
  ok["status"] = "ok";
  ok["failure"] = nullptr;
  ok.erase("forensics");
  cli_process::write_text(run.dir / "summary.json", ok.dump(2));
  const fs::path none = run.dir / "none";
  const cli_process::Result refused = cli_process::run(
      CLOTHCMP_BINARY, {"render", run.dir.string(), "--forensics", "-o", none.string()}, run.dir);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_NE(refused.err.find("summary.json: status is \"ok\""), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(none / "forensics.png"));

  // --count means nothing without --forensics.
  const cli_process::Result count_alone =
      cli_process::run(CLOTHCMP_BINARY, {"render", run.dir.string(), "--count", "3"}, run.dir);
  EXPECT_EQ(count_alone.exit_code, 2);
}

}  // namespace
}  // namespace clothcmp
