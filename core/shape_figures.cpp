#include "core/shape_figures.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "core/energy.h"
#include "core/metrics.h"

namespace clothcmp {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require_one_position_per_vertex(const Model& model, std::span<const Vec3> positions,
                                     const char* function) {
  if (positions.size() != static_cast<std::size_t>(model.vertex_count())) {
    throw std::invalid_argument(
        std::string(function) + ": expected " + std::to_string(model.vertex_count()) +
        " positions (one per vertex), got " + std::to_string(positions.size()));
  }
}

double triangle_area(const Vec3& a, const Vec3& b, const Vec3& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

bool gravity_along_y(const Vec3& g) { return g.x() == 0.0 && g.z() == 0.0; }

}  // namespace

Vec3 up_direction(const Model& model) {
  const Vec3& g = model.gravity;
  if (gravity_along_y(g)) return g.y() > 0.0 ? Vec3(-Vec3::UnitY()) : Vec3(Vec3::UnitY());
  return -g.normalized();
}

FloorAxes floor_axes(const Model& model) {
  // Along y the axes are exactly x and z, so floor coordinates are the positions' own
  // numbers, untouched by rounding.
  if (gravity_along_y(model.gravity)) return {};
  const Vec3 up = up_direction(model);
  const Vec3 u = up.unitOrthogonal();
  return {u, up.cross(u)};
}

double centre_of_mass_height(const Model& model, std::span<const Vec3> positions) {
  require_one_position_per_vertex(model, positions, "centre_of_mass_height");
  return centre_of_mass(model, positions).dot(up_direction(model));
}

double cloth_rest_area(const Model& model) {
  const std::vector<Vec3>& x = model.initial_positions;
  double area = 0.0;
  for (const auto& t : model.triangles) area += triangle_area(x[t[0]], x[t[1]], x[t[2]]);
  return area;
}

std::vector<double> vertex_rest_areas(const Model& model) {
  const std::vector<Vec3>& x = model.initial_positions;
  std::vector<double> areas(x.size(), 0.0);
  for (const auto& t : model.triangles) {
    const double third = triangle_area(x[t[0]], x[t[1]], x[t[2]]) / 3.0;
    for (const std::int32_t i : t) areas[i] += third;
  }
  return areas;
}

const char* collider_kind_name(ColliderKind kind) {
  switch (kind) {
    case ColliderKind::sphere:
      return "sphere";
    case ColliderKind::plane:
      return "plane";
  }
  return "unknown";
}

double default_contact_distance(const Model& model) {
  return model.thickness > 0.0 ? model.thickness : 0.005;
}

ContactAreas contact_areas(const Model& model, std::span<const Vec3> positions,
                           double contact_distance) {
  require_one_position_per_vertex(model, positions, "contact_areas");
  if (!(contact_distance >= 0.0)) {
    throw std::invalid_argument("contact_areas: contact distance must be >= 0, got " +
                                std::to_string(contact_distance));
  }
  const std::vector<double> vertex_area = vertex_rest_areas(model);
  ContactAreas result;
  for (const double a : vertex_area) result.cloth_area += a;

  std::vector<std::uint8_t> touching_any(positions.size(), 0);
  // Penetration is minus the signed distance, so "distance <= d" is "penetration >= -d";
  // NaN compares false, so a non-finite vertex touches nothing.
  const auto measure = [&](ColliderKind kind, int index, const auto& collider, auto penetration) {
    ColliderContact contact{kind, index};
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (!(penetration(collider, positions[i]) >= -contact_distance)) continue;
      contact.area += vertex_area[i];
      ++contact.vertices;
      touching_any[i] = 1;
    }
    contact.fraction = result.cloth_area > 0.0 ? contact.area / result.cloth_area : 0.0;
    result.colliders.push_back(contact);
  };
  for (std::size_t s = 0; s < model.spheres.size(); ++s) {
    measure(ColliderKind::sphere, static_cast<int>(s), model.spheres[s], sphere_penetration);
  }
  for (std::size_t p = 0; p < model.planes.size(); ++p) {
    measure(ColliderKind::plane, static_cast<int>(p), model.planes[p], plane_penetration);
  }
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (touching_any[i]) result.any_area += vertex_area[i];
  }
  return result;
}

