#pragma once
// What `clothcmp regress` measures on one scene, and the baseline it keeps of it
// (tests/baselines/<scene name>/, docs/regress.md): per RunSpec of the scene's compare
// section the figures every k-th frame, a hash of the exact final state and a few compact
// states for pictures; per pair of runs the cross-solver distances; side-by-side pictures
// of the runs at a few frames, drawn from the stored states; which build made it. A baseline read
// back is untrusted input.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/draw/image.h"
#include "compare/run/solvers.h"
#include "core/baseline_states.h"
#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {

// Which build made a result; two results come from the same build when their build_id()s
// are equal (what the exact class can hold bit for bit).
struct Provenance {
  std::string commit;  // git HEAD of the work tree holding the baselines
  bool dirty = false;  // that work tree had uncommitted changes to tracked files
  std::string date;    // UTC, ISO 8601
  std::string compiler;
  std::string build;  // build type and the flags that change results
  int bullet_version = 0;
  std::string bullet_precision;  // "double" or "float"
  // compare/draw's GL renderer, glGetString(GL_RENDERER) and (GL_VERSION); "" in a
  // baseline made before they were recorded.
  std::string gl_renderer;
  std::string gl_version;
};
// This binary's compiler, flags, Bullet and renderer; commit and date left empty.
Provenance this_build();
std::string build_id(const Provenance& provenance);
// Whether two builds draw the same states as the same pixels: the same build_id and the
// same (recorded) renderer.
bool same_picture_build(const Provenance& a, const Provenance& b);
// The class of builds whose results hold together: the precision of their Bullet ("double"
// or "float"). Builds of one class differ far less than builds of two (docs/regress.md,
// "Bands per build class"), so each class is checked against its own measured spread.
std::string build_class(const Provenance& provenance);

// How far builds of one class lie outside the baseline's tube, the largest over the builds
// named (build_id): what such a build needs to pass the measured class.
struct ClassSpread {
  double spread = 0.0;
  std::vector<std::string> builds;
};
// Per build class (build_class); a class with no entry was not measured.
using ClassSpreads = std::map<std::string, ClassSpread>;

// One figure over the sampled frames.
struct FigureSeries {
  std::string owner;   // a run's label, or "A vs B" for a pair of runs
  std::string figure;  // the name of one of kRegressRunFigures or kRegressPairFigures
                       // (core/scene.h); a baseline's old name is read as the name now
  std::string unit;
  std::vector<double> values;  // at RegressResult::frames, as far as the owner reached
  // How far other builds' values lie outside this build's tube (add_spread), per build
  // class; the measured class's band is made from the checked build's class.
  ClassSpreads spreads;
  std::string name() const { return owner + "/" + figure; }
};

struct RunResult {
  std::string label;
  std::string solver;
  std::string spec;     // the RunSpec in command-line form
  std::string status;   // "ok" or "failed"
  std::string failure;  // the failure line; "" when ok
  std::int64_t last_frame = 0;
  std::string final_state_sha256;    // of the last frame reached, positions and velocities
  std::vector<CompactFrame> states;  // a few frames and every picture's, for pictures only
};

// One stored picture: every run side by side at one frame, drawn from the runs' states as
// the baseline stores them (quantised, core/baseline_states.h), so that the same build
// redraws it pixel for pixel from the baseline's own states.
struct StoredPicture {
  std::int64_t frame = 0;
  std::string reason;  // why this frame: "mid-fall", "largest difference", "last frame"
  std::string file;    // "picture_<frame>.png"
  render::Image image;
  // Per build class, the fraction of pixels outside the channel tolerance in other builds
  // (add_spread); the measured picture check allows twice it.
  ClassSpreads spreads;
};

// What draws a measured result's runs at any of their frames (set by measure_scene, null
// in a baseline read back): the frames are shared with the runs, not copied.
struct PictureSource {
  std::shared_ptr<const Model> model;
  std::vector<std::string> labels;
  std::vector<FrameStore> positions;  // per run, [frame][vertex]
};

struct RegressResult {
  std::string scene;         // the scene file as given
  std::string scene_name;    // its stem: the baseline's directory name
  std::string scene_sha256;  // of the scene file's bytes
  Provenance provenance;
  RegressDef settings;        // with every_frames and state_every_frames resolved
  double frame_interval = 0;  // s
  std::size_t vertices = 0;
  std::vector<std::int64_t> frames;  // sampled frames: every_frames apart, and the last
  std::vector<RunResult> runs;
  std::vector<FigureSeries> series;
  std::vector<StoredPicture> pictures;  // in increasing frame order
  std::shared_ptr<const PictureSource> drawing;

  const FigureSeries* find(const std::string& name) const;
  const RunResult* find_run(const std::string& label) const;
  const StoredPicture* find_picture(std::int64_t frame) const;
  double time_of(std::int64_t frame) const { return static_cast<double>(frame) * frame_interval; }
};

