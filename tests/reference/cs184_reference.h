#pragma once
// A plain, deliberately slow implementation of CS184 ClothSim's cloth, written straight
// from the CS184 ClothSim write-up as docs/mycloth.md describes it (self-collision off), to
// hold mycloth against.
// It shares nothing with core/model.cpp or mycloth/: its own structs, its own mesh
// building, one loop per stage in the order the note gives. Clarity over speed.
//
// Where the note is silent, it follows the choices mycloth documents:
// - plane: a collision when (d_now < 0) != (d_prev < 0); target = x - (d_now - side *
//   SURFACE_OFFSET) n, side = +1 when d_prev >= 0, else -1;
// - pinned points are skipped by collisions;
// - per point, every sphere is tested, then every plane;
// - the vertical cloth's z jitter (CS184 uses rand()) is copied from the Model's initial
//   positions, since it only has to be some fixed offset.
// Header-only: every test program is its own executable.
#include <cmath>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "core/vec.h"

namespace cs184_reference {

using clothcmp::Vec3;

struct PointMass {
  Vec3 position;
  Vec3 last_position;
  Vec3 forces;
  bool pinned = false;
};

enum class SpringType { structural, shearing, bending };

struct Spring {
  int a;  // index of pm_a
  int b;  // index of pm_b
  double rest_length;
  SpringType type;
};

struct Sphere {
  Vec3 origin;
  double radius;
  double friction;
};

struct Plane {
  Vec3 point;
  Vec3 normal;  // unit
  double friction;
};

class Cloth {
 public:
  // `model` is read only for the vertical cloth's z jitter (see the header comment).
  Cloth(const clothcmp::SceneDef& scene, const clothcmp::Model& model) {
    const clothcmp::ClothDef& c = scene.cloth;
    width_ = c.width;
    height_ = c.height;
    nw_ = c.num_width_points;
    nh_ = c.num_height_points;
    ks_ = c.ks;
    bending_ks_ = scene.mycloth.bending_scale * c.ks;
    damping_ = c.damping;
    enable_structural_ = c.enable_structural;
    enable_shearing_ = c.enable_shearing;
    enable_bending_ = c.enable_bending;
    deformation_cap_ = scene.mycloth.deformation_cap;
    cap_ratio_ = scene.mycloth.deformation_cap_ratio;
    gravity_ = scene.simulation.gravity;
    // CS184's dt = 1 / frames_per_sec / simulation_steps. A scene's given dt is only a
    // way of choosing the steps per frame (the loader checks that it divides the frame).
    dt_ = 1.0 / scene.simulation.frames_per_second / scene.simulation.steps_per_frame;
    mass_ = width_ * height_ * c.density / (nw_ * nh_);
    for (const auto& s : scene.spheres) spheres_.push_back({s.origin, s.radius, s.friction});
    for (const auto& p : scene.planes) {
      planes_.push_back({p.point, p.normal.normalized(), p.friction});
    }
    build_grid(scene, model);
    build_springs();
  }

  const std::vector<PointMass>& point_masses() const { return point_masses_; }
  const std::vector<Spring>& springs() const { return springs_; }
  double mass() const { return mass_; }
  double dt() const { return dt_; }

  // One step: forces, Verlet, colliders, deformation cap (the note's steps 1, 2, 4, 5).
  void simulate_step() {
    compute_forces();
    verlet();
    for (PointMass& pm : point_masses_) {
      if (pm.pinned) continue;
      for (const Sphere& s : spheres_) collide_sphere(s, pm);
      for (const Plane& p : planes_) collide_plane(p, pm);
    }
    if (deformation_cap_) limit_deformation();
  }

 private:
  int index(int x, int y) const { return y * nw_ + x; }

  // Horizontal: (u, 1, v); vertical: (u, v, z); u = x/(nw-1)*width, v = y/(nh-1)*height.
  void build_grid(const clothcmp::SceneDef& scene, const clothcmp::Model& model) {
    const bool vertical = scene.cloth.orientation == clothcmp::Orientation::vertical;
    point_masses_.resize(nw_ * nh_);
    for (int y = 0; y < nh_; ++y) {
      for (int x = 0; x < nw_; ++x) {
        const double u = nw_ > 1 ? static_cast<double>(x) / (nw_ - 1) * width_ : 0.0;
        const double v = nh_ > 1 ? static_cast<double>(y) / (nh_ - 1) * height_ : 0.0;
        PointMass& pm = point_masses_[index(x, y)];
        pm.position =
            vertical ? Vec3(u, v, model.initial_positions[index(x, y)].z()) : Vec3(u, 1.0, v);
        pm.last_position = pm.position;
        pm.forces = Vec3::Zero();
      }
    }
    for (const auto& pin : scene.cloth.pinned) point_masses_[index(pin[0], pin[1])].pinned = true;
  }

