#pragma once
// What `clothcmp regress` measures on one scene, and the baseline it keeps of it
// (tests/baselines/<scene name>/, docs/regress.md): per RunSpec of the scene's compare
// section the figures every k-th frame, a hash of the exact final state and a few compact
// states for pictures; per pair of runs the cross-solver distances; the side-by-side
// picture of the last frame; which build made it. A baseline read back is untrusted input.
#include <cstdint>
#include <filesystem>
#include <memory>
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
};
// This binary's compiler, flags and Bullet; commit and date left empty.
Provenance this_build();
std::string build_id(const Provenance& provenance);

// One figure over the sampled frames.
struct FigureSeries {
  std::string owner;   // a run's label, or "A vs B" for a pair of runs
  std::string figure;  // the name of one of kRegressRunFigures or kRegressPairFigures
                       // (core/scene.h); a baseline's old name is read as the name now
  std::string unit;
  std::vector<double> values;  // at RegressResult::frames, as far as the owner reached
  // How far another build's values lie outside this build's tube (add_spread), the
  // largest over the builds named (build_id); the measured class's band is made from it.
  double spread = 0.0;
  std::vector<std::string> spread_builds;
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
  std::vector<CompactFrame> states;  // a few frames, for pictures only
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
  std::int64_t picture_frame = 0;
  render::Image picture;        // every run side by side at picture_frame
  double picture_spread = 0.0;  // fraction of pixels outside the channel tolerance across builds
  std::vector<std::string> picture_spread_builds;

  const FigureSeries* find(const std::string& name) const;
  const RunResult* find_run(const std::string& label) const;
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

// ---- the baseline on disk (baseline_file.cpp) ----

// The hex SHA-256 of a state: vertex count, frame, positions and velocities as
// little-endian IEEE doubles.
std::string state_sha256(std::int64_t frame, std::span<const Vec3> positions,
                         std::span<const Vec3> velocities);
std::string file_sha256(const std::filesystem::path& path);

// `label` with every character but letters, digits and - _ + = . written as '_': a name
// safe in a path (states files, failure pictures).
std::string file_name_of(const std::string& label);

// The widest picture a baseline holds, px: what read_png reads back.
inline constexpr int kMaxBaselinePictureWidth = 8192;

// The baseline directory of a scene: DIR/<scene name>.
std::filesystem::path baseline_dir(const std::filesystem::path& baselines,
                                   const std::string& scene_name);

// Writes baseline.json, states/<run>.bin and last_frame.png into `dir`, replacing what
// was there as a whole (written beside it, then renamed into place).
void write_baseline(const std::filesystem::path& dir, const RegressResult& result);
// Reads a baseline written by write_baseline. Throws BadInput naming the file and the JSON
// path for anything malformed, oversized or inconsistent.
RegressResult read_baseline(const std::filesystem::path& dir);

// ---- spreads across builds (baseline.cpp) ----

// The measured spread: for every figure of `result` also in `other` (another build's
// result of the same scene), spread = max(spread, the largest distance of one of other's
// values outside the range of this build's values within the tube's time window around
// it): the band other needs to pass the measured class. The picture's fraction of pixels
// outside the channel tolerance likewise.
void add_spread(RegressResult& result, const RegressResult& other);
// Carries the spreads of an older baseline over to `result` (figure by figure), so that an
// update never narrows a band that was measured.
void keep_spread(RegressResult& result, const RegressResult& older);

}  // namespace clothcmp
