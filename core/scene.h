#pragma once
// A scene as the user wrote it, validated: the one definition that mycloth,
// bullet_ref, the tests and the benchmarks all build from. CS184 ClothSim scene
// files load unchanged; our own sections are optional and default to CS184's
// constants (see README, "Scene format").
#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/figure_table.h"
#include "core/run_spec.h"
#include "core/text.h"
#include "core/vec.h"

namespace clothcmp {

enum class Orientation { horizontal = 0, vertical = 1 };

struct ClothDef {
  double width = 1.0;   // m
  double height = 1.0;  // m
  int num_width_points = 50;
  int num_height_points = 50;
  double thickness = 0.0095;  // m; self-collision (2*thickness apart) and the contact figures
  Orientation orientation = Orientation::horizontal;
  double density = 150.0;  // kg/m^2 as CS184 uses it: point mass = w*h*density/(nw*nh)
  double ks = 5000.0;      // N/m
  double damping = 0.2;    // per cent of the Verlet velocity term removed per step
  bool enable_structural = true;
  bool enable_shearing = true;
  bool enable_bending = true;
  std::vector<std::array<int, 2>> pinned;  // grid coordinates [x, y]
  Vec3 initial_velocity = Vec3::Zero();    // m/s of every free vertex at t = 0 (a throw)
  // m: where the pins hold their vertices, from their grid places (the springs keep the
  // grid's rest lengths, so a cloth can hang stretched or slack between its pins).
  Vec3 pin_offset = Vec3::Zero();
};

struct SphereDef {
  Vec3 origin = Vec3::Zero();  // m
  double radius = 0.0;         // m, > 0
  double friction = 0.0;       // [0, 1]
};

struct PlaneDef {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitY();  // unit length after loading (the loader normalises)
  double friction = 0.0;        // [0, 1]
};

struct SimulationDef {
  double frames_per_second = 90.0;
  int steps_per_frame = 30;      // derived from dt when dt is given
  std::optional<double> dt;      // s; must divide 1/frames_per_second
  double duration = 3.0;         // s of simulated time
  Vec3 gravity{0.0, -9.8, 0.0};  // m/s^2
  // A cloth that starts inside a collider is refused unless this is set (core/initial_contact.h).
  bool allow_initial_penetration = false;
};

// mycloth's integrators (mycloth/README in docs/integrators.md).
enum class Integrator { verlet, symplectic_euler, implicit_euler, xpbd };
const char* integrator_name(Integrator integrator);

// How a dissipative law is defined. per_step: CS184's, a fraction removed at every step, so
// refining the step changes the physics; per_second: a rate in 1/s, the same at every step.
enum class StepLaw { per_step, per_second };
const char* step_law_name(StepLaw law);

struct MyClothDef {
  Integrator integrator = Integrator::verlet;
  StepLaw damping_model = StepLaw::per_step;   // how cloth.damping is meant
  StepLaw friction_model = StepLaw::per_step;  // how collider friction is meant
  bool deformation_cap = true;
  double deformation_cap_ratio = 1.1;  // a spring may stretch to ratio * rest length
  double bending_scale = 0.2;          // bending ks = bending_scale * ks
  double structural_scale = 1.0;       // structural ks = structural_scale * ks
  double shearing_scale = 1.0;         // shearing ks = shearing_scale * ks
  bool self_collision = true;          // CS184 runs it on every scene
};

enum class DeformableMode { explicit_, implicit };
// How the classic path turns ks into kLST: the calibrated fit (bullet_ref/klst_fit.h) or
// the single-link formula alone (docs/bullet-mapping.md, "ks to kLST (classic)").
enum class KlstCalibration { fit, formula };

// Bullet's own settings. Read by bullet_ref only; parsed and validated here
// so that a bad section is rejected at load like any other bad input.
struct BulletDef {
  // The loader fills both when either is given; neither given: the scene's dt.
  std::optional<double> dt;  // s
  std::optional<int> substeps_per_frame;
  int position_iterations = 4;    // classic piterations
  double margin = 0.005;          // m, collision margin (compensated on colliders)
  double sdf_voxel = 0.01;        // m, sparse SDF voxel size (both paths)
  double contact_hardness = 1.0;  // kKHR / kCHR in [0, 1]
  DeformableMode deformable_mode = DeformableMode::explicit_;
  KlstCalibration klst_calibration = KlstCalibration::fit;
};

// How strictly `clothcmp regress` holds a figure to its baseline (docs/regress.md).
//   exact:    bit for bit (the final state's hash; same build only);
//   tight:    within tight_relative of the figure's scale over the short horizon, and in
//             its measured band over the whole run;
//   measured: in a tube around the baseline, as wide as the spread measured across builds;
//   report_only: shown, never failing.
enum class ToleranceClass { exact, tight, measured, report_only };
const char* tolerance_class_name(ToleranceClass tolerance);  // "exact", ..., "report-only"

// The figures a baseline keeps per run and per pair of runs (rows of the one table,
// core/figure_table.h), and the checks of a whole run and of the picture.
inline constexpr FigureId kRegressRunFigures[] = {
    FigureId::com_x,   FigureId::com_y,           FigureId::com_z,
    FigureId::kinetic, FigureId::elastic,         FigureId::gravitational,
    FigureId::total,   FigureId::max_penetration, FigureId::max_strain};
inline constexpr FigureId kRegressPairFigures[] = {FigureId::rms, FigureId::max, FigureId::chamfer,
                                                   FigureId::centre_offset};
inline constexpr std::string_view kWholeRunFigures[] = {"final_state", "status", "picture"};

// Settings of `clothcmp regress` (the scene's compare.regress section).
struct RegressDef {
  int every_frames = 0;          // figures kept every k-th frame (and the last); 0 = at most 100
  int state_every_frames = 0;    // states kept for pictures every k-th frame; 0 = about 10
  double short_horizon = 0.0;    // s, where the tight class applies; 0 = half the run
  double tight_relative = 1e-9;  // the tight class's tolerance, times the figure's scale
  double time_tolerance_frames = 1.0;  // the measured tube's width in time, in frames
  int picture_channel_tolerance = 8;   // 0-255 per channel
  double picture_max_outside = 1e-3;   // fraction of pixels allowed outside it
  int picture_width = 320;             // px per panel of the stored picture
  int picture_height = 240;
  // Figure name ("elastic") or "LABEL/figure" -> class; absent: the figure's default. An old
  // figure name (kOldFigureNames) is read as the figure's name now.
  std::vector<std::pair<std::string, ToleranceClass>> classes;
  // The runs regress guards, the same form as compare.runs; empty = compare's runs. Lets a
  // scene put every integrator under regression without slowing its comparison.
  std::vector<RunSpec> runs;
};

// Settings of `clothcmp compare`.
struct CompareDef {
  std::vector<std::int64_t>
      picture_frames;         // frames drawn side by side; empty = first, middle, last
  std::vector<RunSpec> runs;  // the runs compared; empty = the default solvers
  // Step refinement levels of runs that do not set their own: two by default, so every
  // comparison has error bars with an observed order (0 = none).
  int refine = 2;
  // What a gap must be resolved to for an agreement to mean something, per figure name
  // (metrics column, SI unit); figures not named take the defaults of
  // compare/verdict/tolerance.h.
  std::vector<std::pair<std::string, double>> tolerance;
  RegressDef regress;
};

// When a run counts as blown up, and what is reported without stopping it
// (docs/stability.md). Every rule is checked for every solver during the run.
struct StabilityDef {
  // Energy rule: total energy above E(0) by more than energy_growth * E_scale, with
  // E_scale = KE(0) + elastic(0) + M |g| L (M the cloth's mass, L the scene size).
  double energy_growth = 0.5;
  double max_strain = 1.0;          // strain rule: a spring longer than (1 + this) * rest
  double overstretch_strain = 0.3;  // reported as "over-stretched" (3x CS184's cap); goes on
  // Penetration rule, m: a vertex deeper than this in a collider. Absent: the smallest
  // structural rest length (one grid spacing: the surface visibly goes through).
  std::optional<double> max_penetration;
  // Escape rule: a vertex farther from the scene's box than escape_margin * L plus the
  // distance a ballistic vertex can cover, |v0| t + |g| t^2 / 2.
  double escape_margin = 1.0;
  bool stop_on_tunnelling = false;  // tunnelling is a verdict; the run goes on unless true
  int forensic_states = 30;         // states kept for the lead-up of a failure
  int check_every_steps = 0;        // steps between checks; 0 = at every output frame
};

struct SceneDef {
  std::string source;  // file the scene came from ("" when built in code)
  std::string text;    // the JSON text it was read from (scene overrides re-read it)
  ClothDef cloth;
  std::vector<SphereDef> spheres;  // CS184's "sphere" plus our "spheres" list
  std::vector<PlaneDef> planes;    // CS184's "plane" plus our "planes" list
  SimulationDef simulation;
  MyClothDef mycloth;
  BulletDef bullet;
  CompareDef compare;
  StabilityDef stability;
  std::string comment;  // what the scene is for (scenes/hard say what each case stresses)