ContactAreas contact_areas(const Model& model, std::span<const Vec3> positions) {
  return contact_areas(model, positions, default_contact_distance(model));
}

std::int64_t ShadowGrid::covered_count() const {
  return std::count(covered.begin(), covered.end(), std::uint8_t{1});
}

double ShadowGrid::area() const {
  return static_cast<double>(covered_count()) * cell_size * cell_size;
}

namespace {

struct Point2 {
  double u;
  double v;
};

// floor and ceil of cell coordinates, which are small (within a cell of the grid), without
// a libm call: the rasteriser's inner loop.
int floor_to_int(double x) {
  const int t = static_cast<int>(x);
  return t - (x < t);
}
int ceil_to_int(double x) {
  const int t = static_cast<int>(x);
  return t + (x > t);
}

// A triangle's edge with its endpoints in one canonical order (lower v first, then lower
// u), so the two triangles that share it compute bit-identical crossings and no sample
// falls through the seam between them.
struct Edge {
  double u0 = 0.0, v0 = 0.0, v1 = 0.0;
  double slope = 0.0;  // du / dv, 0 for a horizontal edge
  double u_min = 0.0, u_max = 0.0;
};

Edge canonical_edge(Point2 p, Point2 q) {
  if (q.v < p.v || (q.v == p.v && q.u < p.u)) std::swap(p, q);
  return {p.u,
          p.v,
          q.v,
          p.v == q.v ? 0.0 : (q.u - p.u) / (q.v - p.v),
          std::min(p.u, q.u),
          std::max(p.u, q.u)};
}

// Widens [low, high] by where the edge meets the row at height `row` (cell units), if it does.
void add_edge_crossing(const Edge& e, double row, double& low, double& high) {
  if (row < e.v0 || row > e.v1) return;
  if (e.v0 == e.v1) {  // horizontal edge on the row: both ends
    low = std::min(low, e.u_min);
    high = std::max(high, e.u_max);
    return;
  }
  const double u = std::clamp(e.u0 + (row - e.v0) * e.slope, e.u_min, e.u_max);
  low = std::min(low, u);
  high = std::max(high, u);
}

// Marks the cells whose centre (i + 0.5, j + 0.5) lies in the closed triangle, row by
// row: a triangle meets a row in one interval (it is convex).
void cover_triangle(const Point2& a, const Point2& b, const Point2& c, ShadowGrid& grid) {
  const double v_low = std::min({a.v, b.v, c.v}), v_high = std::max({a.v, b.v, c.v});
  const int first_row = std::max(0, ceil_to_int(v_low - 0.5));
  const int last_row = std::min(grid.cells_v - 1, floor_to_int(v_high - 0.5));
  if (first_row > last_row) return;
  const Edge edges[3] = {canonical_edge(a, b), canonical_edge(b, c), canonical_edge(c, a)};
  for (int j = first_row; j <= last_row; ++j) {
    const double row = j + 0.5;
    double low = std::numeric_limits<double>::infinity();
    double high = -low;
    for (const Edge& e : edges) add_edge_crossing(e, row, low, high);
    if (!(low <= high)) continue;
    const int first = std::max(0, ceil_to_int(low - 0.5));
    const int last = std::min(grid.cells_u - 1, floor_to_int(high - 0.5));
    std::uint8_t* cells = grid.covered.data() + static_cast<std::size_t>(j) * grid.cells_u;
    for (int i = first; i <= last; ++i) cells[i] = 1;
  }
}

// Cells per side covering [0, extent]: floor(extent / h) + 1, as a double so that a huge
// extent cannot overflow an integer.
double cells_along(double extent, double cell) { return std::floor(extent / cell) + 1.0; }

ShadowGrid shadow_grid_with(const Model& model, std::span<const Vec3> positions,
                            const ShadowOptions& options, double rest_area) {
  require_one_position_per_vertex(model, positions, "shadow_grid");
  if (!(options.cell_size >= 0.0) || !std::isfinite(options.cell_size)) {
    throw std::invalid_argument("shadow_grid: cell size must be finite and >= 0 (0 = default)");
  }
  if (options.max_cells < 1 || options.max_cells > std::numeric_limits<std::int32_t>::max()) {
    throw std::invalid_argument("shadow_grid: max_cells must be in [1, 2^31 - 1], got " +
                                std::to_string(options.max_cells));
  }
  ShadowGrid grid;
  if (model.triangles.empty()) {
    grid.cell_size = options.cell_size;
    return grid;
  }
  double cell = options.cell_size;
  if (cell == 0.0) {
    cell = 0.25 * std::sqrt(2.0 * rest_area / static_cast<double>(model.triangles.size()));
  }
  if (!(cell > 0.0)) cell = 1.0;  // a rest mesh of zero area: any cell gives area 0

  const FloorAxes axes = floor_axes(model);
  std::vector<Point2> points(positions.size());
  double min_u = std::numeric_limits<double>::infinity(), max_u = -min_u;
  double min_v = min_u, max_v = max_u;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Point2 p{axes.u.dot(positions[i]), axes.v.dot(positions[i])};
    if (!std::isfinite(p.u) || !std::isfinite(p.v)) {
      grid.cell_size = kNaN;
      return grid;
    }
    points[i] = p;
    min_u = std::min(min_u, p.u);
    max_u = std::max(max_u, p.u);
    min_v = std::min(min_v, p.v);
    max_v = std::max(max_v, p.v);
  }
  const double extent_u = max_u - min_u, extent_v = max_v - min_v;
  if (!std::isfinite(extent_u) || !std::isfinite(extent_v)) {
    grid.cell_size = kNaN;
    return grid;
  }

