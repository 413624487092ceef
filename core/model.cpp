#include "core/model.h"

#include <cstdint>
#include <random>

namespace clothcmp {

const char* spring_kind_name(SpringKind kind) {
  switch (kind) {
    case SpringKind::structural:
      return "structural";
    case SpringKind::shearing:
      return "shearing";
    case SpringKind::bending:
      return "bending";
  }
  return "unknown";
}

namespace {

// Uniform in [lo, hi) from the top 53 bits of a 64-bit draw: the same numbers on every
// platform, unlike std::uniform_real_distribution whose algorithm is unspecified.
double uniform(std::mt19937_64& rng, double lo, double hi) {
  const double unit = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * unit;
}

// Grid coordinate u in metres of point i of n spanning `extent` (CS184: first at 0, last
// at extent).
double grid_coordinate(int i, int n, double extent) {
  return n > 1 ? static_cast<double>(i) / (n - 1) * extent : 0.0;
}

void add_vertices(const SceneDef& scene, Model& model) {
  const ClothDef& cloth = scene.cloth;
  const int n = model.vertex_count();
  model.initial_positions.resize(n);
  // CS184 uses rand() for the vertical cloth's z offset; a fixed seed keeps meshes
  // reproducible.
  std::mt19937_64 rng(184);
  for (int y = 0; y < model.nh; ++y) {
    for (int x = 0; x < model.nw; ++x) {
      const double u = grid_coordinate(x, model.nw, cloth.width);
      const double v = grid_coordinate(y, model.nh, cloth.height);
      Vec3& p = model.initial_positions[model.index(x, y)];
      if (cloth.orientation == Orientation::horizontal) {
        p = Vec3(u, 1.0, v);
      } else {
        p = Vec3(u, v, uniform(rng, -0.001, 0.001));
      }
    }
  }

  // CS184: mass = width * height * density / num_width_points / num_height_points.
  const double point_mass = cloth.width * cloth.height * cloth.density / model.nw / model.nh;
  model.mass.assign(n, point_mass);
  model.inverse_mass.assign(n, 1.0 / point_mass);
  model.pinned.assign(n, 0);
  for (const auto& pin : cloth.pinned) {
    const int i = model.index(pin[0], pin[1]);
    if (model.pinned[i]) continue;
    model.pinned[i] = 1;
    model.inverse_mass[i] = 0.0;
  }
  model.initial_velocities.assign(n, cloth.initial_velocity);
  for (int i = 0; i < n; ++i) {
    if (!model.pinned[i]) continue;
    model.pinned_indices.push_back(i);
    model.initial_velocities[i] = Vec3::Zero();
  }
}

// CS184's buildClothMesh spring order: vertex by vertex, each adding the springs to
// neighbours that exist.
void add_springs(Model& model) {
  const auto add = [&](int a, int b, SpringKind kind) {
    const double rest = (model.initial_positions[a] - model.initial_positions[b]).norm();
    model.springs.push_back({a, b, rest, kind});
  };
  for (int y = 0; y < model.nh; ++y) {
    for (int x = 0; x < model.nw; ++x) {
      const int i = model.index(x, y);
      if (x >= 1) add(i, model.index(x - 1, y), SpringKind::structural);
      if (y >= 1) add(i, model.index(x, y - 1), SpringKind::structural);
      if (x >= 1 && y >= 1) add(i, model.index(x - 1, y - 1), SpringKind::shearing);
      if (x + 1 < model.nw && y >= 1) add(i, model.index(x + 1, y - 1), SpringKind::shearing);
      if (x >= 2) add(i, model.index(x - 2, y), SpringKind::bending);
      if (y >= 2) add(i, model.index(x, y - 2), SpringKind::bending);
    }
  }
}

// CS184: per quad with A = (x, y), B = (x+1, y), C = (x, y+1), D = (x+1, y+1), the
// triangles (A, C, B) and (B, C, D).
void add_triangles(Model& model) {
  for (int y = 0; y + 1 < model.nh; ++y) {
    for (int x = 0; x + 1 < model.nw; ++x) {
      const int a = model.index(x, y), b = model.index(x + 1, y);
      const int c = model.index(x, y + 1), d = model.index(x + 1, y + 1);
      model.triangles.push_back({a, c, b});
      model.triangles.push_back({b, c, d});
    }
  }
}

}  // namespace

Model build_model(const SceneDef& scene) {
  Model model;
  model.nw = scene.cloth.num_width_points;
  model.nh = scene.cloth.num_height_points;
  add_vertices(scene, model);
  add_springs(model);
  add_triangles(model);
  // After the springs: their rest lengths are the grid's, the pins hold off it.
  for (const int i : model.pinned_indices) model.initial_positions[i] += scene.cloth.pin_offset;

  model.kind_enabled = {scene.cloth.enable_structural, scene.cloth.enable_shearing,
                        scene.cloth.enable_bending};
  // Every solver reads these (bullet_ref's mapping too), so a scale changes all of them.
  model.kind_stiffness = {scene.mycloth.structural_scale * scene.cloth.ks,
                          scene.mycloth.shearing_scale * scene.cloth.ks,
                          scene.mycloth.bending_scale * scene.cloth.ks};
  model.spheres = scene.spheres;
  model.planes = scene.planes;
  model.gravity = scene.simulation.gravity;
  model.thickness = scene.cloth.thickness;
  model.frame_interval = scene.frame_interval();
  model.frame_count = scene.frame_count();
  return model;
}

}  // namespace clothcmp
