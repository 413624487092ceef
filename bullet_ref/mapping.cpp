// The one place where scene quantities become Bullet parameters. docs/bullet-mapping.md
// explains each line and gives the measured error of the approximate ones.
#include <algorithm>
#include <cmath>
#include <string>

#include "bullet_ref/bullet_ref.h"
#include "core/timing.h"

namespace bullet_ref {

using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::SceneError;
using clothcmp::SpringKind;

const char* path_name(Path path) {
  return path == Path::classic ? "bullet-classic" : "bullet-deformable";
}

namespace {

std::string where(const SceneDef& scene) {
  return (scene.source.empty() ? std::string("<scene>") : scene.source) + ": /bullet";
}

// Bullet's step: the section's dt, else frame interval / substeps, else the scene's dt.
// It must divide the frame interval, as every solver's step must.
double bullet_dt(const Model& model, const SceneDef& scene, int& steps_per_frame) {
  double dt = scene.step_dt();
  if (scene.bullet.dt) {
    dt = *scene.bullet.dt;
  } else if (scene.bullet.substeps_per_frame) {
    dt = model.frame_interval / *scene.bullet.substeps_per_frame;
  }
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw SceneError(where(scene) + "/dt: expected a positive time step, got " +
                     std::to_string(dt));
  }
  steps_per_frame = clothcmp::steps_in_interval(model.frame_interval, dt);
  if (steps_per_frame == 0) {
    throw SceneError(where(scene) + "/dt: expected a step dividing the frame interval " +
                     std::to_string(model.frame_interval) + " s, got " + std::to_string(dt));
  }
  return model.frame_interval / steps_per_frame;
}

// A per-step velocity scale that removes what CS184's percent damping removes per unit
// time: (1 - d/100) per scene step becomes (1 - d/100)^(h / dt_scene) per Bullet step.
double per_step_damping(double damping_percent, double h, double scene_dt) {
  return 1.0 - std::pow(1.0 - damping_percent / 100.0, h / scene_dt);
}

int material_for(std::vector<LinkMaterial>& materials, SpringKind kind, double w, double ks,
                 double factor, double h, int n) {
  for (std::size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].kind == kind && materials[i].inverse_mass_sum == w) {
      return static_cast<int>(i);
    }
  }
  materials.push_back({kind, w, ks, factor * ks, klst_formula(factor * ks, w, h, n)});
  return static_cast<int>(materials.size()) - 1;
}

}  // namespace

// kLST that gives one PBD link of combined inverse mass w the static stiffness ks
// (N/m) with step h and n passes. One link, one free end: each pass removes the
// fraction kLST of the remaining stretch, so after n passes s = 1 - (1 - kLST)^n is
// removed; at rest the stretch e satisfies e = (1 - s)(e + g h^2), i.e. the link pulls
// like a spring of ks = s / ((1 - s) w h^2). Inverted:
// kLST = 1 - (1 + ks w h^2)^(-1/n). Exact for a single hanging link; a full mesh is
// only approximately this stiff (Gauss-Seidel passes interact), hence the fit.
double klst_formula(double ks, double w, double h, int n) {
  if (w <= 0.0) return 1.0;  // both ends pinned: the link never moves anything
  return 1.0 - std::pow(1.0 + ks * w * h * h, -1.0 / n);
}

