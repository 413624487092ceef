// Fold-insensitive shape figures (core/shape_figures.h) on states whose answers follow from
// geometry: flat, tilted, folded and hanging cloths, and the shadow grid against an
// independent point-in-triangle test; run phases on synthetic kinetic-energy series.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "core/shape_figures.h"

namespace clothcmp {
namespace {

constexpr double kPi = std::numbers::pi;

// A horizontal cloth: vertex (i, j) at (i * W / (nw - 1), 1, j * H / (nh - 1)).
Model cloth(int nw, int nh, double width, double height) {
  SceneDef scene;
  scene.cloth.num_width_points = nw;
  scene.cloth.num_height_points = nh;
  scene.cloth.width = width;
  scene.cloth.height = height;
  return build_model(scene);
}

Model with_sphere(Model model, double radius) {
  model.spheres.push_back({Vec3(0.5, 0.5, 0.5), radius, 0.0});
  return model;
}

// Shadow error bound of an axis-aligned W x H rectangle whose corner is the grid's corner:
// along each side the centres counted are floor(W / h + 1/2), within h / 2 of W / h, so
// |n_u h n_v h - W H| <= h / 2 (W + H) + h^2 / 4.
double aligned_rectangle_bound(double w, double h_side, double cell) {
  return 0.5 * cell * (w + h_side) + 0.25 * cell * cell;
}

// The header's bound for any outline: 4 h (P + h) for one outline piece of length P.
double outline_bound(double perimeter, double cell) { return 4.0 * cell * (perimeter + cell); }

// --- Centre of mass and rest areas ---------------------------------------------------

TEST(ShapeFigures, CentreOfMassHeightIsTheMassWeightedMeanHeight) {
  Model model = cloth(3, 2, 1.0, 1.0);
  model.mass = {1, 2, 3, 4, 5, 5};
  std::vector<Vec3> x = model.initial_positions;
  for (int i = 0; i < 6; ++i) x[i].y() = i;  // heights 0..5
  // (0*1 + 1*2 + 2*3 + 3*4 + 4*5 + 5*5) / 20 = 65 / 20
  EXPECT_DOUBLE_EQ(centre_of_mass_height(model, x), 65.0 / 20.0);
  // Gravity along -x: height is x.
  model.gravity = Vec3(-9.8, 0, 0);
  for (int i = 0; i < 6; ++i) x[i] = Vec3(i, 7.0, 0.0);
  EXPECT_NEAR(centre_of_mass_height(model, x), 65.0 / 20.0, 1e-12);
}

TEST(ShapeFigures, RestAreasOfAGrid) {
  const Model model = cloth(5, 4, 0.8, 0.6);
  const double dx = 0.2, dz = 0.2;
  EXPECT_NEAR(cloth_rest_area(model), 0.8 * 0.6, 1e-14);
  const std::vector<double> a = vertex_rest_areas(model);
  double sum = 0.0;
  for (double v : a) sum += v;
  EXPECT_NEAR(sum, 0.48, 1e-14);
  // Quad (A, B, C, D) = ((x, y), (x+1, y), (x, y+1), (x+1, y+1)) is cut into (A, C, B) and
  // (B, C, D): corner (0, 0) is in one triangle, corner (nw-1, 0) in two, inner vertices
  // in six.
  EXPECT_NEAR(a[model.index(0, 0)], dx * dz / 6.0, 1e-15);
  EXPECT_NEAR(a[model.index(4, 0)], dx * dz / 3.0, 1e-15);
  EXPECT_NEAR(a[model.index(2, 1)], dx * dz, 1e-15);
}

// --- Contact areas --------------------------------------------------------------------

TEST(ShapeFigures, FlatClothOnAPlaneTouchesItAllAndNotADistantSphere) {
  Model model = cloth(11, 11, 1.0, 1.0);
  model.spheres.push_back({Vec3(5, 5, 5), 0.5, 0.0});
  model.planes.push_back({Vec3(0, 1, 0), Vec3::UnitY(), 0.0});
  const ContactAreas c = contact_areas(model, model.initial_positions);
  ASSERT_EQ(c.colliders.size(), 2u);
  EXPECT_EQ(c.colliders[0].kind, ColliderKind::sphere);
  EXPECT_EQ(c.colliders[0].index, 0);
  EXPECT_EQ(c.colliders[0].area, 0.0);
  EXPECT_EQ(c.colliders[0].vertices, 0);
  EXPECT_EQ(c.colliders[1].kind, ColliderKind::plane);
  EXPECT_EQ(c.colliders[1].index, 0);
  EXPECT_NEAR(c.colliders[1].area, 1.0, 1e-12);
  EXPECT_NEAR(c.colliders[1].fraction, 1.0, 1e-12);
  EXPECT_EQ(c.colliders[1].vertices, 121);
  EXPECT_NEAR(c.any_area, 1.0, 1e-12);
  EXPECT_NEAR(c.cloth_area, 1.0, 1e-12);
}

TEST(ShapeFigures, ContactDistanceDefaultsToTheThickness) {
  Model model = cloth(11, 11, 1.0, 1.0);
  model.thickness = 0.0095;
  EXPECT_EQ(default_contact_distance(model), 0.0095);
  model.planes.push_back({Vec3(0, 1.0 - 0.009, 0), Vec3::UnitY(), 0.0});  // 9 mm below
  model.planes.push_back({Vec3(0, 1.0 - 0.010, 0), Vec3::UnitY(), 0.0});  // 10 mm below
  const ContactAreas c = contact_areas(model, model.initial_positions);
  EXPECT_NEAR(c.colliders[0].area, 1.0, 1e-12);
  EXPECT_EQ(c.colliders[1].area, 0.0);
  EXPECT_NEAR(contact_areas(model, model.initial_positions, 0.011).colliders[1].area, 1.0, 1e-12);
  model.thickness = 0.0;
  EXPECT_EQ(default_contact_distance(model), 0.005);
}

TEST(ShapeFigures, ContactAreaCountsTheLumpedAreaOfTouchingRows) {
  // Rows j < k lie on the floor, the rest 0.5 m above it. Row 0 owns half a row strip of
  // the mesh, every inner row a whole one: touching area W dz (k - 1/2).
  Model model = cloth(9, 9, 0.8, 0.8);
  model.planes.push_back({Vec3(0, 0, 0), Vec3::UnitY(), 0.0});
  std::vector<Vec3> x = model.initial_positions;
  const int k = 4;
  for (int j = 0; j < 9; ++j) {
    for (int i = 0; i < 9; ++i) x[model.index(i, j)].y() = j < k ? 0.0 : 0.5;
  }
  x[model.index(0, 0)].y() = -0.2;  // inside the floor still touches it
  const ContactAreas c = contact_areas(model, x);
  EXPECT_NEAR(c.colliders[0].area, 0.8 * 0.1 * (k - 0.5), 1e-12);
  EXPECT_NEAR(c.colliders[0].fraction, 0.1 * (k - 0.5) / 0.8, 1e-12);
  EXPECT_EQ(c.colliders[0].vertices, 9 * k);
}

TEST(ShapeFigures, ContactWithASphereAndOverlapCountedOnceInAnyArea) {
  Model model = cloth(9, 9, 1.0, 1.0);
  const SphereDef sphere{Vec3(0.5, 0.0, 0.5), 0.4, 0.0};
  model.spheres.push_back(sphere);
  model.planes.push_back({Vec3(0, 0, 0), Vec3::UnitY(), 0.0});
  // Every vertex moved onto the sphere, along its ray from the centre.
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) p = sphere.origin + sphere.radius * (p - sphere.origin).normalized();
  ContactAreas c = contact_areas(model, x);
  EXPECT_NEAR(c.colliders[0].area, 1.0, 1e-12);
  EXPECT_NEAR(c.any_area, 1.0, 1e-12);
  // A non-finite vertex touches nothing.
  x[model.index(4, 4)] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  c = contact_areas(model, x);
  EXPECT_NEAR(c.colliders[0].area, 1.0 - 1.0 / 64.0, 1e-12);  // inner vertex: dx * dz
}

// --- Shadow and drape coefficient ------------------------------------------------------

TEST(ShapeFigures, FlatClothCastsItsWholeAreaAndHasDrapeCoefficientOne) {
  const Model model = cloth(50, 50, 1.0, 1.0);
  const ShadowGrid grid = shadow_grid(model, model.initial_positions);
  // A quarter of the 1/49 m spacing.
  EXPECT_NEAR(grid.cell_size, 1.0 / 49.0 / 4.0, 1e-15);
  const double bound = aligned_rectangle_bound(1.0, 1.0, grid.cell_size);
  EXPECT_NEAR(grid.area(), 1.0, bound);
  const DrapeFigures no_sphere = drape_figures(model, model.initial_positions);
  EXPECT_EQ(no_sphere.support_area, 0.0);
  EXPECT_NEAR(no_sphere.cloth_area, 1.0, 1e-12);
  EXPECT_NEAR(no_sphere.coefficient, 1.0, bound);

  const Model over_sphere = with_sphere(model, 0.2);
  const DrapeFigures d = drape_figures(over_sphere, over_sphere.initial_positions);
  EXPECT_NEAR(d.support_area, kPi * 0.04, 1e-15);
  EXPECT_NEAR(d.coefficient, 1.0, bound / (1.0 - kPi * 0.04));
}

TEST(ShapeFigures, TiltedClothCastsItsAreaTimesTheCosine) {
  // Turned by 60 degrees about the x axis: a W x H cos 60 rectangle, axis-aligned.
  const Model model = cloth(41, 31, 1.2, 0.9);
  const double angle = kPi / 3.0;
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) p = Vec3(p.x(), 1.0 + p.z() * std::sin(angle), p.z() * std::cos(angle));
  const ShadowGrid grid = shadow_grid(model, x);
  const double projected = 1.2 * 0.9 * std::cos(angle);
  EXPECT_NEAR(grid.area(), projected, aligned_rectangle_bound(1.2, 0.9 * 0.5, grid.cell_size));
  EXPECT_NEAR(drape_figures(model, x).coefficient, 0.5,
              aligned_rectangle_bound(1.2, 0.45, grid.cell_size) / 1.08);
}

