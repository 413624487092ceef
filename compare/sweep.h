#pragma once
// `clothcmp sweep`: speed against error (../shared/notes/comparison-method.md, "Speed against
// error"). A grid of runs, one family per solver and fixed options (a mycloth integrator, a
// Bullet path and its iterations) over a ladder of steps per frame; each family's converged
// reference is the same run at a step several times finer than its finest. Per
// configuration: its cost, its error against its own family's reference, its stability;
// between families: the discrepancy of their references. The Pareto front of cost against
// error and a one-line verdict come from these, as pure functions.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "compare/render.h"
#include "compare/solvers.h"
#include "core/model.h"
#include "core/run_spec.h"
#include "core/scene.h"

namespace clothcmp {

// A scene file that may hold a `sweep` section: the scene without it (validated by the
// scene loader) and the section itself. Throws BadInput (SceneError) naming the file.
struct SweepScene {
  SceneDef scene;
  std::string name;            // the file's stem: "drape_sphere"
  std::string text;            // the scene's JSON text without `sweep` (what `run` reads)
  nlohmann::json section;      // the `sweep` section, or null
  std::string section_origin;  // "FILE: /sweep", for messages
};
SweepScene load_sweep_scene(const std::string& path);

// The error figures a sweep can rank configurations by.
enum class ErrorMeasure { rms_mean, rms_last, chamfer_last };
const char* measure_name(ErrorMeasure measure);
const char* measure_description(ErrorMeasure measure);
ErrorMeasure parse_measure(const std::string& name, const std::string& origin);  // BadInput

// What the sweep was asked for: from flags, else the scene's `sweep` section, else defaults.
struct SweepSettings {
  // One family each, SOLVER[:KEY=VALUE]...; a step option given as a list
  // (steps_per_frame=[1,2,4] or substeps_per_frame=[10,20]) is that family's ladder.
  std::vector<RunSpec> families;
  std::vector<int> steps;       // the ladder of families that give none; empty: per-solver default
  int reference_factor = 8;     // reference steps = factor x the finest of the ladder
  int repeats = 3;              // timed runs per configuration (median)
  std::optional<double> error;  // m, the verdict's threshold; none: from the data
  ErrorMeasure measure = ErrorMeasure::rms_mean;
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
// need not be kept. Also the stand-in stability rule's displacement (until issue 9's rules).
struct ErrorFigures {
  double rms_mean = 0.0;      // m, mean over frames 1..N of the RMS vertex distance
  double rms_last = 0.0;      // m, RMS vertex distance at the last frame
  double chamfer_last = 0.0;  // m, Chamfer distance at the last frame (fold-insensitive)
  double value(ErrorMeasure measure) const;
};
class ErrorAccumulator {
 public:
  // `reference`: positions at every frame (may be null or short: the figures are NaN).
  ErrorAccumulator(const Model& model, const std::vector<std::vector<Vec3>>* reference);
  // Frames in order from 0.
  void add(std::int64_t frame, std::span<const Vec3> positions);
  // Figures over the frames added; NaN when the run or the reference did not reach the
  // model's last frame.
  ErrorFigures finish() const;
  double max_displacement() const { return max_displacement_; }  // m, from frame 0

 private:
  const Model& model_;
  const std::vector<std::vector<Vec3>>* reference_;
  std::vector<Vec3> start_;
  std::vector<Vec3> last_;
  std::int64_t frames_ = 0;  // frames added
  double rms_sum_ = 0.0;
  double rms_last_ = 0.0;
  bool reference_short_ = false;
  double max_displacement_ = 0.0;
};

// What a run gave the sweep: in process or read back from its run directory.
struct RunOutcome {
  bool failed = false;               // stopped on numerical trouble, or judged absurd
  std::string failure;               // why
  std::vector<double> wall_seconds;  // one per timed repeat (stepping only)
  std::int64_t steps = 0;
  double simulated_seconds = 0.0;
  double max_strain = 0.0;                // over every frame
  double max_displacement = 0.0;          // m, over every frame and vertex, from the start
  ErrorFigures errors;                    // against the family's reference (NaN for a reference)
  std::vector<std::vector<Vec3>> frames;  // positions, kept for references and checks
};

// The stand-in stability rule (until issue 9's rules exist): a finite run is failed when a
// vertex goes farther than 10 cloth widths from its start or a spring's strain exceeds 1.
// Marks `outcome` failed with the reason.
void apply_absurd_rule(const SceneDef& scene, RunOutcome& outcome);

// One configuration of a ladder, as the tables show it.
struct SweepPoint {
  int run = 0;  // index into the grid's runs
  int family = 0;
  int steps = 0;
  std::string label;
  bool failed = false;
  std::string failure;
  ErrorFigures errors;              // NaN when failed
  ErrorFigures order;               // observed order from the previous rung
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

struct SweepVerdict {
  double threshold = 0.0;  // m
  bool threshold_given = false;
  int fastest = -1;                // index into points: the fastest at or under the threshold
  int fastest_other = -1;          // the fastest of the other kind (mycloth / Bullet), -1 if none
  double ratio = 0.0;              // cost of fastest_other / cost of fastest
  std::string text;                // the printed line
  std::vector<std::string> notes;  // references not converged on the measure, etc.
};

struct SweepResult {
  std::string scene_name;
  SweepSettings settings;
  std::vector<SweepFamily> families;
  std::vector<SweepPoint> points;
  std::vector<SweepReference> references;
  std::vector<SweepDiscrepancy> discrepancies;
  SweepVerdict verdict;
  bool collected = false;  // from run directories (costs from one run each)
  int vertices = 0;
  double frames_per_second = 90.0;
};

// The Pareto front of (cost, error): true for each point no other point dominates (no
// more costly and no less accurate, better in one). Points with a non-finite or
// non-positive value are never on it and never dominate.
std::vector<bool> pareto_front(std::span<const double> cost, std::span<const double> error);

// Tables, front and verdict from the outcomes (one per grid run). Pure apart from the
// surface distances of the discrepancies.
SweepResult assemble_sweep(const SweepScene& scene, const SweepGrid& grid,
                           const SweepSettings& settings, std::vector<RunOutcome>& outcomes,
                           const Model& model, bool collected);

// The verdict of points already ranked (pure).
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