// A scene measured for regress: the result, and the runs it came from (for pictures).
struct MeasuredScene {
  RegressResult result;
  std::shared_ptr<const Model> model;
  std::vector<SampledRun> runs;
};

struct MeasureOptions {
  int threads = 1;
  bool progress = false;
  SolverFactory factory;  // empty: make_solver (a test seam, compare/comparison/compare.h)
};

// Runs every RunSpec regress guards on the scene (regress_specs) and measures the figures. Throws
// BadInput for a scene that cannot be run.
MeasuredScene measure_scene(const std::string& scene_path, const MeasureOptions& options);
// The runs regress guards on a scene: compare.regress.runs, else compare.runs, else the
// default solvers.
std::vector<RunSpec> regress_specs(const SceneDef& scene);

// ---- pictures (baseline.cpp) ----

// A state as a baseline stores it: quantised in its box and decoded again.
std::vector<Vec3> as_stored(std::span<const Vec3> positions);

// The frames pictured and why, in increasing order (a frame chosen twice is pictured once,
// with both reasons). From the frames every build stores a state of (`state_frames`):
// "mid-fall", the last one before the first run's cloth has closed half of its initial gap
// to the nearest collider (else "mid-run", the one nearest half the run); "largest
// difference", the first of the largest `rms` of any pair (`rms` series by pair, at
// `frames`); and "last frame", `last`.
struct PictureFrame {
  std::int64_t frame;
  std::string reason;
};
std::vector<PictureFrame> choose_picture_frames(const Model& model, const FrameStore& first_run,
                                                const std::vector<std::int64_t>& state_frames,
                                                const std::vector<std::int64_t>& frames,
                                                const std::vector<const FigureSeries*>& rms,
                                                std::int64_t last);

// The smallest distance of a vertex to a sphere's or a plane's surface (+inf without
// colliders), m.
double collider_gap(const Model& model, std::span<const Vec3> positions);

// `result`'s runs side by side at `frame` as a stored picture is drawn (panels of
// result.settings' size), from the stored states of `result`'s runs, with `model`'s mesh
// and colliders; nullopt unless every run stores a state at `frame`.
std::optional<render::Image> picture_from_states(const RegressResult& result, std::int64_t frame,
                                                 const Model& model);
// The same from a measured result's runs (result.drawing), quantised as stored; nullopt
// without them or when a run ended before `frame`.
std::optional<render::Image> picture_of_runs(const RegressResult& result, std::int64_t frame);

// ---- the baseline on disk (baseline_file.cpp) ----

// The hex SHA-256 of a state: vertex count, frame, positions and velocities as
// little-endian IEEE doubles.
std::string state_sha256(std::int64_t frame, std::span<const Vec3> positions,
                         std::span<const Vec3> velocities);
std::string file_sha256(const std::filesystem::path& path);

// `label` with every character but letters, digits and - _ + = . written as '_': a name
// safe in a path (states files, failure pictures).
std::string file_name_of(const std::string& label);

// The file of a baseline's picture at `frame`: picture_FRAME.png.
std::string picture_file_name(std::int64_t frame);

// The widest picture a baseline holds, px: what read_png reads back.
inline constexpr int kMaxBaselinePictureWidth = 8192;

// The baseline directory of a scene: DIR/<scene name>.
std::filesystem::path baseline_dir(const std::filesystem::path& baselines,
                                   const std::string& scene_name);

// Writes baseline.json, states/<run>.bin and each picture's picture_<frame>.png into `dir`,
// replacing what was there as a whole (written beside it, then renamed into place).
void write_baseline(const std::filesystem::path& dir, const RegressResult& result);
// Reads a baseline written by write_baseline. Throws BadInput naming the file and the JSON
// path for anything malformed, oversized or inconsistent.
RegressResult read_baseline(const std::filesystem::path& dir);

// ---- spreads across builds (baseline.cpp) ----

// The measured spread: for every figure of `result` also in `other` (another build's
// result of the same scene), the spread of other's build class = max(itself, the largest
// distance of one of other's values outside the range of this build's values within the
// tube's time window around it): the band other needs to pass the measured class. Each
// picture's fraction of pixels outside the channel tolerance likewise, against other's
// picture of the same frame, else other's stored states at that frame redrawn with
// result.drawing's model (skipped when other has neither).
void add_spread(RegressResult& result, const RegressResult& other);
// Carries the spreads of an older baseline over to `result` (figure by figure and class by
// class), so that an update never narrows a band that was measured.
void keep_spread(RegressResult& result, const RegressResult& older);

// The spread a build of `build_class` is checked with: its class's, measured; none measured
// for it: 0 when it is the baseline's own class (a build is no spread from itself), else
// the widest of the classes measured (`measured` set false: a band borrowed, not measured).
double spread_for_class(const ClassSpreads& spreads, const std::string& build_class,
                        const std::string& baseline_class, bool* measured = nullptr);

}  // namespace clothcmp