TEST(ShapeFigures, ClothTurnedInTheFloorPlaneKeepsItsArea) {
  const Model model = cloth(50, 50, 1.0, 1.0);
  const double angle = 0.61;  // about 35 degrees: no edge along a grid axis
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) {
    p = Vec3(std::cos(angle) * p.x() - std::sin(angle) * p.z(), p.y(),
             std::sin(angle) * p.x() + std::cos(angle) * p.z());
  }
  const ShadowGrid grid = shadow_grid(model, x);
  EXPECT_NEAR(grid.area(), 1.0, outline_bound(4.0, grid.cell_size));
  // Finer cells: the same bound shrinks with them.
  const ShadowGrid fine = shadow_grid(model, x, {.cell_size = grid.cell_size / 4.0});
  EXPECT_NEAR(fine.area(), 1.0, outline_bound(4.0, fine.cell_size));
}

TEST(ShapeFigures, FloorFollowsGravity) {
  // Gravity along -z: the cloth standing in the x-y plane lies flat on that floor.
  Model model = cloth(21, 21, 1.0, 1.0);
  model.gravity = Vec3(0, 0, -9.8);
  const FloorAxes axes = floor_axes(model);
  EXPECT_NEAR(axes.u.dot(up_direction(model)), 0.0, 1e-15);
  EXPECT_NEAR(axes.v.dot(up_direction(model)), 0.0, 1e-15);
  EXPECT_NEAR(axes.u.dot(axes.v), 0.0, 1e-15);
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) p = Vec3(p.x(), p.z(), 0.3);
  const ShadowGrid grid = shadow_grid(model, x);
  EXPECT_NEAR(grid.area(), 1.0, outline_bound(4.0, grid.cell_size));
  // And the cloth flat in x-z now casts no shadow.
  EXPECT_EQ(shadow_area(model, model.initial_positions), 0.0);
}

