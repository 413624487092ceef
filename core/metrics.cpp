#include "core/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace clothcmp {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

bool all_finite(std::span<const Vec3> positions) {
  return std::all_of(positions.begin(), positions.end(),
                     [](const Vec3& x) { return x.allFinite(); });
}

// nanoflann's dataset interface over the triangle centroids.
struct CentroidCloud {
  const std::vector<Vec3>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CentroidCloud>,
                                        CentroidCloud, 3, std::uint32_t>;

// A nanoflann result set that keeps the exact nearest triangle. A triangle lies within
// radius r_t of its centroid c_t, so its distance is at least |p - c_t| - r_t: the tree
// need only visit centroids closer than best + max r_t, and a visited triangle needs
// the exact test only when |p - c_t| - r_t < best.
class NearestTriangle {
 public:
  using DistanceType = double;
  using IndexType = std::uint32_t;

  NearestTriangle(const Vec3& p, std::span<const std::array<std::int32_t, 3>> triangles,
                  std::span<const Vec3> positions, const std::vector<double>& radii,
                  double max_radius, double upper_bound)
      : p_(p),
        triangles_(triangles),
        positions_(positions),
        radii_(radii),
        max_radius_(max_radius),
        best_(upper_bound) {}

  double worstDist() const {
    if (best_ == kInfinity) return kInfinity;
    const double bound = best_ + max_radius_;
    return bound * bound;
  }
  bool addPoint(double centroid_distance_squared, std::uint32_t t) {
    if (best_ == 0.0) return false;  // on the surface: nothing can be closer, stop
    const double reach = best_ + radii_[t];
    if (centroid_distance_squared >= reach * reach) return true;
    const auto& tri = triangles_[t];
    best_ = std::min(best_, point_triangle_distance(p_, positions_[tri[0]], positions_[tri[1]],
                                                    positions_[tri[2]]));
    return true;
  }
  bool full() const { return true; }
  double best() const { return best_; }

 private:
  Vec3 p_;
  std::span<const std::array<std::int32_t, 3>> triangles_;
  std::span<const Vec3> positions_;
  const std::vector<double>& radii_;
  double max_radius_;
  double best_;
};

double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double length_squared = ab.squaredNorm();
  const double t =
      length_squared > 0.0 ? std::clamp((p - a).dot(ab) / length_squared, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace

double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.norm();  // vertex region a

  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.norm();  // vertex region b

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {  // edge region ab
    return (p - (a + d1 / (d1 - d3) * ab)).norm();
  }

  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.norm();  // vertex region c

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {  // edge region ac
    return (p - (a + d2 / (d2 - d6) * ac)).norm();
  }

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {  // edge region bc
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  }

  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {  // degenerate (zero-area) triangle: the nearest of its edges
    return std::min({point_segment_distance(p, a, b), point_segment_distance(p, b, c),
                     point_segment_distance(p, c, a)});
  }
  const double v = vb / sum, w = vc / sum;  // inside the face
  return (p - (a + v * ab + w * ac)).norm();
}

VertexDistance vertex_distance(std::span<const Vec3> a, std::span<const Vec3> b) {
  VertexDistance result;
  const std::size_t n = std::min(a.size(), b.size());
  if (n == 0) return result;
  double sum = 0.0, sum_squared = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = (a[i] - b[i]).norm();
    sum += d;
    sum_squared += d * d;
    // The first NaN wins, so a broken state shows as NaN at the vertex that broke.
    if (result.max_vertex < 0 || d > result.max || (std::isnan(d) && !std::isnan(result.max))) {
      result.max = d;
      result.max_vertex = static_cast<int>(i);
    }
  }
  result.mean = sum / static_cast<double>(n);
  result.rms = std::sqrt(sum_squared / static_cast<double>(n));
  return result;
}

std::vector<double> vertex_distances(std::span<const Vec3> a, std::span<const Vec3> b) {
  const std::size_t n = std::min(a.size(), b.size());
  std::vector<double> distances(n);
  for (std::size_t i = 0; i < n; ++i) distances[i] = (a[i] - b[i]).norm();
  return distances;
}

