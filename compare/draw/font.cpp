#include "compare/draw/font.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <stdexcept>
#include <string>
#include <vector>

namespace clothcmp::render {
namespace {

// Code points of a UTF-8 string; malformed bytes become U+FFFD.
std::vector<char32_t> decode_utf8(std::string_view text) {
  std::vector<char32_t> out;
  for (std::size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    int length = byte < 0x80         ? 1
                 : (byte >> 5) == 6  ? 2
                 : (byte >> 4) == 14 ? 3
                 : (byte >> 3) == 30 ? 4
                                     : 0;
    if (length == 0 || i + length > text.size()) {
      out.push_back(U'\uFFFD');
      ++i;
      continue;
    }
    char32_t code = length == 1 ? byte : byte & (0x7F >> length);
    for (int k = 1; k < length; ++k)
      code = (code << 6) | (static_cast<unsigned char>(text[i + k]) & 0x3F);
    out.push_back(code);
    i += length;
  }
  return out;
}

void blend_bitmap(Image& image, const FT_Bitmap& bitmap, int left, int top, Rgb colour) {
  for (unsigned row = 0; row < bitmap.rows; ++row) {
    const int y = top + static_cast<int>(row);
    if (y < 0 || y >= image.height) continue;
    for (unsigned column = 0; column < bitmap.width; ++column) {
      const int x = left + static_cast<int>(column);
      if (x < 0 || x >= image.width) continue;
      const int coverage = bitmap.buffer[row * bitmap.pitch + column];
      std::uint8_t* p = image.pixel(x, y);
      for (int c = 0; c < 3; ++c)
        p[c] =
            static_cast<std::uint8_t>((p[c] * (255 - coverage) + colour[c] * coverage + 127) / 255);
    }
  }
}

}  // namespace

Font::Font(const std::filesystem::path& path) {
  if (FT_Init_FreeType(&library_) != 0) throw std::runtime_error("FreeType: cannot initialise");
  if (FT_New_Face(library_, path.c_str(), 0, &face_) != 0) {
    FT_Done_FreeType(library_);
    throw std::runtime_error(path.string() + ": cannot load the font");
  }
}

Font::~Font() {
  FT_Done_Face(face_);
  FT_Done_FreeType(library_);
}

int Font::ascender(int pixel_size) {
  set_size(pixel_size);
  return static_cast<int>(face_->size->metrics.ascender >> 6);
}

int Font::width(std::string_view text, int pixel_size) {
  return draw(nullptr, 0, 0, text, pixel_size, Rgb{});
}

int Font::draw(Image* image, int x, int baseline, std::string_view text, int pixel_size,
               Rgb colour) {
  set_size(pixel_size);
  int pen = x;
  FT_UInt previous = 0;
  for (char32_t code : decode_utf8(text)) {
    const FT_UInt glyph = FT_Get_Char_Index(face_, code);
    if (previous != 0 && glyph != 0 && FT_HAS_KERNING(face_)) {
      FT_Vector kerning;
      if (FT_Get_Kerning(face_, previous, glyph, FT_KERNING_DEFAULT, &kerning) == 0) {
        pen += static_cast<int>(kerning.x >> 6);
      }
    }
    previous = glyph;
    if (FT_Load_Glyph(face_, glyph, image ? FT_LOAD_RENDER : FT_LOAD_DEFAULT) != 0) continue;
    const FT_GlyphSlot slot = face_->glyph;
    if (image) {
      blend_bitmap(*image, slot->bitmap, pen + slot->bitmap_left, baseline - slot->bitmap_top,
                   colour);
    }
    pen += static_cast<int>(slot->advance.x >> 6);
  }
  return pen - x;
}

void Font::set_size(int pixel_size) {
  if (pixel_size != size_ && FT_Set_Pixel_Sizes(face_, 0, pixel_size) == 0) size_ = pixel_size;
}

}  // namespace clothcmp::render