// Folds a horizontal cloth along the column x = W / 2 (nw odd): the half beyond is mirrored
// onto the half before, 1 cm above it.
std::vector<Vec3> folded_in_half(const Model& model, double width) {
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) {
    if (p.x() > 0.5 * width) p = Vec3(width - p.x(), p.y() + 0.01, p.z());
  }
  return x;
}

TEST(ShapeFigures, ClothFoldedInHalfCastsHalfItsArea) {
  const Model model = cloth(21, 25, 1.0, 0.8);
  const std::vector<Vec3> x = folded_in_half(model, 1.0);
  const ShadowGrid grid = shadow_grid(model, x);
  const double bound = aligned_rectangle_bound(0.5, 0.8, grid.cell_size);
  EXPECT_NEAR(grid.area(), 0.4, bound);
  EXPECT_NEAR(drape_figures(model, x).coefficient, 0.5, bound / 0.8);
  const Model over_sphere = with_sphere(model, 0.1);
  const double support = kPi * 0.01;
  EXPECT_NEAR(drape_figures(over_sphere, x).coefficient, (0.4 - support) / (0.8 - support),
              bound / (0.8 - support));
}

TEST(ShapeFigures, FoldAtAQuarterOverlapsAndOverhangs) {
  // Mirrored about z = H/4: z in [H/4, H] goes to [-H/2, H/4], over the unfolded quarter
  // [0, H/4] and beyond it; the union is [-H/2, H/4], three quarters of the cloth.
  const Model model = cloth(17, 21, 0.6, 1.0);
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) {
    if (p.z() > 0.25) p = Vec3(p.x(), p.y() + 0.01, 0.5 - p.z());
  }
  const ShadowGrid grid = shadow_grid(model, x);
  EXPECT_NEAR(grid.area(), 0.6 * 0.75, aligned_rectangle_bound(0.6, 0.75, grid.cell_size));
}