// Leaves of 32 centroids: of 4, 12 and 32, the fastest build plus queries on 50x50 cloth.
struct SurfaceIndex::Tree {
  explicit Tree(const std::vector<Vec3>& centroids)
      : cloud{&centroids}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(32)) {}
  CentroidCloud cloud;
  KdTree tree;
};

SurfaceIndex::SurfaceIndex(const Model& model, std::span<const Vec3> positions)
    : triangles_(model.triangles), positions_(positions) {
  // A non-finite surface has no meaningful distance; distance() then returns NaN.
  if (!all_finite(positions) || triangles_.empty()) return;
  on_surface_.assign(positions.size(), 0);
  centroids_.reserve(triangles_.size());
  radii_.reserve(triangles_.size());
  for (const auto& tri : triangles_) {
    const Vec3& x0 = positions[tri[0]];
    const Vec3& x1 = positions[tri[1]];
    const Vec3& x2 = positions[tri[2]];
    for (int k = 0; k < 3; ++k) on_surface_[tri[k]] = 1;
    const Vec3 centroid = (x0 + x1 + x2) / 3.0;
    const double radius =
        std::max({(x0 - centroid).norm(), (x1 - centroid).norm(), (x2 - centroid).norm()});
    centroids_.push_back(centroid);
    // Rounding in the centroid could put a vertex a hair outside the radius.
    radii_.push_back(radius * (1.0 + 1e-12));
    max_radius_ = std::max(max_radius_, radii_.back());
  }
  tree_ = std::make_unique<Tree>(centroids_);
}

SurfaceIndex::~SurfaceIndex() = default;

double SurfaceIndex::distance(const Vec3& p, double upper_bound) const {
  if (!tree_ || !p.allFinite()) return kNaN;
  NearestTriangle nearest(p, triangles_, positions_, radii_, max_radius_, upper_bound);
  const double query[3] = {p.x(), p.y(), p.z()};
  tree_->tree.findNeighbors(nearest, query, nanoflann::SearchParams());
  return nearest.best();
}

namespace {

// Mean and max over the vertices of `from` of the distance to the surface `to`.
void one_side(std::span<const Vec3> from, const SurfaceIndex& to, double& mean, double& max) {
  const std::span<const Vec3> to_positions = to.positions();
  double sum = 0.0;
  max = 0.0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    // Vertex i of the other state is on its surface: |x_i^from - x_i^to| bounds the
    // distance, and is tight when the states are close.
    const double bound = to.on_surface(static_cast<int>(i)) && i < to_positions.size()
                             ? (from[i] - to_positions[i]).norm()
                             : kInfinity;
    const double d = to.distance(from[i], bound);
    sum += d;
    if (std::isnan(d) || d > max) max = d;  // std::max would drop a NaN; once NaN, it stays
  }
  mean = sum / static_cast<double>(from.size());
}

}  // namespace

SurfaceDistance surface_distance(const SurfaceIndex& a, const SurfaceIndex& b) {
  SurfaceDistance result;
  if (a.positions().empty() || b.positions().empty()) return result;
  if (!all_finite(a.positions()) || !all_finite(b.positions())) {
    return {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  }
  one_side(a.positions(), b, result.mean_a_to_b, result.max_a_to_b);
  one_side(b.positions(), a, result.mean_b_to_a, result.max_b_to_a);
  result.chamfer = 0.5 * (result.mean_a_to_b + result.mean_b_to_a);
  // Not std::max: a NaN side (no surface to measure against) makes the whole figure NaN.
  result.hausdorff = std::isnan(result.max_a_to_b) || std::isnan(result.max_b_to_a)
                         ? kNaN
                         : std::max(result.max_a_to_b, result.max_b_to_a);
  return result;
}

SurfaceDistance surface_distance(const Model& model, std::span<const Vec3> a,
                                 std::span<const Vec3> b) {
  if (a.empty() || b.empty()) return {};
  if (!all_finite(a) || !all_finite(b)) return {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  return surface_distance(SurfaceIndex(model, a), SurfaceIndex(model, b));
}

Vec3 centre_of_mass(const Model& model, std::span<const Vec3> positions) {
  Vec3 weighted = Vec3::Zero();
  double total = 0.0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    weighted += model.mass[i] * positions[i];
    total += model.mass[i];
  }
  return total > 0.0 ? Vec3(weighted / total) : Vec3::Zero();
}

double ColliderPenetrations::max() const {
  double deepest = 0.0;
  for (const Penetration& p : spheres) deepest = std::max(deepest, p.depth);
  for (const Penetration& p : planes) deepest = std::max(deepest, p.depth);
  return deepest;
}

ColliderPenetrations collider_penetrations(const Model& model, std::span<const Vec3> positions) {
  const auto deepest = [&](const auto& collider, auto penetration) {
    Penetration result;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      const double depth = penetration(collider, positions[i]);
      if (depth > result.depth) {
        result.depth = depth;
        result.vertex = static_cast<int>(i);
      }
    }
    return result;
  };
  ColliderPenetrations result;
  for (const SphereDef& sphere : model.spheres) {
    result.spheres.push_back(deepest(sphere, sphere_penetration));
  }
  for (const PlaneDef& plane : model.planes) {
    result.planes.push_back(deepest(plane, plane_penetration));
  }
  return result;
}

