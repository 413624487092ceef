// The offscreen renderer on CS184's sphere scene: pictures have the asked size, show the
// cloth where the camera looks, change with the label and the shading, and are
// bit-identical when drawn twice.
#include "compare/draw/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "scratch_dir.h"

namespace clothcmp::render {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 240, kHeight = 180;

Model sphere_model() {
  return build_model(load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/sphere.json"));
}

RenderOptions small_options(Shading shading) {
  RenderOptions options;
  options.panel_width = kWidth;
  options.panel_height = kHeight;
  options.shading = shading;
  return options;
}

int count_differences(const Image& a, const Image& b) {
  int count = 0;
  for (std::size_t i = 0; i < a.rgb.size(); i += 3) {
    if (a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2])
      ++count;
  }
  return count;
}

bool is_colour(const std::uint8_t* p, int r, int g, int b, int tolerance = 1) {
  return std::abs(p[0] - r) <= tolerance && std::abs(p[1] - g) <= tolerance &&
         std::abs(p[2] - b) <= tolerance;
}

TEST(Render, PictureHasTheSizeAndShowsTheFlatClothWhereTheCameraLooks) {
  const Model model = sphere_model();
  Renderer renderer(small_options(Shading::normals));
  const Panel panel{model.initial_positions, "", {}};
  const Camera camera = camera_for_panels(model, {&panel, 1}, renderer.options());
  const Image image = renderer.render_panel(model, panel, camera, 0.0);
  ASSERT_EQ(image.width, kWidth);
  ASSERT_EQ(image.height, kHeight);
  ASSERT_EQ(image.rgb.size(), 3u * kWidth * kHeight);

  // The flat cloth's normal is +y, so its pixels are exactly (n + 1) / 2 = (128, 255, 128).
  int cloth_pixels = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) cloth_pixels += is_colour(image.pixel(x, y), 128, 255, 128);
  }
  EXPECT_GT(cloth_pixels, kWidth * kHeight / 10);
  EXPECT_LT(cloth_pixels, kWidth * kHeight);

  // The camera looks at the middle of the scene's box, the middle of the cloth shows
  // cloth, and the whole cloth is in the picture.
  const Box box = scene_box(model, model.initial_positions);
  const auto [mx, my] = project_to_pixel(camera, kWidth, kHeight, 0.5 * (box.lo + box.hi));
  EXPECT_NEAR(mx, kWidth / 2.0, 1e-6);
  EXPECT_NEAR(my, kHeight / 2.0, 1e-6);
  const auto [cx, cy] = project_to_pixel(camera, kWidth, kHeight, Vec3(0.5, 1.0, 0.5));
  ASSERT_GT(cx, 0.0);
  ASSERT_LT(cx, kWidth);
  ASSERT_GT(cy, 0.0);
  ASSERT_LT(cy, kHeight);
  EXPECT_TRUE(is_colour(image.pixel(static_cast<int>(cx), static_cast<int>(cy)), 128, 255, 128));
  for (const Vec3& corner : {Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(0, 1, 1), Vec3(1, 1, 1)}) {
    const auto [x, y] = project_to_pixel(camera, kWidth, kHeight, corner);
    EXPECT_GT(x, 0.0);
    EXPECT_LT(x, kWidth);
    EXPECT_GT(y, 0.0);
    EXPECT_LT(y, kHeight);
  }
}

