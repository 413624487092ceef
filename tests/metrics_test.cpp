// Comparison metrics on states with known answers, and the kd-tree surface distance
// against a brute-force loop over every triangle.
#include "core/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {
namespace {

Model grid_model(int nw, int nh, bool bending = true) {
  SceneDef scene;
  scene.cloth.num_width_points = nw;
  scene.cloth.num_height_points = nh;
  scene.cloth.width = 0.8;
  scene.cloth.height = 0.6;
  scene.cloth.enable_bending = bending;
  return build_model(scene);
}

// A fixed, non-flat state: the horizontal grid with smooth waves and random jitter.
std::vector<Vec3> wavy(const Model& model, unsigned seed, double amplitude) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) {
    p.y() += amplitude * (std::sin(7.0 * p.x() + seed) * std::cos(5.0 * p.z()) + jitter(rng));
    p.x() += 0.2 * amplitude * jitter(rng);
    p.z() += 0.2 * amplitude * jitter(rng);
  }
  return x;
}

// Independent point-to-triangle distance: projection onto the plane when it falls inside
// (barycentric test), otherwise the nearest of the three edges.
double brute_point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const auto segment = [&](const Vec3& u, const Vec3& v) {
    const Vec3 e = v - u;
    const double t = std::clamp((p - u).dot(e) / e.squaredNorm(), 0.0, 1.0);
    return (p - (u + t * e)).norm();
  };
  const Vec3 n = (b - a).cross(c - a);
  const Vec3 q = p - n * (n.dot(p - a) / n.squaredNorm());
  const double area = n.norm();
  const double alpha = (b - q).cross(c - q).dot(n) / (area * area);
  const double beta = (c - q).cross(a - q).dot(n) / (area * area);
  const double gamma = 1.0 - alpha - beta;
  if (alpha >= 0.0 && beta >= 0.0 && gamma >= 0.0) return (p - q).norm();
  return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

double brute_distance_to_surface(const Model& model, std::span<const Vec3> surface, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : model.triangles) {
    best = std::min(best, brute_point_triangle(p, surface[t[0]], surface[t[1]], surface[t[2]]));
  }
  return best;
}

TEST(Metrics, IdenticalStatesGiveExactlyZero) {
  const Model model = grid_model(12, 9);
  const std::vector<Vec3> x = wavy(model, 3, 0.05);
  const std::vector<Vec3> copy = x;
  const PairMetrics m = pair_metrics(model, {x, {}}, {copy, {}});
  EXPECT_EQ(m.vertex.rms, 0.0);
  EXPECT_EQ(m.vertex.mean, 0.0);
  EXPECT_EQ(m.vertex.max, 0.0);
  EXPECT_EQ(m.surface.mean_a_to_b, 0.0);
  EXPECT_EQ(m.surface.mean_b_to_a, 0.0);
  EXPECT_EQ(m.surface.chamfer, 0.0);
  EXPECT_EQ(m.surface.hausdorff, 0.0);
  EXPECT_EQ(m.centre_offset, 0.0);
  EXPECT_EQ(m.a.energies.total(), m.b.energies.total());
  for (int k = 0; k < kSpringKindCount; ++k) {
    EXPECT_EQ(m.a.strain[k].max, m.b.strain[k].max);
    EXPECT_EQ(m.a.strain[k].mean, m.b.strain[k].mean);
  }
  for (double d : vertex_distances(x, copy)) EXPECT_EQ(d, 0.0);
}

TEST(Metrics, TranslatedStateGivesTheTranslation) {
  const Model model = grid_model(10, 7);
  const std::vector<Vec3> a = wavy(model, 5, 0.04);
  const Vec3 shift(0.03, -0.04, 0.012);
  std::vector<Vec3> b = a;
  for (Vec3& p : b) p += shift;
  const double d = shift.norm();
  const VertexDistance v = vertex_distance(a, b);
  EXPECT_NEAR(v.rms, d, 1e-12);
  EXPECT_NEAR(v.mean, d, 1e-12);
  EXPECT_NEAR(v.max, d, 1e-12);
  EXPECT_GE(v.max_vertex, 0);
  const PairMetrics m = pair_metrics(model, {a, {}}, {b, {}});
  EXPECT_NEAR(m.centre_offset, d, 1e-12);
  EXPECT_NEAR((m.b.centre_of_mass - m.a.centre_of_mass - shift).norm(), 0.0, 1e-12);
}

TEST(Metrics, MaxVertexIsTheMovedOne) {
  const Model model = grid_model(8, 8);
  const std::vector<Vec3> a = model.initial_positions;
  std::vector<Vec3> b = a;
  b[37].z() += 0.05;
  b[12].z() += 0.01;
  const VertexDistance v = vertex_distance(a, b);
  EXPECT_EQ(v.max_vertex, 37);
  EXPECT_NEAR(v.max, 0.05, 1e-15);
  EXPECT_NEAR(v.mean, 0.06 / 64.0, 1e-15);
  EXPECT_NEAR(v.rms, std::sqrt((0.05 * 0.05 + 0.01 * 0.01) / 64.0), 1e-15);
}

