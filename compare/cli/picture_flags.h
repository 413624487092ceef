#pragma once
// Flags shared by `compare` and `render`: what the pictures look like.
#include <CLI/CLI.hpp>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "compare/comparison/pictures.h"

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
};

}  // namespace clothcmp::cli
