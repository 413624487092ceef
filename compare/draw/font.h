#pragma once
// Text on pictures: one FreeType face drawing anti-aliased UTF-8 text onto a
// render::Image (the side-by-side panels' captions, the plots' labels).
#include <filesystem>
#include <string_view>

#include "compare/draw/image.h"
#include "compare/draw/palette.h"

struct FT_LibraryRec_;
struct FT_FaceRec_;

namespace clothcmp::render {

class Font {
 public:
  // Throws std::runtime_error naming the file when FreeType cannot load it.
  explicit Font(const std::filesystem::path& path);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  int ascender(int pixel_size);  // px above the baseline
  // Width in px of `text`.
  int width(std::string_view text, int pixel_size);
  // Draws `text` with its baseline at y, starting at x; returns the advance width in px.
  // Draws nothing when image is null. Malformed UTF-8 bytes draw as U+FFFD.
  int draw(Image* image, int x, int baseline, std::string_view text, int pixel_size, Rgb colour);

 private:
  void set_size(int pixel_size);

  FT_LibraryRec_* library_ = nullptr;
  FT_FaceRec_* face_ = nullptr;
  int size_ = 0;
};

}  // namespace clothcmp::render