StrainFigures strain_figures(const Model& model, std::span<const Vec3> positions) {
  StrainFigures figures;
  std::array<double, kSpringKindCount> sum{};
  for (int k = 0; k < kSpringKindCount; ++k) {
    // The kind carries force: exactly the springs with Model::stiffness(s) > 0.
    figures[k].enabled = model.kind_enabled[k] && model.kind_stiffness[k] > 0.0;
    figures[k].max = -kInfinity;
  }
  for (const Spring& s : model.springs) {
    KindStrain& kind = figures[static_cast<int>(s.kind)];
    if (!kind.enabled) continue;
    const double strain = (positions[s.a] - positions[s.b]).norm() / s.rest_length - 1.0;
    kind.max = std::max(kind.max, strain);
    sum[static_cast<int>(s.kind)] += strain;
    ++kind.count;
  }
  for (int k = 0; k < kSpringKindCount; ++k) {
    KindStrain& kind = figures[k];
    if (kind.count == 0) {
      kind.max = 0.0;
    } else {
      kind.mean = sum[k] / kind.count;
    }
  }
  return figures;
}

double max_strain(const StrainFigures& strain) {
  double largest = -kInfinity;
  for (const KindStrain& kind : strain) {
    if (kind.enabled && kind.count > 0) largest = std::max(largest, kind.max);
  }
  return largest == -kInfinity ? 0.0 : largest;
}

StateMetrics state_metrics(const Model& model, const StateView& state) {
  StateMetrics m;
  m.energies = energies(model, state.positions, state.velocities);
  m.centre_of_mass = centre_of_mass(model, state.positions);
  m.penetration = collider_penetrations(model, state.positions);
  m.strain = strain_figures(model, state.positions);
  m.centre_height = centre_of_mass_height(model, state.positions);
  for (const ColliderContact& contact : contact_areas(model, state.positions).colliders) {
    (contact.kind == ColliderKind::sphere ? m.sphere_contact : m.plane_contact)
        .push_back(contact.fraction);
  }
  m.drape_coefficient = drape_figures(model, state.positions).coefficient;
  return m;
}

namespace {

PairMetrics pair_metrics_with(const Model& model, const StateView& a, const StateView& b,
                              const SurfaceDistance& surface, const Model* model_b) {
  PairMetrics result;
  result.vertex = vertex_distance(a.positions, b.positions);
  result.surface = surface;
  result.a = state_metrics(model, a);
  result.b = state_metrics(model_b ? *model_b : model, b);
  result.centre_offset = (result.a.centre_of_mass - result.b.centre_of_mass).norm();
  return result;
}

}  // namespace

PairMetrics pair_metrics(const Model& model, const StateView& a, const StateView& b,
                         const Model* model_b) {
  return pair_metrics_with(model, a, b, surface_distance(model, a.positions, b.positions), model_b);
}

PairMetrics pair_metrics(const Model& model, const StateView& a, const SurfaceIndex& surface_a,
                         const StateView& b, const SurfaceIndex& surface_b, const Model* model_b) {
  return pair_metrics_with(model, a, b, surface_distance(surface_a, surface_b), model_b);
}

}  // namespace clothcmp
