#pragma once
// Flags shared by `compare` and `render`: what the pictures look like.
#include <CLI/CLI.hpp>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "compare/comparison/pictures.h"
#include "compare/run/resources.h"

namespace clothcmp::cli {

struct PictureFlags {
  std::vector<std::int64_t> frames;
  std::string shading = "phong";
  std::string texture;
  bool heatmap = false;
  bool animation = false;
  bool no_pictures = false;
  std::array<int, 2> panel_size = {640, 480};

  void add_to(CLI::App* command);
  // Throws BadInput for a bad shading name.
  PictureOptions options(bool progress) const;
  // The pictures of `panels` runs side by side as the memory estimate sees them, the
  // texture's size read from its PNG header. Throws BadInput for a texture that is not a
  // regular file or not a PNG.
  PictureFootprint footprint(std::size_t panels) const;
};

}  // namespace clothcmp::cli
