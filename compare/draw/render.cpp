#include "compare/draw/render.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
// glGenerateMipmap is GL 3.0; Mesa exports it, the header declares it only on request.
#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#include <sanitizer/lsan_interface.h>
#define CLOTHCMP_LSAN 1
#endif
#endif

#include "compare/draw/font.h"
#include "core/run_files.h"
#include "core/text.h"

namespace clothcmp::render {

namespace {

constexpr Rgb kBackground{40, 43, 48};
constexpr Rgb kSeparator{0, 0, 0};
constexpr Rgb kText{245, 245, 245};
constexpr float kLightPosition[4] = {0.5f, 2.0f, 2.0f, 1.0f};  // CS184's light, world frame
constexpr double kSphereDrawScale = 0.92;  // CS184 draws spheres smaller: no z-fighting
constexpr int kSeparatorWidth = 2;         // px between panels

// ---- 2D helpers on Images ----

void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgb colour) {
  for (int y = std::max(0, y0); y < std::min(image.height, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(image.width, x1); ++x) {
      std::copy(colour.begin(), colour.end(), image.pixel(x, y));
    }
  }
}

// Darkens a rectangle by `keep` (0..256 out of 256) so text on it stays readable.
void shade_rect(Image& image, int x0, int y0, int x1, int y1, int keep) {
  for (int y = std::max(0, y0); y < std::min(image.height, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(image.width, x1); ++x) {
      std::uint8_t* p = image.pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(p[c] * keep / 256);
    }
  }
}

void blit(Image& target, const Image& source, int x0, int y0) {
  for (int y = 0; y < source.height; ++y) {
    std::copy_n(source.pixel(0, y), 3 * source.width, target.pixel(x0, y0 + y));
  }
}

int label_font_size(int panel_height) { return std::max(12, panel_height / 24); }

std::string format_millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g mm", metres * 1000.0);
  return text;
}

// ---- Geometry for GL ----

// Per-vertex normals: area-weighted sums of the incident triangles' normals.
std::vector<Vec3> vertex_normals(const Model& model, std::span<const Vec3> x) {
  std::vector<Vec3> normals(x.size(), Vec3::Zero());
  for (const auto& t : model.triangles) {
    const Vec3 n = (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
    if (!n.allFinite()) continue;
    for (int k = 0; k < 3; ++k) normals[t[k]] += n;
  }
  for (Vec3& n : normals) {
    const double length = n.norm();
    n = length > 0.0 ? Vec3(n / length) : Vec3::UnitY();
  }
  return normals;
}

void load_matrix(GLenum mode, const Eigen::Matrix4d& m) {
  glMatrixMode(mode);
  glLoadMatrixd(m.data());  // Eigen is column-major, as GL expects
}

Eigen::Matrix4d perspective(double fov_y_degrees, double aspect, double near, double far) {
  const double f = 1.0 / std::tan(fov_y_degrees * M_PI / 360.0);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = f / aspect;
  m(1, 1) = f;
  m(2, 2) = (far + near) / (near - far);
  m(2, 3) = 2.0 * far * near / (near - far);
  m(3, 2) = -1.0;
  return m;
}

Eigen::Matrix4d look_at(const Camera& camera) {
  const Vec3 f = (camera.target - camera.eye).normalized();
  const Vec3 s = f.cross(camera.up).normalized();
  const Vec3 u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(camera.eye);
  m(1, 3) = -u.dot(camera.eye);
  m(2, 3) = f.dot(camera.eye);
  return m;
}

// A unit sphere as indexed triangles.
struct Mesh {
  std::vector<float> positions;  // xyz per vertex
  std::vector<GLuint> indices;
};

Mesh unit_sphere(int stacks, int slices) {
  Mesh mesh;
  for (int i = 0; i <= stacks; ++i) {
    const double theta = M_PI * i / stacks;
    for (int j = 0; j <= slices; ++j) {
      const double phi = 2.0 * M_PI * j / slices;
      mesh.positions.push_back(static_cast<float>(std::sin(theta) * std::cos(phi)));
      mesh.positions.push_back(static_cast<float>(std::cos(theta)));
      mesh.positions.push_back(static_cast<float>(std::sin(theta) * std::sin(phi)));
    }
  }
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      const GLuint a = i * (slices + 1) + j, b = a + slices + 1;
      mesh.indices.insert(mesh.indices.end(), {a, a + 1, b, a + 1, b + 1, b});  // CCW outside
    }
  }
  return mesh;
}

