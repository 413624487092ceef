#include "core/stability.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/text.h"

namespace clothcmp {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A sphere centre counts as over a triangle when its projection lies inside the triangle
// widened by this fraction of its barycentric range, so a centre over a shared edge is
// over both neighbours and no crossing slips between them.
constexpr double kInsideSlack = 0.05;
// A sphere pokes through the cloth when a triangle passes closer to its centre than this
// fraction of the radius while all three corners are outside: vertex-only contact cannot
// see it. A draped triangle of a grid finer than the sphere stays near the radius.
constexpr double kPokeDepth = 0.5;

double smallest_rest_length(const Model& model) {
  double structural = kInfinity;
  double any = kInfinity;
  for (const Spring& s : model.springs) {
    if (!(s.rest_length > 0.0)) continue;
    any = std::min(any, s.rest_length);
    if (s.kind == SpringKind::structural) structural = std::min(structural, s.rest_length);
  }
  if (std::isfinite(structural)) return structural;
  return std::isfinite(any) ? any : 0.02;
}

double distance_to_box(const Vec3& x, const Vec3& lo, const Vec3& hi) {
  const Vec3 below = (lo - x).cwiseMax(0.0);
  const Vec3 above = (x - hi).cwiseMax(0.0);
  return (below + above).norm();
}

std::string vertex_text(int vertex) { return "vertex " + std::to_string(vertex); }

}  // namespace

StabilityBounds stability_bounds(const Model& model, const StabilityDef& def,
                                 const Energies& initial) {
  StabilityBounds b;
  Vec3 lo = Vec3::Constant(kInfinity);
  Vec3 hi = Vec3::Constant(-kInfinity);
  for (const Vec3& x : model.initial_positions) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  for (const SphereDef& s : model.spheres) {
    lo = lo.cwiseMin(s.origin - Vec3::Constant(s.radius));
    hi = hi.cwiseMax(s.origin + Vec3::Constant(s.radius));
  }
  if (model.initial_positions.empty()) lo = hi = Vec3::Zero();
  b.box_lo = lo;
  b.box_hi = hi;
  b.scene_size = std::max((hi - lo).norm(), 1e-3);

  double cloth_mass = 0.0;
  for (double m : model.mass) cloth_mass += m;
  b.gravity = model.gravity.norm();
  b.energy_scale =
      std::abs(initial.kinetic) + std::abs(initial.elastic) + cloth_mass * b.gravity * b.scene_size;
  if (!(b.energy_scale > 0.0)) b.energy_scale = 1e-9;
  b.energy_tolerance = def.energy_growth * b.energy_scale;
  b.max_strain = def.max_strain;
  b.overstretch_strain = def.overstretch_strain;
  b.max_penetration = def.max_penetration.value_or(smallest_rest_length(model));
  b.escape_margin = def.escape_margin * b.scene_size;
  for (const Vec3& v : model.initial_velocities) {
    b.initial_speed = std::max(b.initial_speed, v.norm());
  }
  b.stop_on_tunnelling = def.stop_on_tunnelling;
  return b;
}

double escape_distance(const StabilityBounds& bounds, double time) {
  return bounds.escape_margin + bounds.initial_speed * time + 0.5 * bounds.gravity * time * time;
}

void StateRing::push(std::int64_t step, double time, std::span<const Vec3> positions,
                     std::span<const Vec3> velocities) {
  if (capacity_ == 0) return;
  // Once full, the oldest state's buffers are reused: no allocation per check in the run.
  StoredFrame recycled;
  if (states_.size() == capacity_) {
    recycled = std::move(states_.front());
    states_.pop_front();
  }
  StoredFrame& s = states_.emplace_back(std::move(recycled));
  s.frame = step;
  s.time = time;
  s.positions.assign(positions.begin(), positions.end());
  s.velocities.assign(velocities.begin(), velocities.end());
}

StabilityMonitor::StabilityMonitor(const Model& model, const StabilityDef& def)
    : model_(model), def_(def) {}

void StabilityMonitor::start(std::span<const Vec3> positions, std::span<const Vec3> velocities) {
  const Energies initial = energies(model_, positions, velocities);
  initial_energy_ = initial.total();
  bounds_ = stability_bounds(model_, def_, initial);
  sides_.assign(model_.spheres.size(), std::vector<TriangleSide>(model_.triangles.size()));
  plane_distance_.assign(model_.planes.size(), std::vector<double>(positions.size(), 0.0));
  beyond_.assign(model_.planes.size(), std::vector<std::uint8_t>(positions.size(), 0));
  check_tunnelling(0.0, 0, positions);
  tunnelling_ = {};  // the initial state is where the scene put the cloth, not an event
}

void StabilityMonitor::note_tunnelling(TunnelEvent event, double time, std::int64_t step,
                                       std::string collider) {
  event.time = time;
  event.step = step;
  event.collider = std::move(collider);
  ++tunnelling_.events;
  const bool seen = std::any_of(tunnelling_.first.begin(), tunnelling_.first.end(),
                                [&](const TunnelEvent& e) { return e.collider == event.collider; });
  if (!seen) tunnelling_.first.push_back(std::move(event));
}