TEST(ShapeFigures, ThreeLayerZFoldCastsAThird) {
  // Columns 0-10, 10-20, 20-30 of nw = 31 stacked over [0, W / 3].
  const Model model = cloth(31, 11, 0.9, 0.5);
  std::vector<Vec3> x = model.initial_positions;
  const double third = 0.3;
  for (Vec3& p : x) {
    if (p.x() > 2 * third) {
      p = Vec3(p.x() - 2 * third, p.y() + 0.02, p.z());
    } else if (p.x() > third) {
      p = Vec3(2 * third - p.x(), p.y() + 0.01, p.z());
    }
  }
  const ShadowGrid grid = shadow_grid(model, x);
  EXPECT_NEAR(grid.area(), 0.3 * 0.5, aligned_rectangle_bound(0.3, 0.5, grid.cell_size));
}

TEST(ShapeFigures, HangingClothCastsNoShadow) {
  SceneDef scene;
  scene.cloth.orientation = Orientation::vertical;
  scene.cloth.num_width_points = 30;
  scene.cloth.num_height_points = 30;
  const Model model = build_model(scene);
  // Straight down, z = 0: every triangle is seen edge-on.
  std::vector<Vec3> straight = model.initial_positions;
  for (Vec3& p : straight) p.z() = 0.0;
  EXPECT_EQ(shadow_area(model, straight), 0.0);
  // A curtain, z = 0.05 sin(9 x): every triangle has two vertices one above the other, so
  // it is still edge-on.
  std::vector<Vec3> curtain = straight;
  for (Vec3& p : curtain) p.z() = 0.05 * std::sin(9.0 * p.x());
  EXPECT_EQ(shadow_area(model, curtain), 0.0);
  // The initial mesh's +-1 mm z jitter: a strip at most 2 mm deep, less than half the
  // 8.6 mm cell, so no cell centre lies in it.
  const ShadowGrid jittered = shadow_grid(model, model.initial_positions);
  ASSERT_GT(jittered.cell_size, 0.004);
  EXPECT_EQ(jittered.area(), 0.0);
  // Over a sphere DC is -A_support / (A_cloth - A_support). The jitter is in the rest
  // mesh, so the rest area is a little above W H: the triangles are tilted by at most
  // 2 mm over the 34 mm spacing, a factor below 1 + 0.004.
  const double rest = cloth_rest_area(model);
  EXPECT_GE(rest, 1.0 - 1e-12);
  EXPECT_LE(rest, 1.004);
  const Model over_sphere = with_sphere(model, 0.2);
  const double support = kPi * 0.04;
  EXPECT_NEAR(drape_figures(over_sphere, straight).coefficient, -support / (rest - support), 1e-12);
}