namespace {

void map_colliders(const Model& model, const SceneDef& scene, BulletParameters& p) {
  const clothcmp::BulletDef& def = scene.bullet;
  // Collisions. The margin keeps nodes that far from every shape, so each collider is
  // shrunk by it and the cloth rests where mycloth's does. Friction: Bullet's mu is
  // kDF times the body's friction; kDF = 1 and the body gets the scene's friction.
  p.margin = def.margin;
  p.sdf_voxel = def.sdf_voxel;
  p.kDF = 1.0;
  p.kKHR = def.contact_hardness;
  p.kCHR = def.contact_hardness;
  for (std::size_t i = 0; i < model.spheres.size(); ++i) {
    const clothcmp::SphereDef& s = model.spheres[i];
    if (!(s.radius > def.margin)) {
      throw SceneError(where(scene) + "/margin: expected less than sphere " + std::to_string(i) +
                       "'s radius " + std::to_string(s.radius) + ", got " +
                       std::to_string(def.margin));
    }
    p.spheres.push_back({s.origin, s.radius - def.margin, s.friction});
  }
  // A plane becomes a box far wider than the cloth and thick enough that a node never
  // crosses it in a step; its top face is the plane moved down by the margin. (Bullet
  // meets a btStaticPlaneShape as two huge triangles of its concave-shape path; the
  // cloth bounces and rests about 0.1 m above it.)
  const double lateral = 10.0 * std::max({1.0, scene.cloth.width, scene.cloth.height});
  const double half_thickness = 0.5;
  for (const clothcmp::PlaneDef& plane : model.planes) {
    BoxCollider box;
    box.rotation = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitY(), plane.normal);
    box.half_extents = Vec3(lateral, half_thickness, lateral);
    box.centre = plane.point - plane.normal * (def.margin + half_thickness);
    box.friction = plane.friction;
    p.boxes.push_back(box);
  }
}

void map_links(const Model& model, const clothcmp::BulletDef& def, BulletParameters& p) {
  // Links: only enabled kinds, in the Model's spring order; bending ones are flagged.
  // kLST: the single-link formula at factor * ks, the factor fitted so that a pinned
  // mesh sags as mycloth's springs do (klst_fit.h), looked up at the structural ks (the
  // cloth's ks); every kind (bending too) takes the same factor, as in the calibration.
  const int n = def.position_iterations;
  p.piterations = n;
  p.klst_calibration = def.klst_calibration;
  if (def.klst_calibration == clothcmp::KlstCalibration::fit) {
    const KlstFit fit = klst_fit(model.kind_stiffness[static_cast<int>(SpringKind::structural)], n);
    p.klst_factor = fit.factor;
    p.klst_clamped = fit.clamped;
    p.klst_note = fit.note;
  } else {
    p.klst_factor = 1.0;
    p.klst_note = "single-link formula kLST = 1 - (1 + ks w h^2)^(-1/n), no correction";
  }
  for (std::size_t s = 0; s < model.springs.size(); ++s) {
    const clothcmp::Spring& spring = model.springs[s];
    const int k = static_cast<int>(spring.kind);
    if (!model.kind_enabled[k]) continue;
    const double w = model.inverse_mass[spring.a] + model.inverse_mass[spring.b];
    p.link_spring.push_back(static_cast<int>(s));
    p.link_material.push_back(
        material_for(p.materials, spring.kind, w, model.kind_stiffness[k], p.klst_factor, p.dt, n));
  }
}

void map_stiffness(Path path, const Model& model, const SceneDef& scene, BulletParameters& p) {
  const clothcmp::BulletDef& def = scene.bullet;
  // Deformable stiffness: exact, N/m. One elastic k for structural and shearing links
  // (Bullet has one), the bending k for flagged links.
  const int st = static_cast<int>(SpringKind::structural);
  const int sh = static_cast<int>(SpringKind::shearing);
  const int be = static_cast<int>(SpringKind::bending);
  if (model.kind_enabled[st] && model.kind_enabled[sh] &&
      model.kind_stiffness[st] != model.kind_stiffness[sh] && path == Path::deformable) {
    throw SceneError(where(scene) +
                     ": bullet-deformable has one stiffness for structural and shearing "
                     "springs; they differ in this scene");
  }
  p.spring_k = model.kind_enabled[st] ? model.kind_stiffness[st] : model.kind_stiffness[sh];
  p.bending_k = model.kind_stiffness[be];
  // Implicit mode goes with velocity projection, as in Bullet's own deformable demos;
  // neither setting drapes the CS184 scenes (see the doc), explicit is the default.
  p.implicit = def.deformable_mode == clothcmp::DeformableMode::implicit;
  p.use_projection = p.implicit;
  p.face_contacts = false;
  p.contact_iterations = 10;  // btContactSolverInfo's default, kept
}

}  // namespace