// The colliders are drawn and lit: the sphere's middle (not under the flat cloth from this
// camera) is a lit grey, and a plane fills the view below a cloth.
TEST(Render, CollidersAreDrawnAndLit) {
  const Model sphere_scene = sphere_model();
  Renderer renderer(small_options(Shading::phong));
  const Panel panel{sphere_scene.initial_positions, "", {}};
  const Camera camera = camera_for_panels(sphere_scene, {&panel, 1}, renderer.options());
  const Image image = renderer.render_panel(sphere_scene, panel, camera, 0.0);
  const auto [sx, sy] = project_to_pixel(camera, kWidth, kHeight, sphere_scene.spheres[0].origin);
  const std::uint8_t* p = image.pixel(static_cast<int>(sx), static_cast<int>(sy));
  EXPECT_GT(p[0], 80);  // well above the ambient-only level of an unlit side
  EXPECT_LT(std::abs(p[0] - p[1]) + std::abs(p[1] - p[2]), 20);  // grey, not cloth blue

  const Model plane_scene =
      build_model(load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/plane.json"));
  const Panel on_plane{plane_scene.initial_positions, "", {}};
  const Camera plane_camera = camera_for_panels(plane_scene, {&on_plane, 1}, renderer.options());
  const Image with_plane = renderer.render_panel(plane_scene, on_plane, plane_camera, 0.0);
  Model no_plane = plane_scene;
  no_plane.planes.clear();
  const Image without_plane = renderer.render_panel(no_plane, on_plane, plane_camera, 0.0);
  // Everything around the cloth changes: the bottom row is floor instead of background.
  for (int x = 0; x < kWidth; x += 7) {
    EXPECT_FALSE(is_colour(with_plane.pixel(x, kHeight - 1), without_plane.pixel(x, kHeight - 1)[0],
                           without_plane.pixel(x, kHeight - 1)[1],
                           without_plane.pixel(x, kHeight - 1)[2], 4))
        << x;
  }
}

TEST(Render, SamePictureTwiceIsBitIdentical) {
  const Model model = sphere_model();
  std::vector<Vec3> draped = model.initial_positions;
  for (Vec3& p : draped)
    p.y() = 0.45 + 0.3 * std::cos(3.0 * (p.x() - 0.5)) * std::cos(3.0 * (p.z() - 0.5));
  const std::vector<Panel> panels{{model.initial_positions, "mycloth  t = 0.000 s", {}},
                                  {draped, "bullet-classic  t = 1.000 s", {}}};
  const RenderOptions options = small_options(Shading::phong);
  Renderer first(options);
  const Camera camera = camera_for_panels(model, panels, options);
  const std::string a = encode_png(first.side_by_side(model, panels, camera));
  const std::string b = encode_png(first.side_by_side(model, panels, camera));
  Renderer second(options);
  const std::string c = encode_png(second.side_by_side(model, panels, camera));
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);

  // And the file on disk holds those bytes and reads back to the same picture.
  const ScratchDir scratch("render_test");
  const fs::path& dir = scratch.path();
  const Image picture = second.side_by_side(model, panels, camera);
  write_png(dir / "side_by_side.png", picture);
  const Image back = read_png(dir / "side_by_side.png");
  EXPECT_EQ(back.width, 2 * kWidth + 2);
  EXPECT_EQ(back.height, kHeight);
  EXPECT_EQ(back.rgb, picture.rgb);
}

TEST(Render, LabelChangesPixelsInTheTopLeftOnly) {
  const Model model = sphere_model();
  Renderer renderer(small_options(Shading::phong));
  const Panel plain{model.initial_positions, "", {}};
  const Panel labelled{model.initial_positions, "mycloth  t = 1.500 s", {}};
  const Camera camera = camera_for_panels(model, {&plain, 1}, renderer.options());
  const Image a = renderer.render_panel(model, plain, camera, 0.0);
  const Image b = renderer.render_panel(model, labelled, camera, 0.0);
  EXPECT_GT(count_differences(a, b), 100);
  for (int y = kHeight / 3; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      ASSERT_TRUE(
          is_colour(a.pixel(x, y), b.pixel(x, y)[0], b.pixel(x, y)[1], b.pixel(x, y)[2], 0));
    }
  }
  const Panel other{model.initial_positions, "bullet-deformable  t = 1.500 s", {}};
  EXPECT_GT(count_differences(b, renderer.render_panel(model, other, camera, 0.0)), 50);
}

TEST(Render, ShadingModesDiffer) {
  const Model model = sphere_model();
  const Panel panel{model.initial_positions, "", {}};
  std::vector<Image> images;
  for (Shading shading : {Shading::normals, Shading::phong, Shading::texture, Shading::wireframe}) {
    EXPECT_EQ(parse_shading(shading_name(shading)), shading);
    Renderer renderer(small_options(shading));
    const Camera camera = camera_for_panels(model, {&panel, 1}, renderer.options());
    images.push_back(renderer.render_panel(model, panel, camera, 0.0));
    std::set<std::array<std::uint8_t, 3>> colours;
    const Image& image = images.back();
    for (std::size_t i = 0; i < image.rgb.size(); i += 3) {
      colours.insert({image.rgb[i], image.rgb[i + 1], image.rgb[i + 2]});
    }
    EXPECT_GT(colours.size(), 20u) << shading_name(shading);  // not blank
  }
  for (std::size_t i = 0; i < images.size(); ++i) {
    for (std::size_t j = i + 1; j < images.size(); ++j) {
      EXPECT_GT(count_differences(images[i], images[j]), kWidth * kHeight / 20) << i << " " << j;
    }
  }
  EXPECT_THROW(parse_shading("toon"), clothcmp::BadInput);
}