Image checker_texture() {
  constexpr int kSize = 256, kSquares = 8;
  Image image(kSize, kSize);
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const bool light = ((x * kSquares / kSize) + (y * kSquares / kSize)) % 2 == 0;
      const Rgb colour = light ? Rgb{235, 235, 228} : Rgb{196, 64, 52};
      std::copy(colour.begin(), colour.end(), image.pixel(x, y));
    }
  }
  return image;
}

void set_material(const std::array<float, 4>& diffuse, float specular, float shininess) {
  const float ambient[4] = {diffuse[0] * 0.35f, diffuse[1] * 0.35f, diffuse[2] * 0.35f, 1.0f};
  const float spec[4] = {specular, specular, specular, 1.0f};
  glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, ambient);
  glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, diffuse.data());
  glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, spec);
  glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, shininess);
}

}  // namespace

// ---- Public helpers ----

Shading parse_shading(std::string_view name) {
  for (Shading s : {Shading::normals, Shading::phong, Shading::texture, Shading::wireframe}) {
    if (name == shading_name(s)) return s;
  }
  throw clothcmp::BadInput("unknown shading '" + std::string(name) +
                           "' (expected normals, phong, texture or wireframe)");
}

const char* shading_name(Shading shading) {
  switch (shading) {
    case Shading::normals:
      return "normals";
    case Shading::phong:
      return "phong";
    case Shading::texture:
      return "texture";
    case Shading::wireframe:
      return "wireframe";
  }
  return "unknown";
}

Box scene_box(const Model& model, std::span<const Vec3> positions) {
  Box box;
  for (const Vec3& p : positions) {
    if (p.allFinite()) box.add(p);
  }
  for (const SphereDef& sphere : model.spheres) {
    box.add(Vec3(sphere.origin - Vec3::Constant(sphere.radius)));
    box.add(Vec3(sphere.origin + Vec3::Constant(sphere.radius)));
  }
  return box;
}

Camera camera_for(const Box& box, double aspect) {
  Camera camera;
  if (box.empty()) return camera;
  const Vec3 centre = 0.5 * (box.lo + box.hi);
  const double radius = std::max(0.5 * (box.hi - box.lo).norm(), 0.05);
  const Vec3 direction = Vec3(0.45, 0.7, 1.0).normalized();
  const double half_y = camera.fov_y_degrees * M_PI / 360.0;
  const double half_x = std::atan(aspect * std::tan(half_y));
  const double distance = 1.02 * radius / std::sin(std::min(half_x, half_y));
  camera.target = centre;
  camera.eye = centre + distance * direction;
  camera.near = 0.02 * distance;
  camera.far = distance + 40.0 * radius;
  return camera;
}

std::array<double, 2> project_to_pixel(const Camera& camera, int width, int height, const Vec3& p) {
  const Eigen::Vector4d clip =
      perspective(camera.fov_y_degrees, static_cast<double>(width) / height, camera.near,
                  camera.far) *
      look_at(camera) * Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
  const double x = clip.x() / clip.w(), y = clip.y() / clip.w();
  return {0.5 * (x + 1.0) * width, 0.5 * (1.0 - y) * height};
}

Camera camera_for_panels(const Model& model, std::span<const Panel> panels,
                         const RenderOptions& options) {
  Box box;
  for (const Panel& panel : panels) box.add(scene_box(model, panel.positions));
  if (box.empty()) box = scene_box(model, model.initial_positions);
  return camera_for(box, static_cast<double>(options.panel_width) / options.panel_height);
}