  double frame_interval() const { return 1.0 / simulation.frames_per_second; }
  // The scene's own step, the default of every solver's: frame interval / steps per frame
  // (a given dt is validated to divide the frame interval and converted to steps).
  double step_dt() const { return frame_interval() / simulation.steps_per_frame; }
  int steps_per_frame() const { return simulation.steps_per_frame; }
  int frame_count() const;  // output frames after the initial one: round(duration * fps)
};

// Bad input: a message of the form "FILE: JSON_PATH: expected ..., got ..." (one line).
// The most a scene file may hold: a scene is a few kB of text; this leaves room for long
// lists of pinned points, and bounds what a hostile path (a device) makes the tool read.
inline constexpr std::uintmax_t kMaxSceneBytes = std::uintmax_t{16} << 20;

class SceneError : public BadInput {
 public:
  using BadInput::BadInput;
};

// Loads and validates a scene file. Throws SceneError naming the file, the JSON path
// (e.g. /cloth/ks) and what was expected; never returns a partly valid scene.
SceneDef load_scene(const std::string& path);

// The scene files of a command's arguments: each a file, or a directory standing for its
// *.json files (sorted). Throws BadInput naming `command` when there are none, or a
// directory that cannot be listed or holds no scene.
std::vector<std::string> scene_files(const std::vector<std::string>& paths,
                                     const std::string& command);

// The same from text already in memory; `source` names it in messages.
SceneDef parse_scene(const std::string& json_text, const std::string& source);

}  // namespace clothcmp
