#pragma once
// The colours of clothcmp's pictures and plots: 8-bit RGB, as render::Image stores them, and
// the colour sequences that tell a plot's series apart.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

namespace clothcmp {

namespace render {
using Rgb = std::array<std::uint8_t, 3>;
}  // namespace render

// Which colour sequence a plot's series take, in order.
enum class Palette {
  runs,      // the comparison report's runs and pairs: ten distinct colours, readable on white
  families,  // the sweep's families, the max-step runs: colour-blind safe (Okabe-Ito), then greys
};

inline constexpr std::array<render::Rgb, 10> kRunColours = {{{0x1f, 0x77, 0xb4},
                                                             {0xd6, 0x27, 0x28},
                                                             {0x2c, 0xa0, 0x2c},
                                                             {0xff, 0x7f, 0x0e},
                                                             {0x94, 0x67, 0xbd},
                                                             {0x8c, 0x56, 0x4b},
                                                             {0xe3, 0x77, 0xc2},
                                                             {0x17, 0xbe, 0xcf},
                                                             {0x7f, 0x7f, 0x7f},
                                                             {0xbc, 0xbd, 0x22}}};
inline constexpr std::array<render::Rgb, 8> kFamilyColours = {{{0, 114, 178},
                                                               {213, 94, 0},
                                                               {0, 158, 115},
                                                               {204, 121, 167},
                                                               {230, 159, 0},
                                                               {86, 180, 233},
                                                               {120, 80, 40},
                                                               {100, 100, 100}}};

// Colour `index` of `palette`, starting again at the first after the last.
inline render::Rgb palette_colour(Palette palette, std::size_t index) {
  const std::span<const render::Rgb> colours =
      palette == Palette::runs ? std::span<const render::Rgb>(kRunColours) : kFamilyColours;
  return colours[index % colours.size()];
}

// Light fills of the x ranges shaded behind a plot's series (a run's phases), in turn: blue,
// orange, green and grey tints, each distinct from white and from its neighbours.
inline constexpr std::array<render::Rgb, 4> kShadeColours = {
    {{0xe8, 0xf0, 0xfa}, {0xfc, 0xee, 0xdf}, {0xe6, 0xf4, 0xe4}, {0xee, 0xee, 0xee}}};
inline render::Rgb shade_colour(std::size_t index) {
  return kShadeColours[index % kShadeColours.size()];
}

// Plot ink.
inline constexpr render::Rgb kInk{40, 40, 40};            // axes, text, rings
inline constexpr render::Rgb kGridColour{220, 220, 220};  // grid lines
inline constexpr render::Rgb kFailedColour{200, 30, 30};  // crosses of failed runs

// "#rrggbb", lower case, as SVG and CSS take it.
inline std::string hex_colour(const render::Rgb& colour) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", colour[0], colour[1], colour[2]);
  return text;
}

}  // namespace clothcmp