std::array<std::uint8_t, 3> heat_colour(double t) {
  // Viridis sampled at nine points, linearly interpolated.
  static constexpr std::array<Rgb, 9> kStops{{{68, 1, 84},
                                              {71, 44, 122},
                                              {59, 81, 139},
                                              {44, 113, 142},
                                              {33, 144, 141},
                                              {39, 173, 129},
                                              {92, 200, 99},
                                              {170, 220, 50},
                                              {253, 231, 37}}};
  if (!(t >= 0.0)) t = 0.0;  // NaN too
  t = std::min(t, 1.0) * (kStops.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(t), kStops.size() - 2);
  const double f = t - static_cast<double>(i);
  Rgb out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<std::uint8_t>(
        std::lround(kStops[i][c] + f * (kStops[i + 1][c] - kStops[i][c])));
  }
  return out;
}

// ---- Renderer ----

struct Renderer::Impl {
  explicit Impl(const RenderOptions& o)
      : options(o),
        width(o.panel_width * o.supersample),
        height(o.panel_height * o.supersample),
        buffer(4 * static_cast<std::size_t>(width) * height),
        font(o.font),
        sphere(unit_sphere(48, 96)) {
    const int attributes[] = {OSMESA_FORMAT,
                              OSMESA_RGBA,
                              OSMESA_DEPTH_BITS,
                              24,
                              OSMESA_PROFILE,
                              OSMESA_COMPAT_PROFILE,
                              0};
    // The texture is read before the context exists, so a bad file leaks nothing.
    const Image picture = options.texture.empty() ? checker_texture() : read_png(options.texture);
    {
#ifdef CLOTHCMP_LSAN
      const __lsan::ScopedDisabler mesa_keeps_these;  // as in make_current()
#endif
      context = OSMesaCreateContextAttribs(attributes, nullptr);
    }
    if (!context) throw std::runtime_error("OSMesa: cannot create an offscreen GL context");
    make_current();
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, picture.width, picture.height, 0, GL_RGB,
                 GL_UNSIGNED_BYTE, picture.rgb.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  }
  ~Impl() { OSMesaDestroyContext(context); }

