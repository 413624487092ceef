#pragma once
// Offscreen pictures of cloth states: OSMesa software rendering (no display, no window
// system), one panel per run with the same camera and light, labels drawn with
// FreeType (compare/draw/font.h). The same inputs always give the same bytes.
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "compare/draw/image.h"
#include "core/model.h"
#include "core/vec.h"

namespace clothcmp::render {

enum class Shading {
  normals,    // colour = (n + 1) / 2, unlit (CS184's normal shader)
  phong,      // Blinn-Phong, light at (0.5, 2, 2) as CS184
  texture,    // a PNG (or a built-in checker) on grid UVs, lit
  wireframe,  // the triangle edges
};
// "normals", "phong", "texture", "wireframe"; throws clothcmp::BadInput otherwise.
Shading parse_shading(std::string_view name);
const char* shading_name(Shading shading);

// Axis-aligned bounds, m.
struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void add(const Box& other) {
    lo = lo.cwiseMin(other.lo);
    hi = hi.cwiseMax(other.hi);
  }
  bool empty() const { return !(lo.array() <= hi.array()).all(); }
};
// The cloth in `positions` (finite coordinates only) and the spheres. Planes are
// unbounded and left out.
Box scene_box(const Model& model, std::span<const Vec3> positions);

struct Camera {
  Vec3 eye{0.0, 1.0, 3.0};     // m
  Vec3 target{0.0, 0.5, 0.0};  // m
  Vec3 up{0.0, 1.0, 0.0};
  double fov_y_degrees = 30.0;
  double near = 0.05;  // m
  double far = 50.0;   // m
};
// Looks at the box's centre from a fixed oblique direction (above, in front, a little to
// the right: the light's side), far enough that the box's bounding sphere fills the view.
// Give every panel, and every frame of an animation, the camera of one common box.
Camera camera_for(const Box& box, double aspect);

// One run's picture.
struct Panel {
  std::span<const Vec3> positions;  // m, one per vertex of the Model
  std::string label;                // e.g. "mycloth   t = 1.500 s" (UTF-8)
  std::span<const double> heat;     // m per vertex (e.g. distance to the other run), or empty
};

struct RenderOptions {
  int panel_width = 640;  // px, final picture
  int panel_height = 480;
  Shading shading = Shading::phong;
  std::filesystem::path texture;  // PNG for Shading::texture; empty = built-in checker
  std::filesystem::path font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  int supersample = 2;    // drawn at this multiple of the size and averaged down (anti-aliasing)
  double heat_max = 0.0;  // m, top of the heatmap scale; 0 = the largest value shown
};

// Owns one OSMesa context (sized for one panel), the texture and the font. Not for use
// from two threads at once; separate Renderers may run in separate threads.
class Renderer {
 public:
  // Throws std::runtime_error when the context, the texture or the font cannot be made.
  explicit Renderer(const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const RenderOptions& options() const;

  // One labelled panel, panel_width x panel_height. `heat_max` is the top of the colour
  // scale, m (used only when the panel has heat values).
  Image render_panel(const Model& model, const Panel& panel, const Camera& camera, double heat_max);

  // Panels left to right, the same camera for all; when any panel has heat values, a
  // colour bar with its scale in millimetres on the right, shared by all panels.
  Image side_by_side(const Model& model, std::span<const Panel> panels, const Camera& camera);

  // The GL implementation that draws: glGetString(GL_RENDERER) and (GL_VERSION), e.g.
  // "llvmpipe (LLVM 15.0.6, 256 bits)" and "4.5 (Compatibility Profile) Mesa 22.3.6".
  std::array<std::string, 2> gl_identity();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// gl_identity() of the renderer every Renderer of this process uses (asked once): two
// pictures are the same pixels only from the same one.
const std::array<std::string, 2>& renderer_identity();

// Where p appears in a width x height picture taken with `camera`: pixel coordinates,
// x to the right and y down from the top-left corner.
std::array<double, 2> project_to_pixel(const Camera& camera, int width, int height, const Vec3& p);

// The camera of all panels' common box, for the options' panel aspect.
// The width of side_by_side's picture of `panels` panels without heat values, px: the
// panels and the separators between them (what a stored picture of them must measure).
int side_by_side_width(int panels, int panel_width);

Camera camera_for_panels(const Model& model, std::span<const Panel> panels,
                         const RenderOptions& options);

// Value -> colour of the heatmap (perceptually uniform, dark blue to yellow); t in [0, 1].
std::array<std::uint8_t, 3> heat_colour(double t);

}  // namespace clothcmp::render
