#pragma once
// A picture compared with its baseline picture, channel by channel, and a heat picture of
// where they differ. Pure functions of the two images; a baseline picture read back from
// a file comes from render::decode_png (compare/draw/image.h), which bounds its size from
// the header (8192 x 8192) before decoding and throws BadInput naming the file.
#include <cstddef>

#include "compare/draw/image.h"

namespace clothcmp {

struct ImageDiff {
  bool same_size = true;
  // width * height compared. Pictures of different sizes differ everywhere: pixels =
  // pixels_outside = the larger pixel count, max_channel_difference = 255 and the first
  // pixel outside (0, 0) (-1, -1 when both are empty).
  std::size_t pixels = 0;
  std::size_t pixels_outside = 0;  // pixels with any channel differing by more than the tolerance
  int max_channel_difference = 0;  // 0 .. 255
  int first_x = -1, first_y = -1;  // first pixel outside (row-major), -1 if none
};

// Throws std::invalid_argument for a negative tolerance or an image whose rgb is not
// 3 * width * height bytes.
ImageDiff diff_images(const render::Image& baseline, const render::Image& current,
                      int channel_tolerance);

// Per pixel the largest channel difference d: d = 0 black; inside the tolerance grey, up to
// (160, 160, 160) at the tolerance; outside saturated from red (255, 0, 0) just above it to
// yellow (255, 255, 0) at d = 255, so that a pixel outside never looks like one inside.
// Same size as the inputs; throws std::invalid_argument if their sizes differ (and as
// diff_images).
render::Image difference_picture(const render::Image& baseline, const render::Image& current,
                                 int channel_tolerance);

}  // namespace clothcmp