  void make_current() {
#ifdef CLOTHCMP_LSAN
    // Mesa keeps a few hundred bytes it allocates on the first OSMesaMakeCurrent for
    // the life of the process, with no clothcmp frame on their stack (and none that
    // LeakSanitizer can unwind in Debian's libOSMesa, so a suppressions file cannot name
    // the call): ignored, for this call only, in the sanitizer build.
    const __lsan::ScopedDisabler mesa_keeps_these;
#endif
    if (!OSMesaMakeCurrent(context, buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw std::runtime_error("OSMesa: cannot make the context current");
    }
  }

  void set_up_frame(const Camera& camera) {
    glViewport(0, 0, width, height);
    glClearColor(kBackground[0] / 255.0f, kBackground[1] / 255.0f, kBackground[2] / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    glShadeModel(GL_SMOOTH);
    glEnable(GL_NORMALIZE);
    load_matrix(GL_PROJECTION,
                perspective(camera.fov_y_degrees, static_cast<double>(width) / height, camera.near,
                            camera.far));
    load_matrix(GL_MODELVIEW, look_at(camera));

    // The light is given in world coordinates, so it is set after the view matrix.
    const float ambient[4] = {0.15f, 0.15f, 0.15f, 1.0f};
    const float diffuse[4] = {0.85f, 0.85f, 0.85f, 1.0f};
    const float specular[4] = {0.6f, 0.6f, 0.6f, 1.0f};
    const float global_ambient[4] = {0.1f, 0.1f, 0.1f, 1.0f};
    glLightfv(GL_LIGHT0, GL_POSITION, kLightPosition);
    glLightfv(GL_LIGHT0, GL_AMBIENT, ambient);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
    glLightfv(GL_LIGHT0, GL_SPECULAR, specular);
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, global_ambient);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);  // cloth has two sides
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_TRUE);
    glLightModeli(GL_LIGHT_MODEL_COLOR_CONTROL, GL_SEPARATE_SPECULAR_COLOR);
    glEnable(GL_LIGHT0);
  }

  void draw_colliders(const Model& model, const Camera& camera) {
    glEnable(GL_LIGHTING);
    glDisable(GL_TEXTURE_2D);
    glDisable(GL_COLOR_MATERIAL);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    set_material({0.62f, 0.63f, 0.66f, 1.0f}, 0.35f, 48.0f);
    glVertexPointer(3, GL_FLOAT, 0, sphere.positions.data());
    glNormalPointer(GL_FLOAT, 0, sphere.positions.data());  // unit sphere: normal = position
    for (const SphereDef& s : model.spheres) {
      glPushMatrix();
      glTranslated(s.origin.x(), s.origin.y(), s.origin.z());
      const double r = kSphereDrawScale * s.radius;
      glScaled(r, r, r);
      glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(sphere.indices.size()), GL_UNSIGNED_INT,
                     sphere.indices.data());
      glPopMatrix();
    }
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisableClientState(GL_VERTEX_ARRAY);

    // Planes: a large square around the view target in tiles of two tones (a depth cue;
    // the tiles also let per-vertex lighting vary across it), pushed back in depth so
    // cloth resting on it is not hidden.
    set_material({0.42f, 0.44f, 0.47f, 1.0f}, 0.1f, 16.0f);
    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    const double half = 4.0 * (camera.eye - camera.target).norm();
    constexpr int kTiles = 64;
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 2.0f);
    for (const PlaneDef& p : model.planes) {
      const Vec3 n = p.normal.normalized();
      const Vec3 centre = camera.target - n * n.dot(camera.target - p.point);
      const Vec3 t1 = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
      const Vec3 t2 = n.cross(t1);
      const auto corner = [&](int i, int j) {
        const Vec3 q =
            centre + half * ((2.0 * i / kTiles - 1.0) * t1 + (2.0 * j / kTiles - 1.0) * t2);
        glVertex3d(q.x(), q.y(), q.z());
      };
      glBegin(GL_QUADS);
      glNormal3d(n.x(), n.y(), n.z());
      for (int i = 0; i < kTiles; ++i) {
        for (int j = 0; j < kTiles; ++j) {
          const float tone = (i + j) % 2 == 0 ? 0.40f : 0.46f;
          glColor3f(tone, tone, tone * 1.04f);
          corner(i, j);
          corner(i + 1, j);
          corner(i + 1, j + 1);
          corner(i, j + 1);
        }
      }
      glEnd();
    }
    glDisable(GL_COLOR_MATERIAL);
    glDisable(GL_POLYGON_OFFSET_FILL);
  }

  void draw_cloth(const Model& model, const Panel& panel, double heat_max) {
    const std::span<const Vec3> x = panel.positions;
    const std::vector<Vec3> normals = vertex_normals(model, x);
    const std::size_t n = x.size();
    std::vector<float> vertices(3 * n), normal_array(3 * n), colours(3 * n), uvs(2 * n);
    const bool heat = !panel.heat.empty();
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) {
        vertices[3 * i + c] = static_cast<float>(x[i][c]);
        normal_array[3 * i + c] = static_cast<float>(normals[i][c]);
      }
      if (heat) {
        const Rgb colour = heat_colour(panel.heat[i] / heat_max);
        for (int c = 0; c < 3; ++c) colours[3 * i + c] = colour[c] / 255.0f;
      } else {
        for (int c = 0; c < 3; ++c)
          colours[3 * i + c] = static_cast<float>(0.5 * (normals[i][c] + 1.0));
      }
      const int gx = static_cast<int>(i) % model.nw, gy = static_cast<int>(i) / model.nw;
      uvs[2 * i] = model.nw > 1 ? static_cast<float>(gx) / (model.nw - 1) : 0.0f;
      uvs[2 * i + 1] = model.nh > 1 ? static_cast<float>(gy) / (model.nh - 1) : 0.0f;
    }
    // Triangles with a non-finite corner are left out (a run that blew up still draws).
    std::vector<GLuint> indices;
    indices.reserve(3 * model.triangles.size());
    for (const auto& t : model.triangles) {
      if (x[t[0]].allFinite() && x[t[1]].allFinite() && x[t[2]].allFinite()) {
        indices.insert(indices.end(), {GLuint(t[0]), GLuint(t[1]), GLuint(t[2])});
      }
    }

    const Shading shading = options.shading;
    const bool lit = shading == Shading::phong || shading == Shading::texture ||
                     (heat && shading == Shading::normals);
    const bool textured = shading == Shading::texture && !heat;
    const bool coloured = heat || shading == Shading::normals || shading == Shading::wireframe;
    glPolygonMode(GL_FRONT_AND_BACK, shading == Shading::wireframe ? GL_LINE : GL_FILL);
    glLineWidth(std::max(
        1.0f, 0.5f * options.supersample));  // about half a pixel: 50x50 grids stay legible
    if (lit) {
      glEnable(GL_LIGHTING);
    } else {
      glDisable(GL_LIGHTING);
    }
    set_material(
        textured ? std::array{1.0f, 1.0f, 1.0f, 1.0f} : std::array{0.55f, 0.68f, 0.92f, 1.0f}, 0.3f,
        40.0f);
    if (coloured && lit) {
      glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
      glEnable(GL_COLOR_MATERIAL);
    }
    if (textured) {
      glEnable(GL_TEXTURE_2D);
      glBindTexture(GL_TEXTURE_2D, texture);
      glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
      glEnableClientState(GL_TEXTURE_COORD_ARRAY);
      glTexCoordPointer(2, GL_FLOAT, 0, uvs.data());
    }
    if (shading == Shading::wireframe && !heat) {
      std::fill(colours.begin(), colours.end(), 0.85f);
    }
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, vertices.data());
    glNormalPointer(GL_FLOAT, 0, normal_array.data());
    if (coloured) {
      glEnableClientState(GL_COLOR_ARRAY);
      glColorPointer(3, GL_FLOAT, 0, colours.data());
    }
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(indices.size()), GL_UNSIGNED_INT,
                   indices.data());
    glDisableClientState(GL_COLOR_ARRAY);
    glDisableClientState(GL_TEXTURE_COORD_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisable(GL_COLOR_MATERIAL);
    glDisable(GL_TEXTURE_2D);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  }

  // Averages supersample x supersample blocks of the GL buffer (rows bottom to top)
  // into a picture with rows top to bottom.
  Image read_back() const {
    const int s = options.supersample;
    Image image(options.panel_width, options.panel_height);
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < image.width; ++x) {
        int sum[3] = {0, 0, 0};
        for (int j = 0; j < s; ++j) {
          const int row = height - 1 - (y * s + j);
          for (int i = 0; i < s; ++i) {
            const std::uint8_t* p =
                &buffer[4 * (static_cast<std::size_t>(row) * width + x * s + i)];
            for (int c = 0; c < 3; ++c) sum[c] += p[c];
          }
        }
        std::uint8_t* out = image.pixel(x, y);
        for (int c = 0; c < 3; ++c)
          out[c] = static_cast<std::uint8_t>((sum[c] + s * s / 2) / (s * s));
      }
    }
    return image;
  }

  void draw_label(Image& image, const std::string& label) {
    if (label.empty()) return;
    const int size = label_font_size(image.height);
    const int pad = size / 2;
    const int width = font.width(label, size);
    shade_rect(image, 0, 0, width + 2 * pad, size + 2 * pad, 110);
    font.draw(&image, pad, pad + font.ascender(size), label, size, kText);
  }

  // A vertical colour bar from 0 (bottom) to heat_max (top), labelled in millimetres.
  Image colour_bar(int height_px, double heat_max) {
    const int size = label_font_size(height_px);
    const std::string top = format_millimetres(heat_max);
    const int text_width = std::max(font.width(top, size), font.width("distance", size));
    Image bar(std::max(3 * size + text_width, 6 * size), height_px);
    fill_rect(bar, 0, 0, bar.width, bar.height, kBackground);
    const int x0 = size, x1 = 2 * size;
    const int y0 = 3 * size, y1 = height_px - 2 * size;
    for (int y = y0; y < y1; ++y) {
      const Rgb colour = heat_colour(static_cast<double>(y1 - 1 - y) / std::max(1, y1 - 1 - y0));
      fill_rect(bar, x0, y, x1, y + 1, colour);
    }
    const int ascender = font.ascender(size);
    font.draw(&bar, size / 2, size / 2 + ascender, "distance", size, kText);
    const auto tick = [&](int y, const std::string& text) {
      fill_rect(bar, x1, y, x1 + size / 3, y + 1, kText);
      font.draw(&bar, x1 + size / 2, y + ascender / 2, text, size, kText);
    };
    tick(y0, top);
    tick((y0 + y1) / 2, format_millimetres(0.5 * heat_max));
    tick(y1 - 1, format_millimetres(0.0));
    return bar;
  }

  RenderOptions options;
  int width;                         // GL buffer, px
  int height;                        // GL buffer, px
  std::vector<std::uint8_t> buffer;  // RGBA, rows bottom to top (OSMesa's default)
  Font font;
  Mesh sphere;
  OSMesaContext context = nullptr;
  GLuint texture = 0;
};

