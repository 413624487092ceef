#pragma once
// 8-bit RGB pictures and their PNG files (libpng).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace clothcmp::render {

// 8-bit RGB picture, rows top to bottom.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // 3 * width * height
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(3 * static_cast<std::size_t>(w) * h, 0) {}
  std::uint8_t* pixel(int x, int y) { return &rgb[3 * (static_cast<std::size_t>(y) * width + x)]; }
  const std::uint8_t* pixel(int x, int y) const {
    return &rgb[3 * (static_cast<std::size_t>(y) * width + x)];
  }
};

// PNG encoding and decoding (libpng). write_png writes atomically (temporary + rename).
std::string encode_png(const Image& image);
void write_png(const std::filesystem::path& path, const Image& image);
// Reads any PNG as 8-bit RGB; throws std::runtime_error naming the file on failure.
Image read_png(const std::filesystem::path& path);
// The same from bytes already read (e.g. bounded, by core/bounded_file.h), `name` the file
// they came from, for messages.
Image decode_png(std::string_view bytes, const std::string& name);

}  // namespace clothcmp::render