void StabilityMonitor::check_tunnelling(double time, std::int64_t step, std::span<const Vec3> x) {
  const bool first_check = step == 0;
  for (std::size_t s = 0; s < model_.spheres.size(); ++s) {
    const SphereDef& sphere = model_.spheres[s];
    const Vec3& centre = sphere.origin;
    TunnelEvent event;
    for (std::size_t t = 0; t < model_.triangles.size(); ++t) {
      const auto& tri = model_.triangles[t];
      const Vec3& a = x[tri[0]];
      const Vec3 e1 = x[tri[1]] - a;
      const Vec3 e2 = x[tri[2]] - a;
      const Vec3 n = e1.cross(e2);
      const double area2 = n.norm();
      TriangleSide now;
      if (area2 > 0.0 && std::isfinite(area2)) {
        now.normal = n / area2;
        now.distance = (centre - a).dot(now.normal);
        const Vec3 p = centre - now.distance * now.normal - a;
        const double d00 = e1.dot(e1), d01 = e1.dot(e2), d11 = e2.dot(e2);
        const double d20 = p.dot(e1), d21 = p.dot(e2);
        const double denominator = d00 * d11 - d01 * d01;
        const double v = (d11 * d20 - d01 * d21) / denominator;
        const double w = (d00 * d21 - d01 * d20) / denominator;
        now.over = std::min({1.0 - v - w, v, w}) >= -kInsideSlack;
      }
      TriangleSide& before = sides_[s][t];
      if (!first_check && event.triangle < 0 && now.over) {
        // The surface moved across the centre: it went through the sphere.
        const bool crossed = before.over && before.distance * now.distance < 0.0 &&
                             before.normal.dot(now.normal) > 0.5;
        // The sphere sticks through a triangle whose corners are all outside.
        const double r = sphere.radius;
        const bool corners_outside = (x[tri[0]] - centre).norm() > r &&
                                     (x[tri[1]] - centre).norm() > r &&
                                     (x[tri[2]] - centre).norm() > r;
        const bool poked = std::abs(now.distance) < kPokeDepth * r && corners_outside;
        if (crossed || poked) {
          event.triangle = static_cast<int>(t);
          event.vertex = tri[0];
          event.how = crossed ? "the cloth surface (triangle " + std::to_string(t) +
                                    ") moved across the sphere's centre"
                              : "the sphere sticks through triangle " + std::to_string(t) + " (" +
                                    format_text("%.3g", std::abs(now.distance)) +
                                    " m from its centre) with all three corners outside";
        }
      }
      before = now;
    }
    if (event.triangle >= 0) note_tunnelling(event, time, step, "sphere " + std::to_string(s));
  }
  for (std::size_t p = 0; p < model_.planes.size(); ++p) {
    const PlaneDef& plane = model_.planes[p];
    TunnelEvent event;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double distance = (x[i] - plane.point).dot(plane.normal);
      double& before = plane_distance_[p][i];
      std::uint8_t& beyond = beyond_[p][i];
      if (!first_check && !beyond && before >= 0.0 && distance < -bounds_.max_penetration) {
        beyond = 1;
        if (event.vertex < 0) {
          event.vertex = static_cast<int>(i);
          event.how = vertex_text(static_cast<int>(i)) + " crossed the plane between checks (" +
                      format_text("%.3g", -distance) + " m behind it)";
        }
      } else if (beyond && distance >= 0.0) {
        beyond = 0;  // back in front
      }
      before = distance;
    }
    if (event.vertex >= 0) note_tunnelling(event, time, step, "plane " + std::to_string(p));
  }
}

namespace {

Failure rule_broken(double time, std::int64_t step, const char* rule, int vertex, double value,
                    double bound, std::string reason) {
  return {true, time, vertex, std::move(reason), rule, step, value, bound};
}

}  // namespace

void StabilityMonitor::check_energy(double time, std::int64_t step, std::span<const Vec3> v,
                                    const Energies& e, std::vector<Failure>& broken) const {
  const double growth = e.total() - initial_energy_;
  if (growth > bounds_.energy_tolerance) {
    // The energy is the whole cloth's; the vertex named is the one with the most kinetic
    // energy, where a lead-up is worth looking.
    int fastest = -1;
    double most = -1.0;
    for (std::size_t i = 0; i < v.size() && i < model_.mass.size(); ++i) {
      const double kinetic = model_.mass[i] * v[i].squaredNorm();
      if (kinetic > most) {
        most = kinetic;
        fastest = static_cast<int>(i);
      }
    }
    const std::string at =
        fastest >= 0 ? format_text("; fastest: vertex %d at %.4g m/s", fastest, v[fastest].norm())
                     : std::string();
    broken.push_back(rule_broken(
        time, step, "energy", fastest, growth, bounds_.energy_tolerance,
        format_text("total energy %.4g J is %.4g J above the initial %.4g J; allowed %.4g J "
                    "(energy_growth x scale %.4g J)%s",
                    e.total(), growth, initial_energy_, bounds_.energy_tolerance,
                    bounds_.energy_scale, at.c_str())));
  }
}

