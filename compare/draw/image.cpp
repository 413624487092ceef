#include "compare/draw/image.h"

#include <png.h>

#include <stdexcept>

#include "core/run_files.h"
#include "core/text.h"

namespace clothcmp::render {

std::string encode_png(const Image& image) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.rgb.data(), 0, nullptr)) {
    throw std::runtime_error(std::string("PNG encoding failed: ") + png.message);
  }
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&png, bytes.data(), &size, 0, image.rgb.data(), 0, nullptr)) {
    throw std::runtime_error(std::string("PNG encoding failed: ") + png.message);
  }
  bytes.resize(size);
  return bytes;
}

void write_png(const std::filesystem::path& path, const Image& image) {
  write_file_atomically(path, encode_png(image));
}

namespace {

// Decodes the PNG whose header `png` has read (from a file or from memory), `name` its
// file for messages.
Image finish_png(png_image& png, const std::string& name) {
  // The header is untrusted: bound the image before decoding allocates for it.
  constexpr std::uint32_t kMaxSide = 8192;
  if (png.width == 0 || png.height == 0 || png.width > kMaxSide || png.height > kMaxSide) {
    const std::string size = std::to_string(png.width) + " x " + std::to_string(png.height);
    png_image_free(&png);
    throw clothcmp::BadInput(name + ": expected a texture of at most " + std::to_string(kMaxSide) +
                             " x " + std::to_string(kMaxSide) + " pixels, got " + size);
  }
  png.format = PNG_FORMAT_RGB;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr)) {
    png_image_free(&png);
    throw clothcmp::BadInput(name + ": cannot read PNG: " + png.message);
  }
  return image;
}

}  // namespace

Image read_png(const std::filesystem::path& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    throw clothcmp::BadInput(path.string() + ": cannot read PNG: " + png.message);
  }
  return finish_png(png, path.string());
}

Image decode_png(std::string_view bytes, const std::string& name) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size())) {
    throw clothcmp::BadInput(name + ": cannot read PNG: " + png.message);
  }
  return finish_png(png, name);
}

}  // namespace clothcmp::render
