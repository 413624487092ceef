#pragma once
// The read-only cloth model every solver simulates: one mesh, the same vertex order,
// the same springs, masses, pins, colliders and gravity. Built once from a SceneDef; never changed
// by a step. Vertex i is grid point (x, y) with i = y * nw + x (CS184's convention).
#include <array>
#include <cstdint>
#include <vector>

#include "core/scene.h"
#include "core/vec.h"

namespace clothcmp {

enum class SpringKind : std::uint8_t { structural = 0, shearing = 1, bending = 2 };
inline constexpr int kSpringKindCount = 3;
const char* spring_kind_name(SpringKind kind);

struct Spring {
  std::int32_t a;      // vertex index
  std::int32_t b;      // vertex index
  double rest_length;  // m, |x_a - x_b| in the initial positions
  SpringKind kind;
};

struct Model {
  int nw = 0;  // grid points along width (x)
  int nh = 0;  // grid points along height (y)

  // Per vertex, size nw*nh.
  std::vector<Vec3> initial_positions;   // m
  std::vector<Vec3> initial_velocities;  // m/s, the scene's throw; 0 for pinned vertices
  std::vector<double> mass;              // kg (pinned vertices keep their mass for energies)
  std::vector<double> inverse_mass;      // 1/kg, 0 for pinned vertices
  std::vector<std::uint8_t> pinned;      // 1 = never moves
  std::vector<std::int32_t> pinned_indices;

  // Every spring CS184 creates, in its creation order (vertex by vertex: structural
  // left, structural above, shearing upper-left, shearing upper-right, bending left 2,
  // bending above 2), disabled kinds included: CS184's deformation cap still runs
  // over them. Forces come only from enabled kinds.
  std::vector<Spring> springs;
  std::array<bool, kSpringKindCount> kind_enabled{};
  std::array<double, kSpringKindCount> kind_stiffness{};  // N/m; bending = scale * ks

  // Two triangles per grid quad, counter-clockwise seen from +y for a horizontal cloth.
  std::vector<std::array<std::int32_t, 3>> triangles;

  std::vector<SphereDef> spheres;
  std::vector<PlaneDef> planes;  // unit normals

  Vec3 gravity{0.0, -9.8, 0.0};  // m/s^2
  double thickness = 0.0095;     // m
  // Output frames, the times at which every solver is sampled. A solver's own step, its
  // damping and its integrator are its options, not part of the shared model.
  double frame_interval = 1.0 / 90.0;  // s between output frames
  int frame_count = 270;               // output frames after frame 0

  int vertex_count() const { return nw * nh; }
  int index(int x, int y) const { return y * nw + x; }
  // Stiffness a spring contributes to forces and elastic energy (0 when disabled).
  double stiffness(const Spring& s) const {
    const int k = static_cast<int>(s.kind);
    return kind_enabled[k] ? kind_stiffness[k] : 0.0;
  }
};

// Builds the model exactly as CS184's Cloth::buildGrid and buildClothMesh do. The
// vertical orientation's z jitter comes from a fixed-seed generator, so the same scene
// always gives the same mesh.
Model build_model(const SceneDef& scene);

}  // namespace clothcmp
