#pragma once
// bullet_ref: the same scene in Bullet 3.24, built from our Model so that vertex i is
// vertex i in every run. This header is Bullet-free; only bullet_ref/*.cpp include
// Bullet's headers.
#include <memory>

#include "core/model.h"
#include "core/scene.h"
#include "core/solver.h"

namespace bullet_ref {

enum class Path {
  classic,     // btSoftBody in btSoftRigidDynamicsWorld (position-based links)
  deformable,  // btDeformableMultiBodyDynamicsWorld + btDeformableMassSpringForce (N/m)
};

// Throws clothcmp::SceneError when the scene's `bullet` section cannot be honoured.
std::unique_ptr<clothcmp::Solver> make_solver(Path path, const clothcmp::Model& model,
                                              const clothcmp::SceneDef& scene);

}  // namespace bullet_ref
