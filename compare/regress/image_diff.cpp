#include "compare/regress/image_diff.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace clothcmp {
namespace {

void check_image(const render::Image& image, const char* name) {
  if (image.width < 0 || image.height < 0 ||
      image.rgb.size() != 3 * static_cast<std::size_t>(image.width) * image.height) {
    throw std::invalid_argument(std::string("image diff: the ") + name + " image has " +
                                std::to_string(image.rgb.size()) + " bytes for " +
                                std::to_string(image.width) + " x " + std::to_string(image.height) +
                                " pixels");
  }
}

void check_inputs(const render::Image& baseline, const render::Image& current, int tolerance) {
  if (tolerance < 0) {
    throw std::invalid_argument("image diff: channel tolerance " + std::to_string(tolerance) +
                                ", expected >= 0");
  }
  check_image(baseline, "baseline");
  check_image(current, "current");
}

// The largest of the three channel differences of two pixels.
int pixel_difference(const std::uint8_t* a, const std::uint8_t* b) {
  int d = 0;
  for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int{a[c]} - int{b[c]}));
  return d;
}

}  // namespace

ImageDiff diff_images(const render::Image& baseline, const render::Image& current,
                      int channel_tolerance) {
  check_inputs(baseline, current, channel_tolerance);
  ImageDiff diff;
  const std::size_t pixels_a = static_cast<std::size_t>(baseline.width) * baseline.height;
  const std::size_t pixels_b = static_cast<std::size_t>(current.width) * current.height;
  if (baseline.width != current.width || baseline.height != current.height) {
    // No pixel of one has a counterpart in the other: count them all as different.
    diff.same_size = false;
    diff.pixels = std::max(pixels_a, pixels_b);
    diff.pixels_outside = diff.pixels;
    diff.max_channel_difference = 255;
    if (diff.pixels > 0) diff.first_x = diff.first_y = 0;
    return diff;
  }
  diff.pixels = pixels_a;
  for (std::size_t i = 0; i < pixels_a; ++i) {
    const int d = pixel_difference(&baseline.rgb[3 * i], &current.rgb[3 * i]);
    diff.max_channel_difference = std::max(diff.max_channel_difference, d);
    if (d <= channel_tolerance) continue;
    if (diff.pixels_outside++ == 0) {
      diff.first_x = static_cast<int>(i % static_cast<std::size_t>(baseline.width));
      diff.first_y = static_cast<int>(i / static_cast<std::size_t>(baseline.width));
    }
  }
  return diff;
}

render::Image difference_picture(const render::Image& baseline, const render::Image& current,
                                 int channel_tolerance) {
  check_inputs(baseline, current, channel_tolerance);
  if (baseline.width != current.width || baseline.height != current.height) {
    throw std::invalid_argument(
        "difference_picture: the baseline is " + std::to_string(baseline.width) + " x " +
        std::to_string(baseline.height) + " pixels, the current picture " +
        std::to_string(current.width) + " x " + std::to_string(current.height));
  }
  render::Image picture(baseline.width, baseline.height);
  const std::size_t pixels = static_cast<std::size_t>(baseline.width) * baseline.height;
  const double tolerance = channel_tolerance;
  for (std::size_t i = 0; i < pixels; ++i) {
    const int d = pixel_difference(&baseline.rgb[3 * i], &current.rgb[3 * i]);
    std::uint8_t* out = &picture.rgb[3 * i];
    if (d <= channel_tolerance) {
      // Grey stops at 160 so that white-hot is left to the pixels outside.
      const auto grey = static_cast<std::uint8_t>(d == 0 ? 0 : std::lround(160.0 * d / tolerance));
      out[0] = out[1] = out[2] = grey;
    } else {
      // d > tolerance implies tolerance < 255, so the fraction is in (0, 1].
      const double fraction = (d - tolerance) / (255.0 - tolerance);
      out[0] = 255;
      out[1] = static_cast<std::uint8_t>(std::lround(255.0 * fraction));
      out[2] = 0;
    }
  }
  return picture;
}

}  // namespace clothcmp