// Independent reference of the sampled union: every cell centre against every triangle
// (in metres, by the signs of three cross products), no sharing of code with the grid.
std::vector<std::uint8_t> brute_force_cover(const Model& model, std::span<const Vec3> x,
                                            const ShadowGrid& grid) {
  std::vector<std::uint8_t> cover(grid.covered.size(), 0);
  const auto cross = [](double au, double av, double bu, double bv, double pu, double pv) {
    return (bu - au) * (pv - av) - (bv - av) * (pu - au);
  };
  for (const auto& t : model.triangles) {
    const Vec3 &a = x[t[0]], &b = x[t[1]], &c = x[t[2]];  // floor coordinates (x, z)
    const double area = cross(a.x(), a.z(), b.x(), b.z(), c.x(), c.z());
    if (area == 0.0) continue;
    for (int j = 0; j < grid.cells_v; ++j) {
      const double pv = grid.min_v + (j + 0.5) * grid.cell_size;
      if (pv < std::min({a.z(), b.z(), c.z()}) || pv > std::max({a.z(), b.z(), c.z()})) continue;
      for (int i = 0; i < grid.cells_u; ++i) {
        const double pu = grid.min_u + (i + 0.5) * grid.cell_size;
        const double s = area > 0 ? 1.0 : -1.0;
        if (s * cross(a.x(), a.z(), b.x(), b.z(), pu, pv) >= 0 &&
            s * cross(b.x(), b.z(), c.x(), c.z(), pu, pv) >= 0 &&
            s * cross(c.x(), c.z(), a.x(), a.z(), pu, pv) >= 0) {
          cover[i + grid.cells_u * j] = 1;
        }
      }
    }
  }
  return cover;
}

TEST(ShapeFigures, ShadowOfACrumpledClothIsTheUnionOfItsTriangles) {
  const Model model = cloth(24, 20, 1.0, 0.8);
  for (unsigned seed = 1; seed <= 4; ++seed) {
    // Accordion folds in x (the map x -> sin folds the cloth over itself several times),
    // a swirl and random jitter: many overlapping layers and both orientations.
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.01, 0.01);
    std::vector<Vec3> x = model.initial_positions;
    for (Vec3& p : x) {
      const double u = p.x(), w = p.z();
      p = Vec3(0.3 * std::sin((3.0 + seed) * u) + 0.1 * w * w + jitter(rng),
               0.2 * std::cos(4.0 * u * w) + jitter(rng),
               w + 0.15 * std::sin(5.0 * u + seed) + jitter(rng));
    }
    const ShadowGrid grid = shadow_grid(model, x);
    const std::vector<std::uint8_t> reference = brute_force_cover(model, x, grid);
    int mismatches = 0;
    for (std::size_t c = 0; c < reference.size(); ++c)
      mismatches += grid.covered[c] != reference[c];
    EXPECT_EQ(mismatches, 0) << "seed " << seed;
    // Folded over itself, the shadow is smaller than the cloth.
    EXPECT_LT(grid.area(), 0.8) << "seed " << seed;
    EXPECT_GT(grid.covered_count(), 0) << "seed " << seed;
  }
}