  // Grow the cell until the grid fits max_cells: first so that each side alone fits
  // (keeps the counts finite), then by the remaining ratio.
  const double max_cells = static_cast<double>(options.max_cells);
  cell = std::max({cell, extent_u / max_cells, extent_v / max_cells});
  double count = cells_along(extent_u, cell) * cells_along(extent_v, cell);
  while (count > max_cells) {
    cell *= std::max(1.001, std::sqrt(count / max_cells));
    count = cells_along(extent_u, cell) * cells_along(extent_v, cell);
  }
  grid.cell_size = cell;
  grid.min_u = min_u;
  grid.min_v = min_v;
  grid.cells_u = static_cast<int>(cells_along(extent_u, cell));
  grid.cells_v = static_cast<int>(cells_along(extent_v, cell));
  grid.covered.assign(static_cast<std::size_t>(grid.cells_u) * grid.cells_v, 0);

  // In cell units, each vertex converted once so that shared edges stay identical.
  for (Point2& p : points) p = {(p.u - min_u) / cell, (p.v - min_v) / cell};
  for (const auto& t : model.triangles) {
    const Point2 &a = points[t[0]], &b = points[t[1]], &c = points[t[2]];
    // Seen edge-on (zero projected area) a triangle casts no shadow.
    const double twice_area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
    if (twice_area == 0.0) continue;
    cover_triangle(a, b, c, grid);
  }
  return grid;
}

}  // namespace

ShadowGrid shadow_grid(const Model& model, std::span<const Vec3> positions,
                       const ShadowOptions& options) {
  return shadow_grid_with(model, positions, options, cloth_rest_area(model));
}

double shadow_area(const Model& model, std::span<const Vec3> positions,
                   const ShadowOptions& options) {
  return shadow_grid(model, positions, options).area();
}