TEST(Metrics, LiftedFlatGridGivesChamferAndHausdorffOfTheLift) {
  const Model model = grid_model(15, 11);
  const std::vector<Vec3>& a = model.initial_positions;  // flat, at y = 1
  for (double lift : {0.001, 0.03, 0.4}) {
    std::vector<Vec3> b = a;
    for (Vec3& p : b) p.y() += lift;
    const SurfaceDistance s = surface_distance(model, a, b);
    EXPECT_NEAR(s.chamfer, lift, 1e-12) << lift;
    EXPECT_NEAR(s.hausdorff, lift, 1e-12) << lift;
    EXPECT_NEAR(s.mean_a_to_b, lift, 1e-12) << lift;
    EXPECT_NEAR(s.max_b_to_a, lift, 1e-12) << lift;
  }
}

TEST(Metrics, SurfaceDistanceMatchesBruteForce) {
  const Model model = grid_model(13, 10);
  const std::vector<Vec3> a = wavy(model, 11, 0.06);
  std::vector<Vec3> b = wavy(model, 29, 0.03);
  for (Vec3& p : b) p += Vec3(0.05, 0.02, -0.03);  // boundary vertices fall off the other sheet

  double sum_ab = 0.0, max_ab = 0.0, sum_ba = 0.0, max_ba = 0.0;
  for (const Vec3& p : a) {
    const double d = brute_distance_to_surface(model, b, p);
    sum_ab += d;
    max_ab = std::max(max_ab, d);
  }
  for (const Vec3& p : b) {
    const double d = brute_distance_to_surface(model, a, p);
    sum_ba += d;
    max_ba = std::max(max_ba, d);
  }
  const double n = static_cast<double>(a.size());
  const SurfaceDistance s = surface_distance(model, a, b);
  EXPECT_NEAR(s.mean_a_to_b, sum_ab / n, 1e-12);
  EXPECT_NEAR(s.mean_b_to_a, sum_ba / n, 1e-12);
  EXPECT_NEAR(s.max_a_to_b, max_ab, 1e-12);
  EXPECT_NEAR(s.max_b_to_a, max_ba, 1e-12);
  EXPECT_NEAR(s.chamfer, 0.5 * (sum_ab + sum_ba) / n, 1e-12);
  EXPECT_NEAR(s.hausdorff, std::max(max_ab, max_ba), 1e-12);
  EXPECT_GT(s.chamfer, 0.0);

  // Indices built once give the same figures.
  const SurfaceIndex index(model, b);
  const SurfaceDistance shared = surface_distance(SurfaceIndex(model, a), index);
  EXPECT_EQ(shared.chamfer, s.chamfer);
  EXPECT_EQ(shared.hausdorff, s.hausdorff);

  // Query points far from and all around the surface hit every Voronoi region.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> coordinate(-0.5, 1.5);
  for (int i = 0; i < 300; ++i) {
    const Vec3 p(coordinate(rng), coordinate(rng), coordinate(rng));
    EXPECT_NEAR(index.distance(p), brute_distance_to_surface(model, b, p), 1e-12);
  }
}

TEST(Metrics, PointTriangleDistanceInEachRegion) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_NEAR(point_triangle_distance(Vec3(0.2, 0.2, 0.5), a, b, c), 0.5, 1e-15);  // face
  EXPECT_NEAR(point_triangle_distance(Vec3(-1, -1, 0), a, b, c), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(point_triangle_distance(Vec3(2, 0, 0), a, b, c), 1.0, 1e-15);             // vertex b
  EXPECT_NEAR(point_triangle_distance(Vec3(0.5, -2, 0), a, b, c), 2.0, 1e-15);          // edge ab
  EXPECT_NEAR(point_triangle_distance(Vec3(1, 1, 0), a, b, c), std::sqrt(0.5), 1e-15);  // bc
  // A degenerate triangle is its longest edge.
  EXPECT_NEAR(point_triangle_distance(Vec3(0.5, 1, 0), a, b, Vec3(0.5, 0, 0)), 1.0, 1e-15);
}

TEST(Metrics, NonFiniteStateGivesNaN) {
  const Model model = grid_model(5, 5);
  std::vector<Vec3> b = model.initial_positions;
  b[3].x() = std::numeric_limits<double>::quiet_NaN();
  const SurfaceDistance s = surface_distance(model, model.initial_positions, b);
  EXPECT_TRUE(std::isnan(s.chamfer));
  EXPECT_TRUE(std::isnan(s.hausdorff));
  const VertexDistance v = vertex_distance(model.initial_positions, b);
  EXPECT_TRUE(std::isnan(v.max));
  EXPECT_EQ(v.max_vertex, 3);
}

