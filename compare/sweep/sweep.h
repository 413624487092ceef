#pragma once
// `clothcmp sweep`: speed against error (../shared/notes/comparison-method.md, "Speed against
// error"). A grid of runs, one family per solver and fixed options (a mycloth integrator, a
// Bullet path and its iterations) over a ladder of steps per frame; each family's converged
// reference is the same run at a step several times finer than its finest. Per
// configuration: its cost, its error against its own family's reference, its stability;
// between families: the discrepancy of their references. The Pareto front of cost against
// error and a one-line verdict come from these, as pure functions.
#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "compare/verdict/matched.h"
#include "compare/draw/image.h"
#include "compare/run/solvers.h"
#include "core/frame_store.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"
#include "core/shape_figures.h"

namespace clothcmp {

// A scene file that may hold a `sweep` section (the scene loader accepts the key and
// leaves it alone): the scene and the section. Throws BadInput (SceneError) naming the file.
struct SweepScene {
  SceneDef scene;
  std::string name;            // the file's stem: "drape_sphere"
  std::string text;            // the scene's JSON text (what `run` reads)
  nlohmann::json section;      // the `sweep` section, or null
  std::string section_origin;  // "FILE: /sweep", for messages
};
SweepScene load_sweep_scene(const std::string& path);

// The error figures a sweep measures and can rank configurations by. Vertex RMS over the
// whole run and at the last frame, the fold-insensitive Chamfer distance at the last frame,
// centre-of-mass height (time-averaged) and drape coefficient at the last frame (a
// fraction, shown in percentage points; every other measure is a length in metres, shown
// in mm), and the RMS at the end of each phase of the
// reference run (fall, impact, settling, rest: core/shape_figures.h's run_phases on the
// reference's kinetic energy and contact).
enum class ErrorMeasure {
  rms_mean,
  rms_last,
  chamfer_last,
  centre_height,
  drape_last,
  rms_fall,
  rms_impact,
  rms_settling,
  rms_rest
};
inline constexpr std::size_t kMeasureCount = 9;
inline constexpr std::array<ErrorMeasure, kMeasureCount> kAllMeasures = {
    ErrorMeasure::rms_mean,      ErrorMeasure::rms_last,     ErrorMeasure::chamfer_last,
    ErrorMeasure::centre_height, ErrorMeasure::drape_last,   ErrorMeasure::rms_fall,
    ErrorMeasure::rms_impact,    ErrorMeasure::rms_settling, ErrorMeasure::rms_rest};
const char* measure_name(ErrorMeasure measure);
const char* measure_description(ErrorMeasure measure);
// Chamfer, centre height and drape coefficient: they do not depend on which vertex lies
// in which fold.
bool fold_insensitive(ErrorMeasure measure);
// The unit a measure is shown in ("mm", or "%" for the drape coefficient's percentage
// points) and the factor from its stored value (m, or a fraction) to that unit.
const char* measure_unit(ErrorMeasure measure);
double measure_scale(ErrorMeasure measure);
// The fold-insensitive measures in the order the verdict tries them when the default
// measure does not qualify (sweep_verdict).
inline constexpr std::array<ErrorMeasure, 3> kFallbackMeasures = {
    ErrorMeasure::centre_height, ErrorMeasure::drape_last, ErrorMeasure::chamfer_last};
ErrorMeasure parse_measure(const std::string& name, const std::string& origin);  // BadInput

// What the sweep was asked for: from flags, else the scene's `sweep` section, else defaults.
struct SweepSettings {
  // One family each, SOLVER[:KEY=VALUE]...; a step option given as a list
  // (steps_per_frame=[1,2,4] or substeps_per_frame=[10,20]) is that family's ladder.
  std::vector<RunSpec> families;
  std::vector<int> steps;    // the ladder of families that give none; empty: per-solver default
  int reference_factor = 8;  // reference steps = factor x the finest of the ladder
  int repeats = 3;           // timed runs per configuration (median)
  // The verdict's threshold in its measure's unit (mm, or % for drape_last); none: from
  // the data.
  std::optional<double> error;
  ErrorMeasure measure = ErrorMeasure::rms_mean;
  // --measure or the section's `measure` given: the verdict keeps it even when it does not
  // converge; otherwise it may switch to a fold-insensitive measure (sweep_verdict).
  bool measure_given = false;
  // --matched: beside each bullet-deformable family, mycloth running its model
  // (compare/matched.h) over the same ladder, "mycloth-matched".
  bool matched = false;
};
// The families run when none are given: every mycloth integrator, bullet-classic at two
// iteration counts, bullet-deformable.
std::vector<std::string> default_sweep_families();
// Default ladders when neither the family nor --steps gives one.
std::vector<int> default_ladder(const std::string& solver);
// The settings of a scene's `sweep` section (defaults for what it leaves out). Throws
// BadInput naming the section's key.
SweepSettings settings_from_section(const SweepScene& scene);

// One solver with fixed options over a ladder of steps per frame.
struct SweepFamily {
  std::string name;          // names its runs and its curve: "mycloth-implicit_euler"
  RunSpec base;              // the spec without its step option, label empty
  std::string steps_option;  // "steps_per_frame" or "substeps_per_frame"
  std::vector<int> ladder;   // ascending, distinct
  int reference_steps = 0;   // reference_factor x ladder.back()
  int check_steps = 0;       // reference_steps / 2 (0 when odd): shows the reference converged
  bool bullet = false;       // a Bullet path (the verdict compares mycloth with Bullet)
  int expected_order = 1;    // the integrator's order (compare/solvers.h's expected_order)
};

enum class SweepRole { ladder, check, reference };

// One run of the grid (a family at one step). A step both in the ladder and the check is
// one run.
struct SweepRun {
  int family = 0;
  int steps = 0;  // per output frame
  SweepRole role = SweepRole::ladder;
  RunSpec spec;  // complete and labelled "<family>-s<steps>"
};

struct SweepGrid {
  std::vector<SweepFamily> families;
  std::vector<SweepRun> runs;             // by family: ladder ascending, then check, then reference
  std::vector<PreparedRun> prepared;      // one per run, checked against the registry
  int find(int family, int steps) const;  // index into runs, -1 when absent
};
// The grid of `settings` on `scene`. mycloth families run the step-independent laws
// (damping_model and friction_model per_second); asking for per_step is bad input. Throws
// BadInput before anything runs: an unknown solver or option, a bad ladder, a duplicate
// family, runs that do not share the scene's mesh and frames.
SweepGrid make_grid(const SceneDef& scene, const SweepSettings& settings);

// Distances of one run's frames to a reference's, accumulated frame by frame so a run
// need not be kept, and the largest displacement from frame 0.
// Every figure is NaN when unknown (a failed run, a missing phase).
struct ErrorFigures {
  static constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  double rms_mean = kUnknown;       // m, mean over frames 1..N of the RMS vertex distance
  double rms_last = kUnknown;       // m, RMS vertex distance at the last frame
  double chamfer_last = kUnknown;   // m, Chamfer distance at the last frame (fold-insensitive)
  double centre_height = kUnknown;  // m, mean over frames 1..N of |centre-of-mass height
                                    // difference| (fold-insensitive)
  double drape_last = kUnknown;     // |drape coefficient difference| at the last frame
                                    // (a fraction; fold-insensitive)
  double rms_fall = kUnknown;       // m, RMS vertex distance at the last frame of each phase
  double rms_impact = kUnknown;     //    of the reference run (set_phase_errors)
  double rms_settling = kUnknown;
  double rms_rest = kUnknown;
  double value(ErrorMeasure measure) const;
  double& at(ErrorMeasure measure);
};
class ErrorAccumulator {
 public:
  // `reference`: positions at every frame (may be null or short: the figures are NaN).
  ErrorAccumulator(const Model& model, const FrameStore* reference);
  // Frames in order from 0.
  void add(std::int64_t frame, std::span<const Vec3> positions);
  // Figures over the frames added (the phase figures NaN: set_phase_errors); NaN when the
  // run or the reference did not reach the model's last frame.
  ErrorFigures finish() const;
  double max_displacement() const { return max_displacement_; }  // m, from frame 0
  // The RMS vertex distance at every frame added (NaN where the reference has none).
  const std::vector<double>& rms_series() const { return rms_series_; }

