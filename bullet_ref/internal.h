#pragma once
// Private to bullet_ref: the pieces both Bullet paths share. Includes Bullet.
#include <BulletSoftBody/btSoftBody.h>
#include <btBulletDynamicsCommon.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "bullet_ref/bullet_ref.h"

namespace bullet_ref::internal {

using clothcmp::Model;

inline btVector3 to_bt(const Vec3& v) {
  return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}
inline Vec3 from_bt(const btVector3& v) {
  return Vec3(double(v.x()), double(v.y()), double(v.z()));
}

// The scene's static colliders (spheres and plane boxes) as Bullet rigid bodies of mass 0.
class Colliders {
 public:
  explicit Colliders(const BulletParameters& parameters);
  void add_to(btDynamicsWorld& world);
  void remove_from(btDynamicsWorld& world);

 private:
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
};

// Builds the cloth by hand from the Model: node i = vertex i at its initial position with
// the mapped mass, link j = the j-th enabled spring with the Model's rest length,
// faces = the Model's triangles. Runtime constants are computed here, so Bullet's first
// step does not reset the rest lengths from positions (m_bUpdateRtCst).
// Gravity and the sparse SDF of a soft-body world, as both paths set them. Soft bodies
// read gravity from the world info, not from the world.
void configure_world_info(btSoftBodyWorldInfo& info, const BulletParameters& parameters);

std::unique_ptr<btSoftBody> build_body(btSoftBodyWorldInfo& info, const Model& model,
                                       const BulletParameters& parameters);

Topology read_topology(const btSoftBody& body);

// What both solvers share: the step loop, the double-precision position copy and the
// failure check. A path implements advance() (one Bullet step) and body().
class BodySolver : public clothcmp::Solver {
 public:
  BodySolver(const Model& model, BulletParameters parameters);

  std::string name() const override { return path_name(parameters_.path); }
  nlohmann::json settings() const override;
  double dt() const override { return parameters_.dt; }
  void step() override;
  double time() const override { return double(steps_) * parameters_.dt; }
  std::span<const Vec3> positions() const override { return positions_; }
  void velocities(std::span<Vec3> out) const override;
  const clothcmp::Failure& failure() const override { return failure_; }
  // The deformable path in explicit mode is symplectic Euler on the same springs: it warns
  // when its step is above their explicit bound, as mycloth's explicit integrators do.
  std::vector<std::string> warnings() const override;

  virtual const btSoftBody& body() const = 0;

 protected:
  virtual void advance() = 0;
  // Copies node positions after a step and flags the first non-finite coordinate.
  void refresh();

  const Model& model_;
  BulletParameters parameters_;

 private:
  std::vector<Vec3> positions_;  // m, per vertex
  clothcmp::Failure failure_;
  std::int64_t steps_ = 0;
};

std::unique_ptr<BodySolver> make_classic(const Model& model, BulletParameters parameters);
std::unique_ptr<BodySolver> make_deformable(const Model& model, BulletParameters parameters);

}  // namespace bullet_ref::internal
