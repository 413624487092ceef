#include "compare/cli/picture_flags.h"

namespace clothcmp::cli {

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
      ->check(CLI::Range(16, 4096))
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

}  // namespace clothcmp::cli
