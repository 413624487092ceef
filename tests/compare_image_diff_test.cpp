// Pictures compared with a per-channel tolerance, the heat picture of their difference,
// and a baseline picture read back through render::read_png.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "compare/regress/image_diff.h"
#include "core/text.h"
#include "scratch_dir.h"

namespace clothcmp {
namespace {

namespace fs = std::filesystem;
using render::Image;

// A picture with every channel away from 0 and 255, so that a change either way fits.
Image gradient(int width, int height) {
  Image image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* p = image.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(40 + 5 * x);
      p[1] = static_cast<std::uint8_t>(60 + 7 * y);
      p[2] = static_cast<std::uint8_t>(100 + (x * y) % 50);
    }
  }
  return image;
}

bool is_grey(const std::uint8_t* p) { return p[0] == p[1] && p[1] == p[2]; }

TEST(ImageDiff, IdenticalPicturesHaveNothingOutside) {
  const Image a = gradient(20, 10);
  const ImageDiff diff = diff_images(a, a, 0);
  EXPECT_TRUE(diff.same_size);
  EXPECT_EQ(diff.pixels, 200u);
  EXPECT_EQ(diff.pixels_outside, 0u);
  EXPECT_EQ(diff.max_channel_difference, 0);
  EXPECT_EQ(diff.first_x, -1);
  EXPECT_EQ(diff.first_y, -1);
}

TEST(ImageDiff, OnePixelJustOverTheToleranceIsOutsideAtItsPlace) {
  const int tolerance = 3;
  const Image a = gradient(20, 10);
  Image b = a;
  b.pixel(7, 3)[1] += tolerance + 1;
  ImageDiff diff = diff_images(a, b, tolerance);
  EXPECT_EQ(diff.pixels_outside, 1u);
  EXPECT_EQ(diff.first_x, 7);
  EXPECT_EQ(diff.first_y, 3);
  EXPECT_EQ(diff.max_channel_difference, tolerance + 1);

  // Downwards as well, in another channel.
  b = a;
  b.pixel(12, 8)[2] -= tolerance + 1;
  diff = diff_images(a, b, tolerance);
  EXPECT_EQ(diff.pixels_outside, 1u);
  EXPECT_EQ(diff.first_x, 12);
  EXPECT_EQ(diff.first_y, 8);
}

TEST(ImageDiff, OnePixelChangedByTheToleranceIsInside) {
  const int tolerance = 3;
  const Image a = gradient(20, 10);
  Image b = a;
  b.pixel(7, 3)[0] += tolerance;
  b.pixel(8, 3)[2] -= tolerance;
  const ImageDiff diff = diff_images(a, b, tolerance);
  EXPECT_EQ(diff.pixels_outside, 0u);
  EXPECT_EQ(diff.max_channel_difference, tolerance);
  EXPECT_EQ(diff.first_x, -1);
}

TEST(ImageDiff, FirstPixelOutsideIsFirstInRowMajorOrder) {
  const Image a = gradient(20, 10);
  Image b = a;
  b.pixel(3, 5)[0] += 50;   // further left, but a later row
  b.pixel(15, 2)[0] += 10;  // the earlier row
  const ImageDiff diff = diff_images(a, b, 0);
  EXPECT_EQ(diff.pixels_outside, 2u);
  EXPECT_EQ(diff.first_x, 15);
  EXPECT_EQ(diff.first_y, 2);
  EXPECT_EQ(diff.max_channel_difference, 50);
}

TEST(ImageDiff, DifferentSizesDifferEverywhere) {
  const ImageDiff diff = diff_images(gradient(20, 10), gradient(10, 30), 255);
  EXPECT_FALSE(diff.same_size);
  EXPECT_EQ(diff.pixels, 300u);
  EXPECT_EQ(diff.pixels_outside, 300u);
  EXPECT_EQ(diff.max_channel_difference, 255);
  EXPECT_EQ(diff.first_x, 0);
  EXPECT_EQ(diff.first_y, 0);
  // Transposed sizes have the same pixel count but are not the same size.
  EXPECT_FALSE(diff_images(gradient(20, 10), gradient(10, 20), 0).same_size);
}

TEST(ImageDiff, BadArgumentsThrow) {
  const Image a = gradient(4, 4);
  EXPECT_THROW(diff_images(a, a, -1), std::invalid_argument);
  Image broken = a;
  broken.rgb.pop_back();
  EXPECT_THROW(diff_images(a, broken, 0), std::invalid_argument);
  EXPECT_THROW(difference_picture(a, gradient(4, 5), 0), std::invalid_argument);
}

TEST(DifferencePicture, OutsidePixelsAreSaturatedInsideOnesGrey) {
  const int tolerance = 4;
  const Image a = gradient(20, 10);
  Image b = a;
  b.pixel(2, 1)[0] += tolerance + 1;  // just outside
  b.pixel(5, 6)[1] += tolerance;      // at the tolerance: inside
  b.pixel(9, 9)[2] += 1;              // inside
  const Image picture = difference_picture(a, b, tolerance);
  ASSERT_EQ(picture.width, a.width);
  ASSERT_EQ(picture.height, a.height);

  const std::uint8_t* outside = picture.pixel(2, 1);
  EXPECT_FALSE(is_grey(outside));
  EXPECT_EQ(outside[0], 255);
  EXPECT_EQ(outside[2], 0);
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      if (x == 2 && y == 1) continue;
      EXPECT_TRUE(is_grey(picture.pixel(x, y))) << x << ", " << y;
    }
  }
  // Black where equal, brighter with the difference.
  EXPECT_EQ(picture.pixel(0, 0)[0], 0);
  EXPECT_GT(picture.pixel(9, 9)[0], 0);
  EXPECT_GT(picture.pixel(5, 6)[0], picture.pixel(9, 9)[0]);
  EXPECT_LT(picture.pixel(5, 6)[0], 255);
}

TEST(DifferencePicture, FartherOutsideIsHotter) {
  const Image a(3, 1);
  Image b = a;
  b.pixel(1, 0)[0] = 20;
  b.pixel(2, 0)[0] = 255;
  const Image picture = difference_picture(a, b, 10);
  EXPECT_LT(picture.pixel(1, 0)[1], picture.pixel(2, 0)[1]);
  EXPECT_EQ(picture.pixel(2, 0)[0], 255);  // yellow at the largest difference
  EXPECT_EQ(picture.pixel(2, 0)[1], 255);
}

TEST(BaselinePicture, ReadBackThroughReadPngIsTheSamePicture) {
  const ScratchDir scratch("image_diff_test");
  const fs::path& dir = scratch.path();
  const Image a = gradient(20, 10);
  render::write_png(dir / "baseline.png", a);
  const Image back = render::read_png(dir / "baseline.png");
  EXPECT_EQ(diff_images(a, back, 0).pixels_outside, 0u);
  EXPECT_TRUE(diff_images(a, back, 0).same_size);

  // A truncated baseline picture is bad input naming the file, not a crash.
  const std::string bytes = render::encode_png(a);
  {
    std::ofstream out(dir / "truncated.png", std::ios::binary);
    out << bytes.substr(0, bytes.size() / 2);
  }
  try {
    render::read_png(dir / "truncated.png");
    ADD_FAILURE() << "a truncated PNG was read";
  } catch (const BadInput& error) {
    EXPECT_NE(std::string(error.what()).find("truncated.png"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace clothcmp
