#include "compare/cli/picture_flags.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "compare/cli/usage_errors.h"
#include "core/text.h"

namespace clothcmp::cli {
namespace {

// Width times height of the PNG `file`, from its header alone: the estimate comes before
// anything is decoded, and the file may be far larger than the 24 bytes needed (so not
// read_regular_file). A FIFO or a device is refused without being waited on.
std::uint64_t png_pixels(const std::string& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw BadInput(file + ": cannot open the --texture: " + std::strerror(errno));
  struct stat status {};
  unsigned char header[24] = {};
  const bool regular = ::fstat(fd, &status) == 0 && S_ISREG(status.st_mode);
  const ssize_t got = regular ? ::pread(fd, header, sizeof header, 0) : -1;
  ::close(fd);
  if (!regular) throw BadInput(file + ": expected a regular file for --texture");
  constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (got != static_cast<ssize_t>(sizeof header) ||
      std::memcmp(header, kSignature, sizeof kSignature) != 0 ||
      std::memcmp(header + 12, "IHDR", 4) != 0) {
    throw BadInput(file + ": expected a PNG file for --texture");
  }
  const auto big_endian = [&header](int at) {
    std::uint64_t value = 0;
    for (int k = 0; k < 4; ++k) value = value << 8 | header[at + k];
    return value;
  };
  return big_endian(16) * big_endian(20);  // each below 2^32: no overflow
}

}  // namespace

void PictureFlags::add_to(CLI::App* command) {
  command->add_option("--frames", frames,
                      "Frames drawn side by side (default: first, middle, last)");
  command->add_option("--shading", shading, "normals, phong, texture or wireframe")
      ->capture_default_str();
  command->add_option("--texture", texture, "PNG for --shading texture (default: a checker)")
      ->check(CLI::ExistingFile);
  command->add_flag("--heatmap", heatmap,
                    "Colour vertices by their distance to the other run (mm scale)");
  command->add_flag("--animation", animation,
                    "Also animation.mp4 of every frame (PNG frames without ffmpeg)");
  command->add_option("--panel-size", panel_size, "Panel width and height in pixels")
      ->check(whole_number(16, 4096))
      ->capture_default_str();
}

PictureOptions PictureFlags::options(bool progress) const {
  PictureOptions out;
  out.render.shading = render::parse_shading(shading);
  out.render.texture = texture;
  out.render.panel_width = panel_size[0];
  out.render.panel_height = panel_size[1];
  out.frames = frames;
  out.heatmap = heatmap;
  out.animation = animation;
  out.progress = progress;
  return out;
}

PictureFootprint PictureFlags::footprint(std::size_t panels) const {
  PictureFootprint out;
  out.panel_width = panel_size[0];
  out.panel_height = panel_size[1];
  out.supersample = render::RenderOptions{}.supersample;
  out.panels = panels;
  out.texture_pixels = texture.empty() ? 0 : png_pixels(texture);
  return out;
}

}  // namespace clothcmp::cli