// One column of points has no quad, so no triangle: there is no surface to measure
// against, and Hausdorff must say so as Chamfer does (std::max used to turn NaN into 0).
TEST(Metrics, AClothWithoutTrianglesGivesNaNHausdorffLikeChamfer) {
  const Model model = grid_model(1, 5);
  ASSERT_TRUE(model.triangles.empty());
  std::vector<Vec3> b = model.initial_positions;
  for (Vec3& x : b) x.y() += 0.1;
  const SurfaceDistance s = surface_distance(model, model.initial_positions, b);
  EXPECT_TRUE(std::isnan(s.chamfer));
  EXPECT_TRUE(std::isnan(s.hausdorff));
}

TEST(Metrics, PenetrationPerCollider) {
  SceneDef scene;
  scene.cloth.num_width_points = 6;
  scene.cloth.num_height_points = 6;
  scene.spheres.push_back({Vec3(0.5, 0.7, 0.5), 0.2, 0.0});
  scene.spheres.push_back({Vec3(5.0, 5.0, 5.0), 0.1, 0.0});
  scene.planes.push_back({Vec3(0.0, 0.85, 0.0), Vec3::UnitY(), 0.0});
  const Model model = build_model(scene);
  std::vector<Vec3> x = model.initial_positions;  // y = 1: outside all three
  ColliderPenetrations none = collider_penetrations(model, x);
  ASSERT_EQ(none.spheres.size(), 2u);
  ASSERT_EQ(none.planes.size(), 1u);
  EXPECT_EQ(none.max(), 0.0);
  EXPECT_EQ(none.spheres[0].vertex, -1);
  EXPECT_EQ(none.planes[0].vertex, -1);

  x[14] = Vec3(0.5, 0.83, 0.5);  // 0.07 inside the sphere, 0.02 below the plane
  x[20] = Vec3(0.55, 0.8, 0.5);  // 0.2 - |(0.05, 0.1)| inside the sphere, 0.05 below the plane
  x[21] = Vec3(0.1, 0.7, 0.1);   // 0.15 below the plane, outside the sphere
  const ColliderPenetrations p = collider_penetrations(model, x);
  const double sphere_depth = 0.2 - Vec3(0.05, 0.1, 0.0).norm();
  EXPECT_NEAR(p.spheres[0].depth, sphere_depth, 1e-12);
  EXPECT_EQ(p.spheres[0].vertex, 20);
  EXPECT_EQ(p.spheres[1].depth, 0.0);
  EXPECT_EQ(p.spheres[1].vertex, -1);
  EXPECT_NEAR(p.planes[0].depth, 0.15, 1e-12);
  EXPECT_EQ(p.planes[0].vertex, 21);
  EXPECT_NEAR(p.max(), 0.15, 1e-12);
}

TEST(Metrics, StrainPerKindOfAUniformStretch) {
  const int nw = 5, nh = 4;
  const Model model = grid_model(nw, nh, /*bending=*/false);
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) p.x() *= 1.1;  // stretch along x by 10 %
  const StrainFigures s = strain_figures(model, x);

  const auto structural = s[static_cast<int>(SpringKind::structural)];
  const int along_x = (nw - 1) * nh, along_z = nw * (nh - 1);
  EXPECT_TRUE(structural.enabled);
  EXPECT_EQ(structural.count, along_x + along_z);
  EXPECT_NEAR(structural.max, 0.1, 1e-12);
  EXPECT_NEAR(structural.mean, 0.1 * along_x / (along_x + along_z), 1e-12);

  const auto shearing = s[static_cast<int>(SpringKind::shearing)];
  const double dx = 0.8 / (nw - 1), dz = 0.6 / (nh - 1);
  const double diagonal = std::sqrt(1.21 * dx * dx + dz * dz) / std::hypot(dx, dz) - 1.0;
  EXPECT_EQ(shearing.count, 2 * (nw - 1) * (nh - 1));
  EXPECT_NEAR(shearing.max, diagonal, 1e-12);
  EXPECT_NEAR(shearing.mean, diagonal, 1e-12);

  const auto bending = s[static_cast<int>(SpringKind::bending)];
  EXPECT_FALSE(bending.enabled);
  EXPECT_EQ(bending.count, 0);
  EXPECT_EQ(bending.max, 0.0);

  const StrainFigures rest = strain_figures(model, model.initial_positions);
  EXPECT_EQ(rest[0].max, 0.0);
  EXPECT_EQ(rest[0].mean, 0.0);
}

TEST(Metrics, CentreOfMassIsMassWeighted) {
  Model model = grid_model(3, 3);
  model.mass.assign(model.vertex_count(), 1.0);
  model.mass[0] = 7.0;  // the corner at the origin side pulls the centre towards it
  const Vec3 com = centre_of_mass(model, model.initial_positions);
  Vec3 expected = Vec3::Zero();
  double total = 0.0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    expected += model.mass[i] * model.initial_positions[i];
    total += model.mass[i];
  }
  expected /= total;
  EXPECT_NEAR((com - expected).norm(), 0.0, 1e-15);
  EXPECT_LT(com.x(), 0.4);  // the plain mean would be 0.4 (width 0.8)
}

}  // namespace
}  // namespace clothcmp
