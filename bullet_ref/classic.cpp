// bullet-classic: btSoftBody in a btSoftRigidDynamicsWorld. Links are PBD distance
// constraints (kLST), contacts go through the sparse SDF of each convex collider.
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>

#include "bullet_ref/internal.h"

namespace bullet_ref::internal {

namespace {

class ClassicSolver final : public BodySolver {
 public:
  ClassicSolver(const Model& model, BulletParameters parameters)
      : BodySolver(model, std::move(parameters)),
        dispatcher_(&configuration_),
        world_(&dispatcher_, &broadphase_, &constraint_solver_, &configuration_),
        colliders_(parameters_) {
    world_.setGravity(to_bt(parameters_.gravity));  // rigid bodies (none move here)
    btSoftBodyWorldInfo& info = world_.getWorldInfo();
    configure_world_info(info, parameters_);  // what soft bodies read

    body_ = build_body(info, model_, parameters_);
    btSoftBody::Config& cfg = body_->m_cfg;
    cfg.piterations = parameters_.piterations;
    cfg.kDP = btScalar(parameters_.kDP);
    cfg.collisions = btSoftBody::fCollision::SDF_RS;

    colliders_.add_to(world_);
    world_.addSoftBody(body_.get());
  }

  ~ClassicSolver() override {
    world_.removeSoftBody(body_.get());
    colliders_.remove_from(world_);
  }

  const btSoftBody& body() const override { return *body_; }

 private:
  void advance() override { world_.stepSimulation(btScalar(parameters_.dt), 0); }

  btSoftBodyRigidBodyCollisionConfiguration configuration_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btSequentialImpulseConstraintSolver constraint_solver_;
  btSoftRigidDynamicsWorld world_;
  Colliders colliders_;
  std::unique_ptr<btSoftBody> body_;
};

}  // namespace

std::unique_ptr<BodySolver> make_classic(const Model& model, BulletParameters parameters) {
  return std::make_unique<ClassicSolver>(model, std::move(parameters));
}

}  // namespace bullet_ref::internal