void StabilityMonitor::check_strain(double time, std::int64_t step, std::span<const Vec3> x,
                                    std::vector<Failure>& broken) {
  double strain = -kInfinity;
  int strain_vertex = -1;
  for (const Spring& s : model_.springs) {
    if (!(model_.stiffness(s) > 0.0)) continue;
    const double stretch = (x[s.a] - x[s.b]).norm() / s.rest_length - 1.0;
    if (stretch > strain) {
      strain = stretch;
      strain_vertex = s.a;
    }
  }
  if (strain > peak_strain_) {
    peak_strain_ = strain;
    peak_strain_time_ = time;
  }
  if (strain > bounds_.max_strain) {
    broken.push_back(rule_broken(
        time, step, "strain", strain_vertex, strain, bounds_.max_strain,
        format_text("a spring at %s is stretched by %.4g (%.4g x its rest length); bound %.4g",
                    vertex_text(strain_vertex).c_str(), strain, strain + 1.0, bounds_.max_strain)));
  }
}

void StabilityMonitor::check_escape(double time, std::int64_t step, std::span<const Vec3> x,
                                    std::vector<Failure>& broken) const {
  const double reach = escape_distance(bounds_, time);
  double farthest = 0.0;
  int far_vertex = -1;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double d = distance_to_box(x[i], bounds_.box_lo, bounds_.box_hi);
    if (d > farthest) {
      farthest = d;
      far_vertex = static_cast<int>(i);
    }
  }
  if (farthest > reach) {
    broken.push_back(rule_broken(
        time, step, "escape", far_vertex, farthest, reach,
        format_text("%s is %.4g m from the scene's box; a ballistic vertex reaches at most "
                    "%.4g m by t = %.4g s",
                    vertex_text(far_vertex).c_str(), farthest, reach, time)));
  }
}

void StabilityMonitor::check_penetration(double time, std::int64_t step, std::span<const Vec3> x,
                                         std::vector<Failure>& broken) {
  double deepest = 0.0;
  int deep_vertex = -1;
  std::string deep_collider;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (model_.pinned[i]) continue;
    for (std::size_t s = 0; s < model_.spheres.size(); ++s) {
      const double depth = sphere_penetration(model_.spheres[s], x[i]);
      if (depth > deepest) {
        deepest = depth;
        deep_vertex = static_cast<int>(i);
        deep_collider = "sphere " + std::to_string(s);
      }
    }
    for (std::size_t p = 0; p < model_.planes.size(); ++p) {
      if (beyond_[p][i]) continue;  // went through: tunnelling, not penetration
      const double depth = plane_penetration(model_.planes[p], x[i]);
      if (depth > deepest) {
        deepest = depth;
        deep_vertex = static_cast<int>(i);
        deep_collider = "plane " + std::to_string(p);
      }
    }
  }
  peak_penetration_ = std::max(peak_penetration_, deepest);
  if (deepest > bounds_.max_penetration) {
    broken.push_back(rule_broken(
        time, step, "penetration", deep_vertex, deepest, bounds_.max_penetration,
        format_text("%s is %.4g m inside %s; bound %.4g m", vertex_text(deep_vertex).c_str(),
                    deepest, deep_collider.c_str(), bounds_.max_penetration)));
  }
}

Failure StabilityMonitor::check(double time, std::int64_t step, std::span<const Vec3> x,
                                std::span<const Vec3> v, const Energies* given) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    const bool finite = x[i].allFinite() && (v.size() != x.size() || v[i].allFinite());
    if (!finite) {
      const int vertex = static_cast<int>(i);
      // Every other figure would be NaN.
      return rule_broken(time, step, "non_finite", vertex, 0.0, 0.0,
                         "non-finite " + std::string(x[i].allFinite() ? "velocity" : "position") +
                             " at " + vertex_text(vertex));
    }
  }

  std::vector<Failure> broken;
  check_energy(time, step, v, given != nullptr ? *given : energies(model_, x, v), broken);
  check_strain(time, step, x, broken);
  check_escape(time, step, x, broken);
  check_tunnelling(time, step, x);
  check_penetration(time, step, x, broken);
  if (bounds_.stop_on_tunnelling && tunnelling_.events > 0 && broken.empty()) {
    const TunnelEvent& first = tunnelling_.first.front();
    broken.push_back(rule_broken(time, step, "tunnelling", first.vertex, 0.0, 0.0,
                                 first.collider + ": " + first.how));
  }
  if (broken.empty()) return {};
  Failure first = broken.front();
  if (broken.size() > 1) {
    first.reason += "; also broken:";
    for (std::size_t k = 1; k < broken.size(); ++k) first.reason += " " + broken[k].rule;
  }
  return first;
}

}  // namespace clothcmp