Renderer::Renderer(const RenderOptions& options) {
  if (options.panel_width <= 0 || options.panel_height <= 0 || options.supersample <= 0) {
    throw std::invalid_argument("render: panel size and supersample must be positive");
  }
  impl_ = std::make_unique<Impl>(options);
}

Renderer::~Renderer() = default;

const RenderOptions& Renderer::options() const { return impl_->options; }

Image Renderer::render_panel(const Model& model, const Panel& panel, const Camera& camera,
                             double heat_max) {
  if (panel.positions.size() != static_cast<std::size_t>(model.vertex_count()) ||
      (!panel.heat.empty() && panel.heat.size() != panel.positions.size())) {
    throw std::invalid_argument("render: a panel needs one position (and heat value) per vertex");
  }
  impl_->make_current();
  impl_->set_up_frame(camera);
  impl_->draw_colliders(model, camera);
  impl_->draw_cloth(model, panel, heat_max > 0.0 ? heat_max : 1e-3);
  glFinish();
  Image image = impl_->read_back();
  impl_->draw_label(image, panel.label);
  return image;
}

std::array<std::string, 2> Renderer::gl_identity() {
  impl_->make_current();
  const auto text = [](GLenum name) {
    const GLubyte* value = glGetString(name);
    return value == nullptr ? std::string("unknown")
                            : std::string(reinterpret_cast<const char*>(value));
  };
  return {text(GL_RENDERER), text(GL_VERSION)};
}

