// The scene loader's section readers: one function per section of the scene file, each
// reading its keys into the section's definition and checking what the keys must satisfy
// together (a grid's size, a step dividing the frame interval, ...).
#include "core/scene_sections.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <iterator>
#include <optional>
#include <span>
#include <string_view>

#include "core/run_files.h"
#include "core/run_spec.h"
#include "core/timing.h"

namespace clothcmp {

namespace {

using nlohmann::json;

// A grid of more points than this is refused before anything is allocated.
constexpr long long kMaxGridPoints = 1LL << 24;

constexpr std::string_view kTopKeys[] = {"cloth",   "sphere",     "plane",     "spheres",
                                         "planes",  "simulation", "mycloth",   "bullet",
                                         "compare", "sweep",      "stability", "comment"};
constexpr std::string_view kClothKeys[] = {"width",
                                           "height",
                                           "num_width_points",
                                           "num_height_points",
                                           "thickness",
                                           "orientation",
                                           "density",
                                           "ks",
                                           "damping",
                                           "enable_structural",
                                           "enable_shearing",
                                           "enable_bending",
                                           "pinned",
                                           "initial_velocity",
                                           "pin_offset"};
constexpr std::string_view kSphereKeys[] = {"origin", "radius", "friction"};
constexpr std::string_view kPlaneKeys[] = {"point", "normal", "friction"};
constexpr std::string_view kSimulationKeys[] = {
    "frames_per_second", "steps_per_frame", "dt",
    "duration",          "gravity",         "allow_initial_penetration"};
constexpr std::string_view kMyClothKeys[] = {
    "integrator",       "damping_model",         "friction_model",
    "deformation_cap",  "deformation_cap_ratio", "bending_scale",
    "structural_scale", "shearing_scale",        "self_collision"};
constexpr std::string_view kIntegrators[] = {"verlet", "symplectic_euler", "implicit_euler",
                                             "xpbd"};
constexpr std::string_view kStepLaws[] = {"per_step", "per_second"};
constexpr std::string_view kBulletKeys[] = {
    "dt",        "substeps_per_frame", "position_iterations", "margin",
    "sdf_voxel", "contact_hardness",   "deformable_mode",     "klst_calibration"};
constexpr std::string_view kDeformableModes[] = {"explicit", "implicit"};
constexpr std::string_view kKlstCalibrations[] = {"fit", "formula"};
constexpr std::string_view kCompareKeys[] = {"frames", "runs", "refine", "tolerance", "regress"};
constexpr std::string_view kRegressKeys[] = {"every_frames",
                                             "state_every_frames",
                                             "short_horizon",
                                             "tight_relative",
                                             "time_tolerance_frames",
                                             "picture_channel_tolerance",
                                             "picture_max_outside",
                                             "picture_width",
                                             "picture_height",
                                             "classes",
                                             "runs"};
constexpr std::string_view kToleranceClasses[] = {"exact", "tight", "measured", "report-only"};
constexpr std::string_view kStabilityKeys[] = {
    "energy_growth", "max_strain",         "overstretch_strain", "max_penetration",
    "escape_margin", "stop_on_tunnelling", "forensic_states",    "check_every_steps"};

const NumberRange kFriction = NumberRange::closed(0.0, 1.0);

void read_pins(const JsonObject& cloth, ClothDef& out) {
  const json* pins = cloth.find("pinned");
  if (pins == nullptr) return;
  const JsonInput& input = cloth.input();
  const std::string path = cloth.path_of("pinned");
  if (!pins->is_array())
    input.fail(path, "an array of [x, y] grid coordinates", describe_json(*pins));
  out.pinned.clear();
  out.pinned.reserve(pins->size());
  for (std::size_t i = 0; i < pins->size(); ++i) {
    const json& pin = (*pins)[i];
    const std::string pin_path = path + "/" + std::to_string(i);
    if (!pin.is_array() || pin.size() != 2) {
      input.fail(pin_path, "an [x, y] pair of grid coordinates", describe_json(pin));
    }
    const long long x = input.integer(pin[0], pin_path + "/0", 0, out.num_width_points - 1);
    const long long y = input.integer(pin[1], pin_path + "/1", 0, out.num_height_points - 1);
    out.pinned.push_back({static_cast<int>(x), static_cast<int>(y)});
  }
}

ClothDef read_cloth(const JsonObject& cloth) {
  const JsonInput& input = cloth.input();
  ClothDef out;
  cloth.read("width", out.width, NumberRange::above(0.0));
  cloth.read("height", out.height, NumberRange::above(0.0));
  cloth.read("num_width_points", out.num_width_points, 1, kMaxGridPoints);
  cloth.read("num_height_points", out.num_height_points, 1, kMaxGridPoints);
  const long long points =
      static_cast<long long>(out.num_width_points) * static_cast<long long>(out.num_height_points);
  const std::string grid = std::to_string(out.num_width_points) + " x " +
                           std::to_string(out.num_height_points) + " = " + std::to_string(points);
  if (points < 2) input.fail(cloth.path(), "at least 2 grid points", grid);
  if (points > kMaxGridPoints) {
    input.fail(cloth.path(), "at most " + std::to_string(kMaxGridPoints) + " grid points", grid);
  }
  cloth.read("thickness", out.thickness, NumberRange::at_least(0.0));
  if (const json* value = cloth.find("orientation")) {
    out.orientation =
        static_cast<Orientation>(input.integer(*value, cloth.path_of("orientation"), 0, 1));
  }
  cloth.read("density", out.density, NumberRange::above(0.0));
  cloth.read("ks", out.ks, NumberRange::above(0.0));
  cloth.read("damping", out.damping, NumberRange::closed(0.0, 100.0));
  cloth.read("enable_structural", out.enable_structural);
  cloth.read("enable_shearing", out.enable_shearing);
  cloth.read("enable_bending", out.enable_bending);
  read_pins(cloth, out);
  cloth.read("initial_velocity", out.initial_velocity);
  cloth.read("pin_offset", out.pin_offset);

  // Each range may be fine and the product still overflow or underflow.
  const double point_mass = out.width * out.height * out.density / static_cast<double>(points);
  if (!(std::isfinite(point_mass) && point_mass > 0.0)) {
    input.fail(cloth.path_of("density"),
               "width*height*density/points to be a finite point mass > 0",
               format_double(point_mass) + " kg");
  }
  return out;
}

SphereDef read_sphere(const JsonObject& sphere) {
  const JsonInput& input = sphere.input();
  SphereDef out;
  out.origin =
      input.vec3(sphere.require("origin", "an array of 3 numbers"), sphere.path_of("origin"));
  out.radius = sphere.number("radius", NumberRange::above(0.0));
  out.friction = sphere.number("friction", kFriction);
  return out;
}

PlaneDef read_plane(const JsonObject& plane) {
  const JsonInput& input = plane.input();
  PlaneDef out;
  out.point = input.vec3(plane.require("point", "an array of 3 numbers"), plane.path_of("point"));
  const json& normal_value = plane.require("normal", "a non-zero array of 3 numbers");
  const Vec3 normal = input.vec3(normal_value, plane.path_of("normal"));
  // Scaled by its largest component first, so that neither 1e-200 nor 1e200
  // components underflow or overflow the norm.
  const double largest = normal.cwiseAbs().maxCoeff();
  if (!(largest > 0.0)) {
    input.fail(plane.path_of("normal"), "a non-zero vector", describe_json(normal_value));
  }
  out.normal = (normal / largest).normalized();
  out.friction = plane.number("friction", kFriction);
  return out;
}

template <typename Def, typename ReadOne>
void read_collider_list(const JsonObject& top, std::string_view key,
                        std::span<const std::string_view> keys, ReadOne read_one,
                        std::vector<Def>& out) {
  const json* list = top.find(key);
  if (list == nullptr) return;
  const std::string path = top.path_of(key);
  if (!list->is_array()) top.input().fail(path, "an array of objects", describe_json(*list));
  for (std::size_t i = 0; i < list->size(); ++i) {
    out.push_back(
        read_one(JsonObject(top.input(), (*list)[i], path + "/" + std::to_string(i), keys)));
  }
}

// The number of steps of length `dt` in one frame, when they divide it exactly.
int steps_in_frame(const JsonInput& input, const std::string& path, double dt,
                   double frame_interval) {
  const int steps = steps_in_interval(frame_interval, dt);
  if (steps == 0) {
    const double ratio = frame_interval / dt;
    input.fail(path,
               "a step dividing the frame interval " + format_double(frame_interval) +
                   " s into a whole number of steps",
               format_double(dt) + " s (" + format_double(ratio) + " steps)");
  }
  return steps;
}

// Reads a (dt, steps per frame) pair of which either, both (if consistent) or neither
// may be given. Returns the steps per frame, or 0 when neither was given.
int read_step(const JsonObject& section, std::string_view dt_key, std::string_view steps_key,
              double frame_interval, std::optional<double>& dt_out) {
  const JsonInput& input = section.input();
  int steps = 0;
  if (const json* value = section.find(steps_key)) {
    steps = static_cast<int>(input.integer(*value, section.path_of(steps_key), 1, INT_MAX));
  }
  if (const json* value = section.find(dt_key)) {
    const std::string path = section.path_of(dt_key);
    const double dt = input.number(*value, path, NumberRange::above(0.0));
    const int dt_steps = steps_in_frame(input, path, dt, frame_interval);
    if (steps != 0 && dt_steps != steps) {
      input.fail(path,
                 "the frame interval divided by " + std::string(steps_key) + " (" +
                     std::to_string(steps) + "), " + format_double(frame_interval / steps) + " s",
                 format_double(dt) + " s (" + std::to_string(dt_steps) + " steps)");
    }
    dt_out = dt;
    steps = dt_steps;
  }
  return steps;
}

SimulationDef read_simulation(const JsonObject& simulation) {
  const JsonInput& input = simulation.input();
  SimulationDef out;
  simulation.read("frames_per_second", out.frames_per_second, NumberRange::above(0.0));
  const double frame_interval = 1.0 / out.frames_per_second;
  if (!std::isfinite(frame_interval)) {
    input.fail(simulation.path_of("frames_per_second"), "a number > 0 with a finite frame interval",
               format_double(out.frames_per_second));
  }
  simulation.read("duration", out.duration, NumberRange::above(0.0));
  const double frames = out.duration * out.frames_per_second;
  if (!(frames >= 0.5 && frames < static_cast<double>(INT_MAX))) {
    input.fail(simulation.path_of("duration"),
               "a duration of between 1 and " + std::to_string(INT_MAX) + " frames at " +
                   format_double(out.frames_per_second) + " frames per second",
               format_double(out.duration) + " s (" + format_double(frames) + " frames)");
  }
  if (const int steps = read_step(simulation, "dt", "steps_per_frame", frame_interval, out.dt)) {
    out.steps_per_frame = steps;
  }
  simulation.read("gravity", out.gravity);
  simulation.read("allow_initial_penetration", out.allow_initial_penetration);
  return out;
}

MyClothDef read_mycloth(const JsonObject& mycloth) {
  MyClothDef out;
  if (const json* value = mycloth.find("integrator")) {
    out.integrator = static_cast<Integrator>(
        mycloth.input().choice(*value, mycloth.path_of("integrator"), kIntegrators));
  }
  if (const json* value = mycloth.find("damping_model")) {
    out.damping_model = static_cast<StepLaw>(
        mycloth.input().choice(*value, mycloth.path_of("damping_model"), kStepLaws));
  }
  if (const json* value = mycloth.find("friction_model")) {
    out.friction_model = static_cast<StepLaw>(
        mycloth.input().choice(*value, mycloth.path_of("friction_model"), kStepLaws));
  }
  mycloth.read("deformation_cap", out.deformation_cap);
  mycloth.read("deformation_cap_ratio", out.deformation_cap_ratio, NumberRange::above(1.0));
  mycloth.read("bending_scale", out.bending_scale, NumberRange::at_least(0.0));
  mycloth.read("structural_scale", out.structural_scale, NumberRange::at_least(0.0));
  mycloth.read("shearing_scale", out.shearing_scale, NumberRange::at_least(0.0));
  mycloth.read("self_collision", out.self_collision);
  return out;
}

BulletDef read_bullet(const JsonObject& bullet, double frame_interval) {
  BulletDef out;
  // Either of dt and substeps fixes the other: both are filled in when one is given.
  if (const int substeps = read_step(bullet, "dt", "substeps_per_frame", frame_interval, out.dt)) {
    out.substeps_per_frame = substeps;
    if (!out.dt) out.dt = frame_interval / substeps;
  }
  bullet.read("position_iterations", out.position_iterations, 1, INT_MAX);
  bullet.read("margin", out.margin, NumberRange::at_least(0.0));
  bullet.read("sdf_voxel", out.sdf_voxel, NumberRange::above(0.0));
  bullet.read("contact_hardness", out.contact_hardness, NumberRange::closed(0.0, 1.0));
  if (const json* value = bullet.find("deformable_mode")) {
    const std::size_t mode =
        bullet.input().choice(*value, bullet.path_of("deformable_mode"), kDeformableModes);
    out.deformable_mode = mode == 0 ? DeformableMode::explicit_ : DeformableMode::implicit;
  }
  if (const json* value = bullet.find("klst_calibration")) {
    const std::size_t mode =
        bullet.input().choice(*value, bullet.path_of("klst_calibration"), kKlstCalibrations);
    out.klst_calibration = mode == 0 ? KlstCalibration::fit : KlstCalibration::formula;
  }
  return out;
}

// The runs of a section's "runs" (compare's, regress's), each a RunSpec (core/run_spec.h).
// Solver names and options are checked when the runs are resolved against the solver
// registry.
std::vector<RunSpec> read_runs(const JsonObject& section) {
  std::vector<RunSpec> out;
  const json* runs = section.find("runs");
  if (runs == nullptr) return out;
  const std::string path = section.path_of("runs");
  if (!runs->is_array() || runs->empty()) {
    section.input().fail(path, "a non-empty array of runs", describe_json(*runs));
  }
  for (std::size_t i = 0; i < runs->size(); ++i) {
    const std::string run_path = path + "/" + std::to_string(i);
    try {
      out.push_back(run_spec_from_json((*runs)[i], section.input().source() + ": " + run_path));
    } catch (const BadInput& error) {
      throw SceneError(one_line(error.what()));
    }
  }
  return out;
}

// A key of a scene's regress classes as regress names it now: FIGURE or LABEL/FIGURE with
// FIGURE one of the figures a baseline keeps (an old name read as its figure's name now) or
// a check of a whole run; nullopt for any other key.
std::optional<std::string> regress_class_key(std::string_view key) {
  const std::size_t slash = key.rfind('/');
  if (slash == 0) return std::nullopt;
  const std::string_view owner = slash == std::string_view::npos ? "" : key.substr(0, slash + 1);
  const std::string_view name = slash == std::string_view::npos ? key : key.substr(slash + 1);
  if (std::find(std::begin(kWholeRunFigures), std::end(kWholeRunFigures), name) !=
      std::end(kWholeRunFigures)) {
    return std::string(key);
  }
  const Figure* figure = find_figure(name);
  if (figure == nullptr) return std::nullopt;
  for (const auto& kept : {std::span<const FigureId>(kRegressRunFigures),
                           std::span<const FigureId>(kRegressPairFigures)}) {
    if (std::find(kept.begin(), kept.end(), figure->id) != kept.end()) {
      return std::string(owner) + std::string(figure->name);
    }
  }
  return std::nullopt;
}

RegressDef read_regress(const JsonObject& regress) {
  RegressDef out;
  regress.read("every_frames", out.every_frames, 0, 1000000);
  regress.read("state_every_frames", out.state_every_frames, 0, 1000000);
  regress.read("short_horizon", out.short_horizon, NumberRange::at_least(0.0));
  regress.read("tight_relative", out.tight_relative, NumberRange::closed(0.0, 1.0));
  regress.read("time_tolerance_frames", out.time_tolerance_frames,
               NumberRange::closed(0.0, 1000.0));
  regress.read("picture_channel_tolerance", out.picture_channel_tolerance, 0, 255);
  regress.read("picture_max_outside", out.picture_max_outside, NumberRange::closed(0.0, 1.0));
  regress.read("picture_width", out.picture_width, 16, 4096);
  regress.read("picture_height", out.picture_height, 16, 4096);
  out.runs = read_runs(regress);
  if (const json* classes = regress.find("classes")) {
    const std::string path = regress.path_of("classes");
    if (!classes->is_object()) regress.input().fail(path, "an object", describe_json(*classes));
    for (auto it = classes->begin(); it != classes->end(); ++it) {
      const std::string key_path = path + "/" + json_pointer_token(it.key());
      const std::optional<std::string> key = regress_class_key(it.key());
      if (!key) {
        regress.input().fail(key_path, "a figure name (FIGURE or LABEL/FIGURE, docs/regress.md)",
                             "\"" + it.key() + "\"");
      }
      const std::size_t chosen = regress.input().choice(*it, key_path, kToleranceClasses);
      out.classes.emplace_back(*key, static_cast<ToleranceClass>(chosen));
    }
  }
  return out;
}

// The comparison's settings: the frames pictured, the runs compared, regress's settings.
CompareDef read_compare(const JsonObject& compare) {
  CompareDef out;
  out.runs = read_runs(compare);
  compare.read("refine", out.refine, 0, kMaxRefineLevels);
  if (compare.has("tolerance")) {
    const JsonObject tolerance = compare.object("tolerance");
    for (const auto& [name, value] : tolerance.value().items()) {
      out.tolerance.emplace_back(name, tolerance.number(name, NumberRange::above(0.0)));
    }
  }
  if (const json* regress = compare.find("regress")) {
    out.regress = read_regress(
        JsonObject(compare.input(), *regress, compare.path_of("regress"), kRegressKeys));
  }
  const json* frames = compare.find("frames");
  if (frames == nullptr) return out;
  const std::string path = compare.path_of("frames");
  if (!frames->is_array()) {
    compare.input().fail(path, "an array of frame numbers", describe_json(*frames));
  }
  for (std::size_t i = 0; i < frames->size(); ++i) {
    out.picture_frames.push_back(
        compare.input().integer((*frames)[i], path + "/" + std::to_string(i), 0, INT_MAX));
  }
  return out;
}

StabilityDef read_stability(const JsonObject& stability) {
  StabilityDef out;
  stability.read("energy_growth", out.energy_growth, NumberRange::above(0.0));
  stability.read("max_strain", out.max_strain, NumberRange::above(0.0));
  stability.read("overstretch_strain", out.overstretch_strain, NumberRange::above(0.0));
  if (stability.find("max_penetration") != nullptr) {
    double depth = 0.0;
    stability.read("max_penetration", depth, NumberRange::above(0.0));
    out.max_penetration = depth;
  }
  stability.read("escape_margin", out.escape_margin, NumberRange::above(0.0));
  stability.read("stop_on_tunnelling", out.stop_on_tunnelling);
  stability.read("forensic_states", out.forensic_states, 1, 10000);
  stability.read("check_every_steps", out.check_every_steps, 0, INT_MAX);
  return out;
}

}  // namespace

SceneDef read_scene_document(const JsonInput& input, const json& document) {
  const JsonObject top(input, document, "", kTopKeys);
  SceneDef scene;
  const json* cloth = top.find("cloth");
  if (cloth == nullptr) {
    input.fail("/cloth", "a \"cloth\" object (every scene has one)",
               "nothing (the key is missing)");
  }
  scene.cloth = read_cloth(JsonObject(input, *cloth, "/cloth", kClothKeys));

  // CS184's single collider comes first, then our lists.
  if (const json* sphere = top.find("sphere")) {
    scene.spheres.push_back(read_sphere(JsonObject(input, *sphere, "/sphere", kSphereKeys)));
  }
  read_collider_list(top, "spheres", kSphereKeys, read_sphere, scene.spheres);
  if (const json* plane = top.find("plane")) {
    scene.planes.push_back(read_plane(JsonObject(input, *plane, "/plane", kPlaneKeys)));
  }
  read_collider_list(top, "planes", kPlaneKeys, read_plane, scene.planes);

  if (const json* simulation = top.find("simulation")) {
    scene.simulation =
        read_simulation(JsonObject(input, *simulation, "/simulation", kSimulationKeys));
  }
  if (const json* mycloth = top.find("mycloth")) {
    scene.mycloth = read_mycloth(JsonObject(input, *mycloth, "/mycloth", kMyClothKeys));
  }
  if (const json* bullet = top.find("bullet")) {
    scene.bullet =
        read_bullet(JsonObject(input, *bullet, "/bullet", kBulletKeys), scene.frame_interval());
  }
  if (const json* compare = top.find("compare")) {
    scene.compare = read_compare(JsonObject(input, *compare, "/compare", kCompareKeys));
  }
  if (const json* stability = top.find("stability")) {
    scene.stability = read_stability(JsonObject(input, *stability, "/stability", kStabilityKeys));
  }
  if (const json* comment = top.find("comment")) {
    if (!comment->is_string()) input.fail("/comment", "a string", describe_json(*comment));
    scene.comment = comment->get<std::string>();
  }
  return scene;
}

const char* integrator_name(Integrator integrator) {
  return kIntegrators[static_cast<std::size_t>(integrator)].data();
}

const char* step_law_name(StepLaw law) { return kStepLaws[static_cast<std::size_t>(law)].data(); }

const char* tolerance_class_name(ToleranceClass tolerance) {
  return kToleranceClasses[static_cast<std::size_t>(tolerance)].data();
}

}  // namespace clothcmp