TEST(Render, UserTextureColoursTheCloth) {
  const Model model = sphere_model();
  const ScratchDir scratch("render_test");
  const fs::path& dir = scratch.path();
  Image red(8, 8);
  for (std::size_t i = 0; i < red.rgb.size(); i += 3) red.rgb[i] = 255;
  write_png(dir / "red.png", red);
  RenderOptions options = small_options(Shading::texture);
  options.texture = dir / "red.png";
  Renderer renderer(options);
  const Panel panel{model.initial_positions, "", {}};
  const Camera camera = camera_for_panels(model, {&panel, 1}, options);
  const Image image = renderer.render_panel(model, panel, camera, 0.0);
  const auto [cx, cy] = project_to_pixel(camera, kWidth, kHeight, Vec3(0.5, 1.0, 0.5));
  const std::uint8_t* p = image.pixel(static_cast<int>(cx), static_cast<int>(cy));
  EXPECT_GT(p[0], 60);
  EXPECT_GT(p[0], p[1] + 40);  // green and blue come only from the specular term
  EXPECT_THROW(
      {
        RenderOptions bad = options;
        bad.texture = dir / "missing.png";
        Renderer broken(bad);
      },
      std::runtime_error);
}

// CRC-32 of PNG chunks (ISO 3309), for crafting a header.
std::uint32_t png_crc(const std::string& bytes) {
  std::uint32_t crc = 0xffffffffu;
  for (const unsigned char c : bytes) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xffffffffu;
}

std::string big_endian(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}

// A texture whose header declares 40000 x 40000 pixels (4.8 GB decoded) is refused from
// its header, as bad input, before anything is allocated for it.
TEST(Render, AHugeTextureIsRefusedFromItsHeader) {
  const ScratchDir scratch("render_test");
  const fs::path& dir = scratch.path();
  const std::string ihdr = "IHDR" + big_endian(40000) + big_endian(40000) +
                           std::string{8, 2, 0, 0, 0};  // 8-bit RGB, no interlace
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + big_endian(13) + ihdr +
                          big_endian(png_crc(ihdr)) + big_endian(2) + "IDAT\x78\x9c" +
                          big_endian(png_crc("IDAT\x78\x9c")) + big_endian(0) + "IEND" +
                          big_endian(png_crc("IEND"));
  {
    std::ofstream out(dir / "huge.png", std::ios::binary);
    out << png;
  }
  RenderOptions options = small_options(Shading::texture);
  options.texture = dir / "huge.png";
  try {
    Renderer renderer(options);
    ADD_FAILURE() << "the texture was accepted";
  } catch (const clothcmp::BadInput& error) {
    EXPECT_NE(std::string(error.what()).find("at most 8192 x 8192"), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("40000 x 40000"), std::string::npos) << error.what();
  }
}

TEST(Render, HeatmapAddsAColourBarAndColoursByValue) {
  const Model model = sphere_model();
  std::vector<double> heat(model.vertex_count());
  for (int i = 0; i < model.vertex_count(); ++i) heat[i] = 0.02 * (i % model.nw) / (model.nw - 1);
  const std::vector<Panel> panels{{model.initial_positions, "a", heat},
                                  {model.initial_positions, "b", heat}};
  const RenderOptions options = small_options(Shading::normals);
  Renderer renderer(options);
  const Camera camera = camera_for_panels(model, panels, options);
  const Image image = renderer.side_by_side(model, panels, camera);
  EXPECT_GT(image.width, 2 * kWidth + 2 + 20);  // room for the bar
  // The bar's top is the colour map's top, its bottom the map's bottom.
  const auto top = heat_colour(1.0), bottom = heat_colour(0.0);
  int top_pixels = 0, bottom_pixels = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 2 * kWidth + 2; x < image.width; ++x) {
      top_pixels += is_colour(image.pixel(x, y), top[0], top[1], top[2], 0);
      bottom_pixels += is_colour(image.pixel(x, y), bottom[0], bottom[1], bottom[2], 0);
    }
  }
  EXPECT_GT(top_pixels, 5);
  EXPECT_GT(bottom_pixels, 5);
  // The two panels show the same values, so they differ only in their labels.
  int different = 0;
  for (int y = kHeight / 3; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const std::uint8_t* a = image.pixel(x, y);
      const std::uint8_t* b = image.pixel(x + kWidth + 2, y);
      different += !is_colour(a, b[0], b[1], b[2], 0);
    }
  }
  EXPECT_EQ(different, 0);
  const auto low = heat_colour(0.0), high = heat_colour(1.0);
  EXPECT_NE(low, high);
}

}  // namespace
}  // namespace clothcmp::render