const std::array<std::string, 2>& renderer_identity() {
  static const std::array<std::string, 2> identity = [] {
    RenderOptions small;
    small.panel_width = small.panel_height = 16;
    small.supersample = 1;
    return Renderer(small).gl_identity();
  }();
  return identity;
}

int side_by_side_width(int panels, int panel_width) {
  return panels * panel_width + (panels - 1) * kSeparatorWidth;
}

Image Renderer::side_by_side(const Model& model, std::span<const Panel> panels,
                             const Camera& camera) {
  if (panels.empty()) throw std::invalid_argument("render: no panel to draw");
  bool any_heat = false;
  double heat_max = impl_->options.heat_max;
  for (const Panel& panel : panels) {
    any_heat = any_heat || !panel.heat.empty();
    if (impl_->options.heat_max > 0.0) continue;
    for (double h : panel.heat) {
      if (std::isfinite(h)) heat_max = std::max(heat_max, h);
    }
  }
  // Identical runs have no distance to show: a 1 mm scale keeps the bar readable.
  if (!(heat_max > 0.0)) heat_max = 1e-3;

  const int w = impl_->options.panel_width, h = impl_->options.panel_height;
  const int count = static_cast<int>(panels.size());
  Image bar = any_heat ? impl_->colour_bar(h, heat_max) : Image();
  Image out(side_by_side_width(count, w) + (any_heat ? kSeparatorWidth + bar.width : 0), h);
  fill_rect(out, 0, 0, out.width, out.height, kSeparator);
  for (int i = 0; i < count; ++i) {
    blit(out, render_panel(model, panels[i], camera, heat_max), i * (w + kSeparatorWidth), 0);
  }
  if (any_heat) blit(out, bar, out.width - bar.width, 0);
  return out;
}

}  // namespace clothcmp::render