TEST(ShapeFigures, GridIsCappedAndNonFiniteStatesGiveNaN) {
  const Model model = cloth(20, 20, 1.0, 1.0);
  std::vector<Vec3> x = model.initial_positions;
  // One vertex flung 1e12 m away: the grid coarsens to fit instead of allocating.
  x[7].x() = 1e12;
  const ShadowGrid far = shadow_grid(model, x);
  EXPECT_LE(static_cast<std::int64_t>(far.cells_u) * far.cells_v, ShadowOptions{}.max_cells);
  EXPECT_TRUE(std::isfinite(far.area()));
  // A small cap on a flat cloth: coarse cells, area within their bound.
  const ShadowGrid coarse = shadow_grid(model, model.initial_positions, {.max_cells = 100});
  EXPECT_LE(coarse.cells_u * coarse.cells_v, 100);
  EXPECT_NEAR(coarse.area(), 1.0, aligned_rectangle_bound(1.0, 1.0, coarse.cell_size));
  x[7].x() = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(shadow_area(model, x)));
  EXPECT_TRUE(std::isnan(drape_figures(model, x).coefficient));
  // A support as large as the cloth leaves DC undefined.
  EXPECT_TRUE(
      std::isnan(drape_figures(with_sphere(model, 0.6), model.initial_positions).coefficient));
}

TEST(ShapeFigures, BadSizesAndOptionsThrow) {
  const Model model = cloth(5, 5, 1.0, 1.0);
  const std::vector<Vec3> short_state(model.vertex_count() - 1, Vec3::Zero());
  EXPECT_THROW(centre_of_mass_height(model, short_state), std::invalid_argument);
  EXPECT_THROW(contact_areas(model, short_state), std::invalid_argument);
  EXPECT_THROW(shadow_grid(model, short_state), std::invalid_argument);
  EXPECT_THROW(drape_figures(model, short_state), std::invalid_argument);
  const std::vector<Vec3>& x = model.initial_positions;
  EXPECT_THROW(contact_areas(model, x, -0.001), std::invalid_argument);
  EXPECT_THROW(shadow_grid(model, x, {.cell_size = -1.0}), std::invalid_argument);
  EXPECT_THROW(shadow_grid(model, x, {.max_cells = 0}), std::invalid_argument);
}

// --- Phases ------------------------------------------------------------------------------

constexpr double kFps = 90.0;

std::vector<double> frame_times(int n) {
  std::vector<double> t(n);
  for (int i = 0; i < n; ++i) t[i] = i / kFps;
  return t;
}

void expect_partition(const RunPhases& p) {
  EXPECT_EQ(p.fall.begin, 0);
  EXPECT_EQ(p.fall.end, p.impact.begin);
  EXPECT_EQ(p.impact.end, p.settling.begin);
  EXPECT_EQ(p.settling.end, p.rest.begin);
  EXPECT_EQ(p.rest.end, p.finite_frames);
}

// Free fall K = 1/2 m g^2 t^2 up to t_c = 0.5 s (frame 45), then K = P exp(-(t - t_c) / tau).
std::vector<double> fall_then_decay(int n, double tau) {
  const double tc = 0.5, peak = 0.5 * 9.8 * 9.8 * tc * tc;
  std::vector<double> k(n);
  for (int i = 0; i < n; ++i) {
    const double t = i / kFps;
    k[i] = t <= tc ? 0.5 * 9.8 * 9.8 * t * t : peak * std::exp(-(t - tc) / tau);
  }
  return k;
}

