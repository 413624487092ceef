#pragma once
// bullet_ref: the same scene in Bullet 3.24, built from our Model so that vertex i is
// vertex i in every run. This header is Bullet-free; only bullet_ref/*.cpp include
// Bullet's headers. The whole parameter mapping is map_parameters() (mapping.cpp);
// docs/bullet-mapping.md explains it.
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "core/solver.h"
#include "core/vec.h"

namespace bullet_ref {

using clothcmp::Vec3;

enum class Path {
  classic,     // btSoftBody in btSoftRigidDynamicsWorld (position-based links)
  deformable,  // btDeformableMultiBodyDynamicsWorld + btDeformableMassSpringForce (N/m)
};
const char* path_name(Path path);  // "bullet-classic" / "bullet-deformable"

// True for the bullet-float64 build (the default), false for the float build.
bool uses_double_precision();
// The Bullet version the library was built with, as Bullet writes it (324 = 3.24).
int bullet_version();

// One classic-path link material: every enabled spring of one kind whose two ends have
// the same combined inverse mass shares it, because kLST depends on that mass.
struct LinkMaterial {
  clothcmp::SpringKind kind = clothcmp::SpringKind::structural;
  double inverse_mass_sum = 0.0;  // 1/kg, w = w_a + w_b
  double ks = 0.0;                // N/m the links stand for
  double ks_effective = 0.0;      // N/m put into the formula: klst_factor * ks
  double klst = 1.0;              // Bullet's unitless linear stiffness
};

// The single-link formula: the kLST that makes one PBD link of combined inverse mass w
// (1/kg), step h (s) and n passes hold its load like a spring of ks (N/m).
double klst_formula(double ks, double w, double h, int n);

// The calibrated correction (bullet_ref/klst_fit.h, made by clothcmp_calibrate_klst): a
// classic mesh whose links get klst_formula(factor * ks, ...) sags as mycloth's springs of
// ks do. Interpolated in log ks and n; outside the table it is clamped to the edge.
struct KlstFit {
  double factor = 1.0;
  bool clamped = false;  // ks or n outside the table
  std::string note;      // what was clamped, "" when inside
};
KlstFit klst_fit(double ks, int n);

struct SphereCollider {
  Vec3 centre = Vec3::Zero();  // m
  double radius = 0.0;         // m, the scene's radius minus the margin
  double friction = 0.0;       // btCollisionObject friction (times kDF = effective mu)
};

// A scene plane as a static box whose top face (local +y) lies `margin` below the plane.
struct BoxCollider {
  Vec3 centre = Vec3::Zero();                                    // m
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // local +y -> plane normal
  Vec3 half_extents = Vec3::Zero();                              // m
  double friction = 0.0;
};

// Every Bullet setting one run uses, derived from the Model and the scene's `bullet`
// section. Bullet-free so tests and settings() can read it.
struct BulletParameters {
  Path path = Path::classic;
  double dt = 0.0;          // s, Bullet's step (divides the frame interval)
  int steps_per_frame = 0;  // Bullet steps per output frame
  Vec3 gravity = Vec3::Zero();

  // Body, in the Model's vertex and spring order.
  std::vector<double> node_mass;   // kg, 0 = pinned (Bullet's convention)
  std::vector<int> link_spring;    // per Bullet link: index of the Model spring it is
  std::vector<int> link_material;  // per Bullet link: index into `materials` (classic)
  std::vector<LinkMaterial> materials;

  // Collisions (both paths).
  double margin = 0.0;     // m, soft body collision margin
  double sdf_voxel = 0.0;  // m, sparse SDF voxel size
  double kDF = 1.0;        // dynamic friction factor
  double kKHR = 1.0;       // contact hardness against static bodies
  double kCHR = 1.0;       // contact hardness against dynamic bodies
  std::vector<SphereCollider> spheres;
  std::vector<BoxCollider> boxes;

  // Classic path.
  int piterations = 0;  // position solver passes per step
  double kDP = 0.0;     // velocity damping per step
  clothcmp::KlstCalibration klst_calibration = clothcmp::KlstCalibration::fit;
  double klst_factor = 1.0;  // ks_effective / ks of every material (1 for "formula")
  bool klst_clamped = false;
  std::string klst_note;  // where the factor came from

  // Deformable path.
  double spring_k = 0.0;        // N/m, structural and shearing links
  double bending_k = 0.0;       // N/m, links flagged m_bbending
  double spring_damping = 0.0;  // N s/m along each link
  double drag = 0.0;            // m_cfg.drag: velocity scale 1 - drag per step
  bool implicit = false;        // setImplicit
  bool use_projection = false;  // setUseProjection
  bool face_contacts = false;   // SDF_RDF in addition to node contacts
  int contact_iterations = 0;   // btContactSolverInfo::m_numIterations
};

// The mapping from our scene to Bullet. Throws clothcmp::SceneError when the `bullet`
// section cannot be honoured (dt not dividing the frame interval, margin >= radius...).
BulletParameters map_parameters(Path path, const clothcmp::Model& model,
                                const clothcmp::SceneDef& scene);
nlohmann::json to_json(const BulletParameters& parameters);

// Throws clothcmp::SceneError when the scene's `bullet` section cannot be honoured.
std::unique_ptr<clothcmp::Solver> make_solver(Path path, const clothcmp::Model& model,
                                              const clothcmp::SceneDef& scene);

// The same from parameters already mapped (the kLST calibration varies them).
std::unique_ptr<clothcmp::Solver> make_solver(const clothcmp::Model& model,
                                              BulletParameters parameters);

// What the Bullet body actually holds, read back from btSoftBody (for tests).
struct Topology {
  struct Link {
    int a = -1;                // node index
    int b = -1;                // node index
    double rest_length = 0.0;  // m, Bullet's m_rl
    bool bending = false;      // m_bbending
    double klst = 0.0;         // its material's kLST
  };
  std::vector<double> node_mass;  // kg, from m_im (0 = pinned)
  std::vector<Vec3> node_position;
  std::vector<Link> links;
  std::vector<std::array<int, 3>> faces;
};

// Builds the solver, runs `steps` steps, and reads its body back.
Topology inspect(Path path, const clothcmp::Model& model, const clothcmp::SceneDef& scene,
                 int steps = 0);

}  // namespace bullet_ref