DrapeFigures drape_figures(const Model& model, std::span<const Vec3> positions,
                           const ShadowOptions& options) {
  DrapeFigures figures;
  figures.cloth_area = cloth_rest_area(model);
  const ShadowGrid grid = shadow_grid_with(model, positions, options, figures.cloth_area);
  figures.shadow_area = grid.area();
  figures.cell_size = grid.cell_size;
  if (!model.spheres.empty()) {
    const double r = model.spheres.front().radius;
    figures.support_area = std::numbers::pi * r * r;
  }
  const double free_area = figures.cloth_area - figures.support_area;
  figures.coefficient =
      free_area > 0.0 ? (figures.shadow_area - figures.support_area) / free_area : kNaN;
  return figures;
}

RunPhases run_phases(std::span<const double> times, std::span<const double> kinetic,
                     std::span<const double> contact_area, const PhaseOptions& options) {
  if (times.size() != kinetic.size()) {
    throw std::invalid_argument("run_phases: " + std::to_string(times.size()) + " times but " +
                                std::to_string(kinetic.size()) + " kinetic energies");
  }
  if (!contact_area.empty() && contact_area.size() != kinetic.size()) {
    throw std::invalid_argument("run_phases: " + std::to_string(contact_area.size()) +
                                " contact areas for " + std::to_string(kinetic.size()) + " frames");
  }
  if (kinetic.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::invalid_argument("run_phases: too many frames");
  }
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]) || (i > 0 && !(times[i] > times[i - 1]))) {
      throw std::invalid_argument("run_phases: times must be finite and increasing (frame " +
                                  std::to_string(i) + ")");
    }
  }
  if (!(options.rest_fraction > 0.0 && options.rest_fraction < options.impact_fraction &&
        options.impact_fraction <= 1.0 && options.rebound_fraction >= 0.0)) {
    throw std::invalid_argument(
        "run_phases: expected 0 < rest_fraction < impact_fraction <= 1 and rebound_fraction >= 0");
  }

  RunPhases phases;
  phases.rest_time = kNaN;
  const int frames = static_cast<int>(kinetic.size());
  int n = 0;
  while (n < frames && std::isfinite(kinetic[n])) ++n;
  phases.finite_frames = n;
  if (n == 0) return phases;

  const auto k = [&](int i) { return kinetic[i]; };
  int p = 0;
  for (int i = 1; i < n; ++i) {
    if (k(i) > k(p)) p = i;
  }
  phases.peak_frame = p;
  phases.peak_kinetic = k(p);
  const double peak = k(p);

  // Rest: the longest tail of frames at or below the threshold, only if the series is
  // whole (a run cut short by a non-finite value did not come to rest).
  int rest_begin = n;
  if (n == frames) {
    while (rest_begin > 0 && k(rest_begin - 1) <= options.rest_fraction * peak) --rest_begin;
  }

  for (int i = 0; i < n && !contact_area.empty(); ++i) {
    if (contact_area[i] > 0.0) {
      phases.first_contact = i;
      break;
    }
  }
  const int fall_end = std::min(phases.first_contact >= 0 ? phases.first_contact : p, rest_begin);

  // The drop is read after both the contact and the peak: contact can come first (the
  // cloth keeps gaining speed until enough of it is held) or last (a plateau at terminal
  // speed whose largest value is a frame early).
  int impact_end = n;
  int lowest = std::max(fall_end, p) + 1;
  for (int i = lowest; i < n; ++i) {
    if (k(i) <= options.impact_fraction * peak) {
      impact_end = i;
      break;
    }
    if (k(i) > k(lowest) + options.rebound_fraction * peak) {
      impact_end = lowest;
      break;
    }
    if (k(i) < k(lowest)) lowest = i;
  }
  impact_end = std::clamp(impact_end, fall_end, rest_begin);

  phases.fall = {0, fall_end};
  phases.impact = {fall_end, impact_end};
  phases.settling = {impact_end, rest_begin};
  phases.rest = {rest_begin, n};
  if (rest_begin < n) phases.rest_time = times[rest_begin];
  return phases;
}

}  // namespace clothcmp
