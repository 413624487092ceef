// bullet-deformable: btDeformableMultiBodyDynamicsWorld with a btDeformableMassSpringForce
// (N/m) and a btDeformableGravityForce; node contacts through the sparse SDF.
#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableGravityForce.h>
#include <BulletSoftBody/btDeformableMassSpringForce.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>

#include "bullet_ref/internal.h"

namespace bullet_ref::internal {

namespace {

// The constraint solver must know the deformable solver before the world is built.
btDeformableMultiBodyConstraintSolver* linked(btDeformableMultiBodyConstraintSolver& solver,
                                              btDeformableBodySolver& deformable) {
  solver.setDeformableSolver(&deformable);
  return &solver;
}

class DeformableSolver final : public BodySolver {
 public:
  DeformableSolver(const Model& model, BulletParameters parameters)
      : BodySolver(model, std::move(parameters)),
        dispatcher_(&configuration_),
        world_(&dispatcher_, &broadphase_, linked(constraint_solver_, deformable_solver_),
               &configuration_, &deformable_solver_),
        colliders_(parameters_),
        spring_force_(btScalar(parameters_.spring_k), btScalar(parameters_.spring_damping), true,
                      parameters_.bending_k),
        gravity_force_(to_bt(parameters_.gravity)) {
    world_.setGravity(to_bt(parameters_.gravity));
    btSoftBodyWorldInfo& info = world_.getWorldInfo();
    configure_world_info(info, parameters_);  // its gravity is not read here; kept consistent
    world_.setImplicit(parameters_.implicit);
    world_.setUseProjection(parameters_.use_projection);
    world_.getSolverInfo().m_numIterations = parameters_.contact_iterations;

    body_ = build_body(info, model_, parameters_);
    btSoftBody::Config& cfg = body_->m_cfg;
    cfg.drag = btScalar(parameters_.drag);
    cfg.collisions = btSoftBody::fCollision::SDF_RD | btSoftBody::fCollision::SDF_RDN;
    if (parameters_.face_contacts) cfg.collisions |= btSoftBody::fCollision::SDF_RDF;

    colliders_.add_to(world_);
    world_.addSoftBody(body_.get());
    world_.addForce(body_.get(), &spring_force_);
    world_.addForce(body_.get(), &gravity_force_);
  }

  ~DeformableSolver() override {
    world_.removeSoftBodyForce(body_.get());
    world_.removeSoftBody(body_.get());
    colliders_.remove_from(world_);
  }

  const btSoftBody& body() const override { return *body_; }

 private:
  void advance() override { world_.stepSimulation(btScalar(parameters_.dt), 0); }

  btSoftBodyRigidBodyCollisionConfiguration configuration_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btDeformableBodySolver deformable_solver_;
  btDeformableMultiBodyConstraintSolver constraint_solver_;
  btDeformableMultiBodyDynamicsWorld world_;
  Colliders colliders_;
  btDeformableMassSpringForce spring_force_;
  btDeformableGravityForce gravity_force_;
  std::unique_ptr<btSoftBody> body_;
};

}  // namespace

std::unique_ptr<BodySolver> make_deformable(const Model& model, BulletParameters parameters) {
  return std::make_unique<DeformableSolver>(model, std::move(parameters));
}

}  // namespace bullet_ref::internal