  void add_spring(int a, int b, SpringType type) {
    const double rest = (point_masses_[a].position - point_masses_[b].position).norm();
    springs_.push_back({a, b, rest, type});
  }

  // Vertex by vertex: structural left and above, shearing upper-left and upper-right,
  // bending two left and two above.
  void build_springs() {
    for (int y = 0; y < nh_; ++y) {
      for (int x = 0; x < nw_; ++x) {
        const int i = index(x, y);
        if (x - 1 >= 0) add_spring(i, index(x - 1, y), SpringType::structural);
        if (y - 1 >= 0) add_spring(i, index(x, y - 1), SpringType::structural);
        if (x - 1 >= 0 && y - 1 >= 0) add_spring(i, index(x - 1, y - 1), SpringType::shearing);
        if (x + 1 < nw_ && y - 1 >= 0) add_spring(i, index(x + 1, y - 1), SpringType::shearing);
        if (x - 2 >= 0) add_spring(i, index(x - 2, y), SpringType::bending);
        if (y - 2 >= 0) add_spring(i, index(x, y - 2), SpringType::bending);
      }
    }
  }

  bool enabled(SpringType type) const {
    switch (type) {
      case SpringType::structural:
        return enable_structural_;
      case SpringType::shearing:
        return enable_shearing_;
      case SpringType::bending:
        return enable_bending_;
    }
    return false;
  }

  // Gravity on every point, then Hooke's law per enabled spring, in spring order.
  void compute_forces() {
    for (PointMass& pm : point_masses_) pm.forces = mass_ * gravity_;
    for (const Spring& s : springs_) {
      if (!enabled(s.type)) continue;
      const double k = s.type == SpringType::bending ? bending_ks_ : ks_;
      PointMass& a = point_masses_[s.a];
      PointMass& b = point_masses_[s.b];
      const Vec3 d = a.position - b.position;
      const Vec3 f = k * (d.norm() - s.rest_length) * d.normalized();
      a.forces -= f;
      b.forces += f;
    }
  }

  // x_new = x + (1 - d/100)(x - x_prev) + a dt^2; pinned points do not move.
  void verlet() {
    for (PointMass& pm : point_masses_) {
      if (pm.pinned) continue;
      const Vec3 x = pm.position;
      const Vec3 a = pm.forces / mass_;
      pm.position = x + (1.0 - damping_ / 100.0) * (x - pm.last_position) + a * dt_ * dt_;
      pm.last_position = x;
    }
  }

  static void collide_sphere(const Sphere& s, PointMass& pm) {
    const Vec3 offset = pm.position - s.origin;
    if (offset.norm() >= s.radius) return;
    const Vec3 tangent = s.origin + s.radius * offset.normalized();
    pm.position = pm.last_position + (1.0 - s.friction) * (tangent - pm.last_position);
  }

  static void collide_plane(const Plane& p, PointMass& pm) {
    constexpr double kSurfaceOffset = 0.0001;
    const double d_now = (pm.position - p.point).dot(p.normal);
    const double d_prev = (pm.last_position - p.point).dot(p.normal);
    if ((d_now < 0.0) == (d_prev < 0.0)) return;
    const double side = d_prev >= 0.0 ? 1.0 : -1.0;
    const Vec3 target = pm.position - (d_now - side * kSurfaceOffset) * p.normal;
    pm.position = pm.last_position + (1.0 - p.friction) * (target - pm.last_position);
  }

  // Provot: a spring longer than ratio x rest is shortened to ratio x rest, in spring
  // order, every kind whether or not its force is enabled.
  void limit_deformation() {
    for (const Spring& s : springs_) {
      PointMass& a = point_masses_[s.a];
      PointMass& b = point_masses_[s.b];
      const Vec3 d = a.position - b.position;
      const double length = d.norm();
      const double max_length = cap_ratio_ * s.rest_length;
      if (length <= max_length) continue;
      if (a.pinned && b.pinned) continue;
      const Vec3 excess = (length - max_length) * d.normalized();
      if (a.pinned) {
        b.position += excess;
      } else if (b.pinned) {
        a.position -= excess;
      } else {
        a.position -= 0.5 * excess;
        b.position += 0.5 * excess;
      }
    }
  }

  double width_ = 1.0, height_ = 1.0;
  int nw_ = 0, nh_ = 0;
  double ks_ = 0.0, bending_ks_ = 0.0, damping_ = 0.0;
  bool enable_structural_ = true, enable_shearing_ = true, enable_bending_ = true;
  bool deformation_cap_ = true;
  double cap_ratio_ = 1.1;
  Vec3 gravity_ = Vec3::Zero();
  double dt_ = 0.0;
  double mass_ = 0.0;
  std::vector<Sphere> spheres_;
  std::vector<Plane> planes_;
  std::vector<PointMass> point_masses_;
  std::vector<Spring> springs_;
};

}  // namespace cs184_reference