TEST(RunPhases, FallThenExponentialDecay) {
  const int n = 271;
  const double tau = 0.1;
  const std::vector<double> t = frame_times(n), k = fall_then_decay(n, tau);
  const RunPhases p = run_phases(t, k);
  expect_partition(p);
  EXPECT_EQ(p.peak_frame, 45);
  EXPECT_EQ(p.fall.end, 45);  // no contact series: the fall ends at the peak
  // K falls monotonically, so the impact ends where K <= 0.1 P: tau ln 10 after t_c
  // (20.7 frames), and rest starts where K <= 1e-3 P: tau ln 1000 after (62.2 frames).
  EXPECT_EQ(p.impact.end, 45 + static_cast<int>(std::ceil(kFps * tau * std::log(10.0))));
  EXPECT_EQ(p.rest.begin, 45 + static_cast<int>(std::ceil(kFps * tau * std::log(1000.0))));
  EXPECT_EQ(p.rest.end, n);
  EXPECT_DOUBLE_EQ(p.rest_time, t[p.rest.begin]);
  EXPECT_EQ(p.first_contact, -1);
}

// Growth to the peak at frame 45, a drop by 0.9 per frame to frame 60 (0.206 P, above the
// impact fraction), a rebound of 0.01 P per frame to frame 70, then decay by 0.8 per
// frame towards `floor` * P.
std::vector<double> drop_rebound_decay(int n, double floor) {
  std::vector<double> k(n);
  const double peak = 100.0;
  for (int i = 0; i < n; ++i) {
    if (i <= 45) {
      k[i] = peak * (i / 45.0) * (i / 45.0);
    } else if (i <= 60) {
      k[i] = peak * std::pow(0.9, i - 45);
    } else if (i <= 70) {
      k[i] = k[60] + (i - 60) * 0.01 * peak;
    } else {
      k[i] = floor * peak + (k[70] - floor * peak) * std::pow(0.8, i - 70);
    }
  }
  return k;
}

TEST(RunPhases, ImpactEndsAtTheBottomOfTheDrop) {
  const int n = 200;
  const std::vector<double> t = frame_times(n), k = drop_rebound_decay(n, 0.0);
  const RunPhases p = run_phases(t, k);
  expect_partition(p);
  EXPECT_EQ(p.fall.end, 45);
  EXPECT_EQ(p.impact.end, 60);  // K rebounds by 0.1 P after frame 60
  // Rest: k70 * 0.8^m <= 1e-3 P.
  const double k70 = k[70] / 100.0;
  EXPECT_EQ(p.rest.begin, 70 + static_cast<int>(std::ceil(std::log(1e-3 / k70) / std::log(0.8))));
  EXPECT_GT(p.settling.size(), 0);
}

TEST(RunPhases, WigglesBelowTheReboundFractionDoNotEndTheImpact) {
  // The fall-then-decay series with a bump of 1 % of P (half the default rebound
  // fraction) at frame 50: the impact still ends at 10 % of the peak; with a rebound
  // fraction of 0.5 % the bump ends it at frame 49, the lowest frame before it.
  const int n = 271;
  const double tau = 0.1;
  const std::vector<double> t = frame_times(n);
  std::vector<double> k = fall_then_decay(n, tau);
  const double peak = k[45];
  k[50] = k[49] + 0.01 * peak;
  const int ten_per_cent = 45 + static_cast<int>(std::ceil(kFps * tau * std::log(10.0)));
  EXPECT_EQ(run_phases(t, k).impact.end, ten_per_cent);
  const RunPhases p = run_phases(t, k, {}, {.rebound_fraction = 0.005});
  expect_partition(p);
  EXPECT_EQ(p.impact.end, 49);
}

