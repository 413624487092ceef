// The cloth body and the static colliders, built from our Model and the mapping.
#include <cmath>

#include "bullet_ref/internal.h"
#include "core/step_bound.h"
#include "core/text.h"

namespace bullet_ref::internal {

Colliders::Colliders(const BulletParameters& p) {
  const auto add = [&](std::unique_ptr<btCollisionShape> shape, const btTransform& where,
                       double friction) {
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape.get());
    info.m_startWorldTransform = where;
    info.m_friction = btScalar(friction);
    auto body = std::make_unique<btRigidBody>(info);
    body->setActivationState(DISABLE_DEACTIVATION);
    shapes_.push_back(std::move(shape));
    bodies_.push_back(std::move(body));
  };
  for (const SphereCollider& s : p.spheres) {
    btTransform where;
    where.setIdentity();
    where.setOrigin(to_bt(s.centre));
    add(std::make_unique<btSphereShape>(btScalar(s.radius)), where, s.friction);
  }
  for (const BoxCollider& b : p.boxes) {
    const btQuaternion q(btScalar(b.rotation.x()), btScalar(b.rotation.y()),
                         btScalar(b.rotation.z()), btScalar(b.rotation.w()));
    add(std::make_unique<btBoxShape>(to_bt(b.half_extents)), btTransform(q, to_bt(b.centre)),
        b.friction);
  }
}

void Colliders::add_to(btDynamicsWorld& world) {
  for (auto& body : bodies_) world.addRigidBody(body.get());
}

void Colliders::remove_from(btDynamicsWorld& world) {
  for (auto& body : bodies_) world.removeRigidBody(body.get());
}

std::unique_ptr<btSoftBody> build_body(btSoftBodyWorldInfo& info, const Model& model,
                                       const BulletParameters& p) {
  const int n = model.vertex_count();
  std::vector<btVector3> x(n);
  std::vector<btScalar> m(n);
  for (int i = 0; i < n; ++i) {
    x[i] = to_bt(model.initial_positions[i]);
    m[i] = btScalar(p.node_mass[i]);
  }
  auto body = std::make_unique<btSoftBody>(&info, n, x.data(), m.data());

  std::vector<btSoftBody::Material*> materials;
  for (const LinkMaterial& lm : p.materials) {
    btSoftBody::Material* mat = body->appendMaterial();
    mat->m_kLST = btScalar(lm.klst);
    mat->m_kAST = 1;
    mat->m_kVST = 1;
    mat->m_flags = btSoftBody::fMaterial::Default;
    materials.push_back(mat);
  }
  for (std::size_t j = 0; j < p.link_spring.size(); ++j) {
    const clothcmp::Spring& s = model.springs[p.link_spring[j]];
    body->appendLink(s.a, s.b, materials[p.link_material[j]], false);
    body->m_links[int(j)].m_bbending = s.kind == clothcmp::SpringKind::bending ? 1 : 0;
  }
  for (const auto& t : model.triangles) body->appendFace(t[0], t[1], t[2]);

  // appendLink/appendFace ask Bullet to recompute rest lengths from the current
  // positions at its next step; do that work now and then put the Model's rest lengths
  // in (m_rl and its square m_c1, which the PBD projection actually uses).
  body->updateConstants();
  for (std::size_t j = 0; j < p.link_spring.size(); ++j) {
    btSoftBody::Link& l = body->m_links[int(j)];
    l.m_rl = btScalar(model.springs[p.link_spring[j]].rest_length);
    l.m_c1 = l.m_rl * l.m_rl;
  }
  body->m_bUpdateRtCst = false;
  if (p.path == Path::deformable && p.face_contacts) {
    // What the deformable solver's first step does with the flag set; only face
    // contacts need the face tree. (It also rebuilds the node tree bottom-up along
    // links, which never ends on a body whose link graph is not connected.)
    body->initializeFaceTree();
  }

  body->getCollisionShape()->setMargin(btScalar(p.margin));
  body->m_cfg.kDF = btScalar(p.kDF);
  body->m_cfg.kKHR = btScalar(p.kKHR);
  body->m_cfg.kCHR = btScalar(p.kCHR);
  body->setActivationState(DISABLE_DEACTIVATION);
  if (model.initial_velocities.size() == static_cast<std::size_t>(n)) {  // else at rest
    for (int i = 0; i < n; ++i) body->m_nodes[i].m_v = to_bt(model.initial_velocities[i]);
  }
  return body;
}

Topology read_topology(const btSoftBody& body) {
  Topology t;
  const btSoftBody::Node* first = &body.m_nodes[0];
  for (int i = 0; i < body.m_nodes.size(); ++i) {
    const btSoftBody::Node& node = body.m_nodes[i];
    t.node_mass.push_back(node.m_im > 0 ? 1.0 / double(node.m_im) : 0.0);
    t.node_position.push_back(from_bt(node.m_x));
  }
  for (int j = 0; j < body.m_links.size(); ++j) {
    const btSoftBody::Link& l = body.m_links[j];
    t.links.push_back({int(l.m_n[0] - first), int(l.m_n[1] - first), double(l.m_rl),
                       l.m_bbending != 0, double(l.m_material->m_kLST)});
  }
  for (int f = 0; f < body.m_faces.size(); ++f) {
    const btSoftBody::Face& face = body.m_faces[f];
    t.faces.push_back(
        {int(face.m_n[0] - first), int(face.m_n[1] - first), int(face.m_n[2] - first)});
  }
  return t;
}

BodySolver::BodySolver(const Model& model, BulletParameters parameters)
    : model_(model), parameters_(std::move(parameters)), positions_(model.initial_positions) {}

nlohmann::json BodySolver::settings() const {
  nlohmann::json j = to_json(parameters_);
  j["solver"] = name();
  j["precision"] = uses_double_precision() ? "double" : "float";
  return j;
}

void configure_world_info(btSoftBodyWorldInfo& info, const BulletParameters& parameters) {
  info.m_gravity = to_bt(parameters.gravity);
  info.m_sparsesdf.setDefaultVoxelsz(btScalar(parameters.sdf_voxel));
  info.m_sparsesdf.Reset();
}

void BodySolver::step() {
  if (failure_.failed) return;
  advance();
  ++steps_;
  refresh();
}

void BodySolver::refresh() {
  const btSoftBody& b = body();
  for (int i = 0; i < b.m_nodes.size(); ++i) {
    const btSoftBody::Node& node = b.m_nodes[i];
    positions_[i] = from_bt(node.m_x);
    if (!failure_.failed && !(positions_[i].allFinite() && from_bt(node.m_v).allFinite())) {
      failure_ = clothcmp::Failure::at(time(), i, "non-finite node position or velocity in Bullet",
                                       "non_finite");
    }
  }
}

std::vector<std::string> BodySolver::warnings() const {
  if (parameters_.path != Path::deformable || parameters_.implicit) return {};
  const double bound = clothcmp::explicit_step_bound(model_);
  if (!(parameters_.dt > bound)) return {};
  return {
      clothcmp::step_above_bound_warning("explicit symplectic Euler", parameters_.dt, bound,
                                         "use more substeps or bullet.deformable_mode implicit")};
}

void BodySolver::velocities(std::span<Vec3> out) const {
  const btSoftBody& b = body();
  for (int i = 0; i < b.m_nodes.size(); ++i) out[i] = from_bt(b.m_nodes[i].m_v);
}

}  // namespace bullet_ref::internal