 private:
  const Model& model_;
  const FrameStore* reference_;
  std::vector<Vec3> start_;
  std::vector<Vec3> last_;
  std::int64_t frames_ = 0;  // frames added
  double rms_sum_ = 0.0;
  double rms_last_ = 0.0;
  double centre_sum_ = 0.0;
  std::vector<double> rms_series_;
  bool reference_short_ = false;
  double max_displacement_ = 0.0;
};

// The phases of a reference run: run_phases on its kinetic energy per frame and its contact
// area (core/shape_figures.h's contact_areas().any_area of each kept frame).
RunPhases sweep_phases(const Model& model, std::span<const double> times,
                       std::span<const double> kinetic, const FrameStore& frames);
// rms_fall ... rms_rest of `figures`: the RMS vertex distance at the last frame of each
// phase, from a run's rms_series; NaN for a phase that does not exist (e.g. no rest: the
// reference still moves at its end) or a frame the series does not reach, and all NaN
// when the run's whole-run figures are unknown.
void set_phase_errors(ErrorFigures& figures, std::span<const double> rms_series,
                      const RunPhases& phases);

// What a run gave the sweep: in process or read back from its run directory.
struct RunOutcome {
  bool failed = false;               // stopped by a stability rule or its solver
  std::string failure;               // why
  std::vector<double> wall_seconds;  // one per timed repeat (stepping only)
  std::int64_t steps = 0;
  double simulated_seconds = 0.0;
  double max_strain = 0.0;             // over every frame
  double max_displacement = 0.0;       // m, over every frame and vertex, from the start
  ErrorFigures errors;                 // against the family's reference (NaN for a reference)
  std::vector<double> rms_series;      // RMS vertex distance per frame (ErrorAccumulator)
  std::vector<double> times, kinetic;  // s and J per frame (the reference's phases)
  FrameStore frames;                   // positions, kept for references and checks
};

// One configuration of a ladder, as the tables show it.
struct SweepPoint {
  int run = 0;  // index into the grid's runs
  int family = 0;
  int steps = 0;
  std::string label;
  bool failed = false;
  std::string failure;
  ErrorFigures errors;              // NaN when failed
  ErrorFigures order;               // observed order from the previous rung (NaN for the first)
  double cost = 0.0;                // wall s per simulated s, median over repeats
  double us_per_step = 0.0;         // median
  double ns_per_vertex_step = 0.0;  // median
  int repeats = 0;
  bool pareto = false;
};

// A family's converged run and how much it moved from the check run (step doubled).
struct SweepReference {
  int family = 0;
  int steps = 0;
  std::string label;
  bool failed = false;
  std::string failure;
  int check_steps = 0;
  ErrorFigures change;    // check run against the reference: an upper estimate of its error
  ErrorFigures smallest;  // the smallest error of the family's ladder, per measure
  double cost = 0.0;      // wall s per simulated s (one run)
  RunPhases phases;       // of the reference run: where the rms_<phase> figures are taken
  // change <= 0.2 x smallest for the measure: the reference is converged enough for the
  // errors shown.
  bool converged(ErrorMeasure measure) const;
};

// Two families' references against each other: the model discrepancy (a floor under any
// cross-solver difference at finite steps).
struct SweepDiscrepancy {
  int a = 0, b = 0;  // families
  ErrorFigures figures;
};

// A mycloth family that follows a Bullet family's discrete motion: their references are
// at most kSameModelFraction (compare/matched.h) of the smaller ladder error apart
// (time-averaged RMS), so at one step the two have the same error on every measure, and
// their costs at equal steps compare equal work whether or not either converged.
struct SweepResult;
struct SameModel {
  int mycloth = -1, bullet = -1;                // families
  double discrepancy = ErrorFigures::kUnknown;  // m, rms_mean between the references
  double fraction = ErrorFigures::kUnknown;     // of the smaller ladder error
  std::vector<int> steps;                       // rungs both ran
  std::vector<double> ratio;                    // Bullet's cost / mycloth's, per rung
  std::vector<double> error_gap;                // m, |rms_mean difference| per rung
};
std::vector<SameModel> same_models(const SweepResult& result);
std::string same_model_text(const SweepResult& result, const SameModel& same);

// The observed order of convergence of one measure along a family's ladder.
// Method: the least-squares slope of ln(error) against ln(dt) (dt = 1 / (fps x steps))
// over the rungs with a finite positive error; also the range of the rung-to-rung orders
// ln(e_i / e_(i+1)) / ln(n_(i+1) / n_i). With errors halving per halved step it is 1.
// The rule (the measure converges along the ladder), with p the slope, q the expected
// order of the family's integrator:
//   (a) at least 2 such rungs and |p - q| <= kOrderTolerance (0.5, compare/refinement.h), or
//   (b) at least kConsistentRungs (3) such rungs, p >= kPositiveOrder (0.5) and every
//       rung-to-rung order > 0 (the error falls at every refinement): positive and
//       consistent, though not at the expected order (contact, the cap, friction).
inline constexpr double kPositiveOrder = 0.5;
inline constexpr int kConsistentRungs = 3;
struct MeasureOrder {
  double order = ErrorFigures::kUnknown;    // p, the least-squares slope
  double lowest = ErrorFigures::kUnknown;   // the smallest rung-to-rung order
  double highest = ErrorFigures::kUnknown;  // the largest
  int rungs = 0;                            // rungs with a finite positive error
  bool converges = false;                   // by the rule above
  std::string why;                          // which part of the rule holds, or fails
};
MeasureOrder observed_order(std::span<const int> steps, std::span<const double> errors,
                            int expected_order);
struct FamilyOrders {
  int family = 0;
  int expected_order = 1;
  std::array<MeasureOrder, kMeasureCount> measures;  // in kAllMeasures order
  const MeasureOrder& of(ErrorMeasure measure) const {
    return measures[static_cast<std::size_t>(measure)];
  }
};

struct SweepVerdict {
  double threshold = 0.0;  // in the measure's stored unit (m, or a fraction)
  bool threshold_given = false;
  ErrorMeasure measure = ErrorMeasure::rms_mean;  // the measure the verdict (and front) use
  bool measure_automatic = false;                 // switched from the default (see text)
  int fastest = -1;                // index into points: the fastest at or under the threshold
  int fastest_other = -1;          // the fastest of the other kind (mycloth / Bullet), -1 if none
  double ratio = 0.0;              // cost of fastest_other / cost of fastest
  std::vector<int> families_used;  // the families that qualify on `measure`
  // One per family left out: "bullet-classic left out: its reference did not converge ..."
  std::vector<std::string> left_out;
  std::string text;                // the printed line
  std::vector<std::string> notes;  // references not converged on the measure, etc.
};

struct SweepResult {
  std::string scene_name;
  SweepSettings settings;
  std::vector<SweepFamily> families;
  std::vector<SweepPoint> points;
  std::vector<SweepReference> references;
  std::vector<FamilyOrders> orders;  // one per family (family_orders)
  std::vector<SweepDiscrepancy> discrepancies;
  std::vector<SameModel> same;  // same_models(): pairs that follow one discrete motion
  SweepVerdict verdict;
  bool collected = false;  // from run directories (costs from one run each)
  int vertices = 0;
  double frames_per_second = 90.0;
};

// The observed order of every family and measure, from the points (pure).
std::vector<FamilyOrders> family_orders(const SweepResult& result);

// Why a family is left out of a verdict on `measure` ("" when it qualifies): its reference
// is missing or failed, its reference did not converge on the measure
// (SweepReference::converged), or the measure does not converge along its ladder
// (MeasureOrder::converges). `orders`: family_orders(result).
std::string left_out_reason(const SweepResult& result, const std::vector<FamilyOrders>& orders,
                            int family, ErrorMeasure measure);

// The Pareto front of (cost, error): true for each point no other point dominates (no
// more costly and no less accurate, better in one). Points with a non-finite or
// non-positive value are never on it and never dominate.
std::vector<bool> pareto_front(std::span<const double> cost, std::span<const double> error);

// Tables, front and verdict from the outcomes (one per grid run). Pure apart from the
// surface distances of the discrepancies.
SweepResult assemble_sweep(const SweepScene& scene, const SweepGrid& grid,
                           const SweepSettings& settings, std::vector<RunOutcome>& outcomes,
                           const Model& model, bool collected);

// The verdict (pure), built only on the families that qualify on the measure
// (left_out_reason). The measure is settings.measure; when that was not given and it does
// not qualify both a mycloth and a Bullet family, the first of kFallbackMeasures that does
// (else the first that qualifies a mycloth family, when the measure qualifies none), and
// the text says so; with a threshold given, only measures of the threshold's unit. No
// qualifying family: the text says so and names no configuration. The threshold, when not
// given, comes from the qualifying families' points.
SweepVerdict sweep_verdict(const SweepResult& result);

// Runs the grid in process: references and checks first, then every configuration
// `repeats` times, on up to `threads` threads, one run per thread. Errors do not depend on
// `threads`, costs do.
std::vector<RunOutcome> run_sweep(const SceneDef& scene, const SweepGrid& grid, int repeats,
                                  int threads, bool progress);

// Reads back the run directories of a plan (each DIR a run directory or a directory of
// them): one outcome per grid run, matched by label; costs from each summary's
// microseconds_per_step. Throws BadInput (one line naming the file) for a missing,
// duplicated or mismatched run, or a malformed file.
std::vector<RunOutcome> collect_sweep(const SceneDef& scene, const SweepGrid& grid,
                                      const std::vector<std::filesystem::path>& dirs);

// One shell word: as is when it holds only safe characters, else in single quotes.
std::string shell_quote(const std::string& word);
// The words of one line written by shell_quote (plain and single-quoted words, spaces
// between). Throws BadInput for anything else.
std::vector<std::string> shell_split(const std::string& line);
// `--plan`: one `clothcmp run` line per grid run, each writing <runs_dir>/<label>.
std::string plan_text(const std::string& binary, const std::filesystem::path& scene_file,
                      const SweepGrid& grid, const std::filesystem::path& runs_dir);

// sweep.csv: one row per configuration (cost columns last, the only ones that vary
// between identical sweeps, with the front that depends on them).
std::string sweep_csv(const SweepResult& result);
nlohmann::json sweep_json(const SweepResult& result);
// The self-contained page: verdict, plot (SVG), tables.
std::string sweep_html(const SweepResult& result);
// The work-precision plot as a picture (sweep.png).
render::Image sweep_image(const SweepResult& result);
// The tables printed at the end.
std::string sweep_table(const SweepResult& result);

}  // namespace clothcmp