TEST(RunPhases, RunNotAtRestAtTheEndHasNoRest) {
  const int n = 200;
  const std::vector<double> t = frame_times(n), k = drop_rebound_decay(n, 0.01);
  const RunPhases p = run_phases(t, k);
  expect_partition(p);
  EXPECT_TRUE(p.rest.empty());
  EXPECT_EQ(p.settling.end, n);
  EXPECT_TRUE(std::isnan(p.rest_time));
  // A last frame above the threshold after a quiet stretch: still not at rest.
  std::vector<double> k2 = drop_rebound_decay(n, 0.0);
  k2.back() = 0.5;
  const RunPhases p2 = run_phases(t, k2);
  EXPECT_TRUE(p2.rest.empty());
  EXPECT_EQ(p2.settling.end, n);
}

TEST(RunPhases, ContactEndsTheFall) {
  const int n = 200;
  const std::vector<double> t = frame_times(n), k = drop_rebound_decay(n, 0.0);
  // Contact from frame 40, before the peak: the fall ends there, the drop is still read
  // after the peak.
  std::vector<double> contact(n, 0.0);
  for (int i = 40; i < n; ++i) contact[i] = 0.01 * (i - 39);
  RunPhases p = run_phases(t, k, contact);
  expect_partition(p);
  EXPECT_EQ(p.first_contact, 40);
  EXPECT_EQ(p.fall.end, 40);
  EXPECT_EQ(p.impact.end, 60);
  // Contact at frame 50, after the peak: the fall runs through the peak to frame 50.
  std::fill(contact.begin(), contact.begin() + 50, 0.0);
  p = run_phases(t, k, contact);
  expect_partition(p);
  EXPECT_EQ(p.fall.end, 50);
  EXPECT_EQ(p.impact.end, 60);
  // A contact series without contact: the fall ends at the peak.
  std::fill(contact.begin(), contact.end(), 0.0);
  p = run_phases(t, k, contact);
  EXPECT_EQ(p.first_contact, -1);
  EXPECT_EQ(p.fall.end, 45);
}

TEST(RunPhases, StillClothIsAtRestThroughout) {
  const std::vector<double> t = frame_times(10), k(10, 0.0);
  const RunPhases p = run_phases(t, k);
  expect_partition(p);
  EXPECT_EQ(p.rest.begin, 0);
  EXPECT_EQ(p.rest.end, 10);
  EXPECT_EQ(p.rest_time, 0.0);
  const RunPhases none = run_phases({}, {});
  expect_partition(none);
  EXPECT_EQ(none.peak_frame, -1);
  EXPECT_TRUE(none.rest.empty());
}

TEST(RunPhases, NonFiniteEnergyCutsTheRunShort) {
  const int n = 200;
  const std::vector<double> t = frame_times(n);
  std::vector<double> k = drop_rebound_decay(n, 0.0);
  for (int i = 150; i < n; ++i) k[i] = std::numeric_limits<double>::quiet_NaN();
  const RunPhases p = run_phases(t, k);
  expect_partition(p);
  EXPECT_EQ(p.finite_frames, 150);
  EXPECT_TRUE(p.rest.empty());
  EXPECT_EQ(p.settling.end, 150);
  EXPECT_EQ(p.impact.end, 60);
}

TEST(RunPhases, BadSeriesThrow) {
  const std::vector<double> t = frame_times(5), k(5, 1.0);
  EXPECT_THROW(run_phases(t, std::vector<double>(4, 1.0)), std::invalid_argument);
  EXPECT_THROW(run_phases(t, k, std::vector<double>(3, 0.0)), std::invalid_argument);
  std::vector<double> backwards = t;
  backwards[3] = backwards[2];
  EXPECT_THROW(run_phases(backwards, k), std::invalid_argument);
  EXPECT_THROW(run_phases(t, k, {}, {.impact_fraction = 0.1, .rest_fraction = 0.2}),
               std::invalid_argument);
  EXPECT_THROW(run_phases(t, k, {}, {.rebound_fraction = -0.1}), std::invalid_argument);
}

}  // namespace
}  // namespace clothcmp