BulletParameters map_parameters(Path path, const Model& model, const SceneDef& scene) {
  const clothcmp::BulletDef& def = scene.bullet;
  BulletParameters p;
  p.path = path;

  // Time step: fixed, dividing the frame interval; Bullet is stepped with
  // stepSimulation(dt, 0) so one call is exactly one internal step.
  p.dt = bullet_dt(model, scene, p.steps_per_frame);

  // Gravity: exact. Classic reads worldInfo.m_gravity (not the world's), deformable
  // only a btDeformableGravityForce; the solvers set every place.
  p.gravity = model.gravity;

  // Masses: exact, the Model's point masses; pins become mass 0 (Bullet's pinned node).
  p.node_mass.resize(model.vertex_count());
  for (int i = 0; i < model.vertex_count(); ++i) {
    p.node_mass[i] = model.pinned[i] ? 0.0 : model.mass[i];
  }

  map_colliders(model, scene, p);
  map_links(model, def, p);

  // Damping. Classic: v = (x - x_prev)/h * (1 - kDP) after the position passes, with
  // gravity added undamped at the next step: that is CS184's Verlet damping exactly
  // when h is the scene's dt. Deformable: m_cfg.drag scales every node velocity by
  // (1 - drag) per step (after the explicit forces); CS184 has no spring damping, so
  // the mass-spring force's damping is 0.
  p.kDP = per_step_damping(scene.cloth.damping, p.dt, scene.step_dt());
  p.drag = p.kDP;
  p.spring_damping = 0.0;

  map_stiffness(path, model, scene, p);
  return p;
}

nlohmann::json to_json(const BulletParameters& p) {
  nlohmann::json j;
  j["path"] = path_name(p.path);
  j["dt"] = p.dt;
  j["steps_per_frame"] = p.steps_per_frame;
  j["gravity"] = {p.gravity.x(), p.gravity.y(), p.gravity.z()};
  j["links"] = p.link_spring.size();
  j["margin"] = p.margin;
  j["sdf_voxel"] = p.sdf_voxel;
  j["kDF"] = p.kDF;
  j["kKHR"] = p.kKHR;
  j["kCHR"] = p.kCHR;
  j["sleeping"] = false;
  nlohmann::json spheres = nlohmann::json::array();
  for (const SphereCollider& s : p.spheres) {
    spheres.push_back({{"shape", "btSphereShape"},
                       {"centre", {s.centre.x(), s.centre.y(), s.centre.z()}},
                       {"radius", s.radius},
                       {"friction", s.friction}});
  }
  j["spheres"] = spheres;
  nlohmann::json boxes = nlohmann::json::array();
  for (const BoxCollider& b : p.boxes) {
    boxes.push_back(
        {{"shape", "btBoxShape"},
         {"centre", {b.centre.x(), b.centre.y(), b.centre.z()}},
         {"rotation_wxyz", {b.rotation.w(), b.rotation.x(), b.rotation.y(), b.rotation.z()}},
         {"half_extents", {b.half_extents.x(), b.half_extents.y(), b.half_extents.z()}},
         {"friction", b.friction}});
  }
  j["boxes"] = boxes;
  if (p.path == Path::classic) {
    j["piterations"] = p.piterations;
    j["kDP"] = p.kDP;
    nlohmann::json materials = nlohmann::json::array();
    for (const LinkMaterial& m : p.materials) {
      materials.push_back({{"kind", clothcmp::spring_kind_name(m.kind)},
                           {"inverse_mass_sum", m.inverse_mass_sum},
                           {"ks", m.ks},
                           {"ks_effective", m.ks_effective},
                           {"kLST", m.klst}});
    }
    j["materials"] = materials;
    j["klst_calibration"] = {
        {"mode", p.klst_calibration == clothcmp::KlstCalibration::fit ? "fit" : "formula"},
        {"factor", p.klst_factor},
        {"clamped", p.klst_clamped},
        {"source", p.klst_note}};
  } else {
    j["force"] = "btDeformableMassSpringForce";
    j["spring_k"] = p.spring_k;
    j["bending_k"] = p.bending_k;
    j["spring_damping"] = p.spring_damping;
    j["drag"] = p.drag;
    j["implicit"] = p.implicit;
    j["use_projection"] = p.use_projection;
    j["contacts"] = p.face_contacts ? "SDF_RD|SDF_RDN|SDF_RDF" : "SDF_RD|SDF_RDN";
    j["contact_iterations"] = p.contact_iterations;
  }
  return j;
}

}  // namespace bullet_ref
