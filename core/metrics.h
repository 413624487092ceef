#pragma once
// Comparison metrics as docs/metrics.md defines them: pure functions
// of states of the same Model (vertex i of one state is vertex i of the other). Energies
// are core/energy.h's; this file adds position differences, surface distances, the
// centre of mass, penetration per collider and strain per spring kind.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/shape_figures.h"
#include "core/vec.h"

namespace clothcmp {

// |x_i^A - x_i^B| over vertices.
struct VertexDistance {
  double rms = 0.0;     // m
  double mean = 0.0;    // m
  double max = 0.0;     // m
  int max_vertex = -1;  // vertex with the largest distance (the first of ties), -1 if none
};
VertexDistance vertex_distance(std::span<const Vec3> a, std::span<const Vec3> b);

// Per vertex |x_i^A - x_i^B| in m (a heatmap's values).
std::vector<double> vertex_distances(std::span<const Vec3> a, std::span<const Vec3> b);

// Index-free distances between two surfaces: every vertex of one state against the
// other state's triangles (exact point-to-triangle distances, found with a kd-tree).
struct SurfaceDistance {
  double mean_a_to_b = 0.0;  // m, mean over A's vertices of the distance to B's surface
  double mean_b_to_a = 0.0;  // m
  double max_a_to_b = 0.0;   // m, one-sided Hausdorff distance
  double max_b_to_a = 0.0;   // m
  double chamfer = 0.0;      // m, (mean_a_to_b + mean_b_to_a) / 2
  double hausdorff = 0.0;    // m, max(max_a_to_b, max_b_to_a)
};
SurfaceDistance surface_distance(const Model& model, std::span<const Vec3> a,
                                 std::span<const Vec3> b);

// The surface of one state (the Model's triangles in the given positions) indexed for
// point-to-surface queries. Keeps a reference to `positions`, which must outlive it.
class SurfaceIndex {
 public:
  SurfaceIndex(const Model& model, std::span<const Vec3> positions);
  ~SurfaceIndex();
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  // Distance in m from p to the nearest point of the surface (exact, not approximate).
  // `upper_bound` (m) is a distance the answer is known not to exceed, e.g. to one of
  // the surface's points; a tight one makes the search faster.
  double distance(const Vec3& p,
                  double upper_bound = std::numeric_limits<double>::infinity()) const;
  std::span<const Vec3> positions() const { return positions_; }
  // Whether vertex i is a corner of some triangle (a point of the surface).
  bool on_surface(int i) const {
    return i >= 0 && i < static_cast<int>(on_surface_.size()) && on_surface_[i];
  }

 private:
  struct Tree;  // nanoflann's kd-tree over the triangle centroids
  std::span<const std::array<std::int32_t, 3>> triangles_;
  std::span<const Vec3> positions_;
  std::vector<Vec3> centroids_;
  std::vector<double> radii_;             // per triangle: largest centroid-to-vertex distance, m
  std::vector<std::uint8_t> on_surface_;  // per vertex
  double max_radius_ = 0.0;
  std::unique_ptr<Tree> tree_;
};

// The same from indices already built (e.g. one run's index shared by all its pairs);
// both must be of the same Model.
SurfaceDistance surface_distance(const SurfaceIndex& a, const SurfaceIndex& b);

// Distance in m from p to the triangle (t0, t1, t2) (closest point by Voronoi regions,
// Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance(const Vec3& p, const Vec3& t0, const Vec3& t1, const Vec3& t2);

// Mass-weighted mean position (Model::mass), m.
Vec3 centre_of_mass(const Model& model, std::span<const Vec3> positions);

// Deepest vertex inside one collider.
struct Penetration {
  double depth = 0.0;  // m, max over vertices of the penetration, 0 when none is inside
  int vertex = -1;     // the deepest vertex, -1 when none is inside
};
// One entry per collider, in the Model's order.
struct ColliderPenetrations {
  std::vector<Penetration> spheres;
  std::vector<Penetration> planes;
  double max() const;  // m, deepest over all colliders
};
ColliderPenetrations collider_penetrations(const Model& model, std::span<const Vec3> positions);

// Strain: the one definition every output uses (metrics.csv's strain_max_<kind> and
// strain_mean_<kind>, frames.csv's and a run summary's max_strain, the report).
// The strain of a spring is |x_a - x_b| / L - 1: signed, positive when stretched and
// negative when compressed (not its absolute value). Only springs that carry force are
// measured: Model::stiffness(s) > 0, i.e. springs of an enabled kind of non-zero stiffness. A kind
// that does not carry force is not measured (enabled = false, zeros).
struct KindStrain {
  bool enabled = false;  // the kind carries force (enabled, stiffness > 0)
  double max = 0.0;      // largest strain (negative when every spring is compressed)
  double mean = 0.0;
  int count = 0;  // springs of that kind that carry force
};
using StrainFigures = std::array<KindStrain, kSpringKindCount>;  // indexed by SpringKind
StrainFigures strain_figures(const Model& model, std::span<const Vec3> positions);
// The largest strain over every measured kind (of every spring that carries force), 0
// when no spring carries force.
double max_strain(const StrainFigures& strain);

// One state as the metrics read it. Velocities may be empty (kinetic energy is then 0).
struct StateView {
  std::span<const Vec3> positions;   // m, one per vertex
  std::span<const Vec3> velocities;  // m/s, one per vertex, or empty
};

// Every figure of one state. The shape figures (core/shape_figures.h) do not depend on
// which vertex is where, so they compare runs whose folds differ.
struct StateMetrics {
  Energies energies;
  Vec3 centre_of_mass = Vec3::Zero();
  ColliderPenetrations penetration;
  StrainFigures strain;
  double centre_height = 0.0;          // m, centre_of_mass_height()
  std::vector<double> sphere_contact;  // per sphere, fraction of the cloth in contact
  std::vector<double> plane_contact;   // per plane
  double drape_coefficient = 0.0;      // drape_figures().coefficient
};
StateMetrics state_metrics(const Model& model, const StateView& state);

// Every figure of one pair of states at one frame.
struct PairMetrics {
  VertexDistance vertex;
  SurfaceDistance surface;
  double centre_offset = 0.0;  // m, |com_A - com_B|
  StateMetrics a;
  StateMetrics b;
};
// `model_b`: b's own model when a scene override gave it other springs or masses (same
// mesh); null: both are measured with `model`.
PairMetrics pair_metrics(const Model& model, const StateView& a, const StateView& b,
                         const Model* model_b = nullptr);
// The same with the two surfaces already indexed (built from a.positions and
// b.positions), so one state's index can serve several pairs. Finite states only.
PairMetrics pair_metrics(const Model& model, const StateView& a, const SurfaceIndex& surface_a,
                         const StateView& b, const SurfaceIndex& surface_b,
                         const Model* model_b = nullptr);

}  // namespace clothcmp
