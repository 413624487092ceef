// What regress measures on one scene (the figures of every run and pair, the hashes and
// the picture), which build measured it, and the spreads measured across builds. The
// baseline's files are baseline_file.cpp's.
#include "compare/regress/baseline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "bullet_ref/bullet_ref.h"
#include "compare/draw/render.h"
#include "compare/figures/figures.h"
#include "compare/regress/image_diff.h"
#include "core/metrics.h"
#include "core/run_files.h"

#ifndef CLOTHCMP_BUILD_FLAGS
#define CLOTHCMP_BUILD_FLAGS "unknown"
#endif

namespace clothcmp {

namespace fs = std::filesystem;

namespace {

// Adds `build` to `builds` unless it is there already.
void add_build(std::vector<std::string>& builds, const std::string& build) {
  if (std::find(builds.begin(), builds.end(), build) == builds.end()) builds.push_back(build);
}

std::vector<std::int64_t> sampled_frames(std::int64_t last, int every) {
  std::vector<std::int64_t> frames;
  for (std::int64_t f = 0; f < last; f += every) frames.push_back(f);
  frames.push_back(last);
  return frames;
}

// A run figure of regress at one frame: the centre of mass's axes here (compare does not
// report them), every other one as compare's row computes it from the run's record.
double run_figure_value(FigureId id, const SampledRun& run, const Model& model, std::size_t frame) {
  const FrameSample& sample = run.record.samples[frame];
  if (id == FigureId::com_x || id == FigureId::com_y || id == FigureId::com_z) {
    const Vec3 com = centre_of_mass(model, run.positions[frame]);
    return id == FigureId::com_x ? com.x() : id == FigureId::com_y ? com.y() : com.z();
  }
  const RunFigure* row = find_run_figure(id);
  if (row == nullptr || row->source == RunSource::metrics) {
    throw std::logic_error("regress cannot compute the run figure " + std::string(figure(id).name));
  }
  const double initial_total = run.record.samples.front().energies.total();
  return row->value({sample.energies, initial_total, &sample.figures, nullptr}, 0);
}

double pair_figure_value(FigureId id, const PairMetrics& metrics) {
  const PairFigure* row = find_pair_figure(id);
  if (row == nullptr) {
    throw std::logic_error("regress cannot compute the pair figure " +
                           std::string(figure(id).name));
  }
  return row->value(metrics);
}

// Every run side by side at `frame`, one panel per state, the common camera of them all.
render::Image side_by_side_picture(const Model& model, const std::vector<std::string>& labels,
                                   const std::vector<std::vector<Vec3>>& states, std::int64_t frame,
                                   const RegressDef& settings, double frame_interval) {
  render::RenderOptions options;
  options.panel_width = settings.picture_width;
  options.panel_height = settings.picture_height;
  render::Renderer renderer(options);
  std::vector<render::Panel> panels;
  char time[32];
  std::snprintf(time, sizeof time, "   t = %.3f s", static_cast<double>(frame) * frame_interval);
  for (std::size_t i = 0; i < states.size(); ++i)
    panels.push_back({states[i], labels[i] + time, {}});
  return renderer.side_by_side(model, panels,
                               render::camera_for_panels(model, panels, renderer.options()));
}

// Adds a frame to those chosen, or its reason to the frame's when it is chosen already.
void add_picture_frame(std::vector<PictureFrame>& chosen, std::int64_t frame,
                       const std::string& reason) {
  for (PictureFrame& p : chosen) {
    if (p.frame == frame) {
      p.reason += " + " + reason;
      return;
    }
  }
  chosen.push_back({frame, reason});
}

// Chooses the pictured frames of a measured scene, adds them to every run's stored states
// and draws the pictures from those states as stored, so that the baseline redraws them.
void add_pictures(MeasuredScene& measured, std::int64_t last) {
  RegressResult& result = measured.result;
  std::vector<const FigureSeries*> rms;
  for (const FigureSeries& s : result.series) {
    if (s.figure == "rms" && s.owner.find(" vs ") != std::string::npos) rms.push_back(&s);
  }
  const std::vector<std::int64_t> state_frames =
      sampled_frames(last, result.settings.state_every_frames);
  const std::vector<PictureFrame> pictured = choose_picture_frames(
      *measured.model, measured.runs.front().positions, state_frames, result.frames, rms, last);
  auto source = std::make_shared<PictureSource>();
  source->model = measured.model;
  for (std::size_t i = 0; i < measured.runs.size(); ++i) {
    const SampledRun& run = measured.runs[i];
    source->labels.push_back(run.record.label);
    source->positions.push_back(run.positions);
    std::vector<CompactFrame>& states = result.runs[i].states;
    for (const PictureFrame& p : pictured) {
      const auto at = std::lower_bound(
          states.begin(), states.end(), p.frame,
          [](const CompactFrame& s, std::int64_t frame) { return s.frame < frame; });
      if (at != states.end() && at->frame == p.frame) continue;
      const auto x = run.positions[static_cast<std::size_t>(p.frame)];
      states.insert(at, {p.frame, std::vector<Vec3>(x.begin(), x.end())});
    }
    // The states as read back from the baseline, so that this result, checked as a
    // baseline, redraws its pictures as the file does.
    for (CompactFrame& s : states) s.positions = as_stored(s.positions);
  }
  result.drawing = source;
  for (const PictureFrame& p : pictured) {
    StoredPicture picture;
    picture.frame = p.frame;
    picture.reason = p.reason;
    picture.file = picture_file_name(p.frame);
    picture.image = *picture_of_runs(result, p.frame);
    result.pictures.push_back(std::move(picture));
  }
}

}  // namespace

const FigureSeries* RegressResult::find(const std::string& name) const {
  for (const FigureSeries& s : series) {
    if (s.name() == name) return &s;
  }
  return nullptr;
}

const RunResult* RegressResult::find_run(const std::string& label) const {
  for (const RunResult& r : runs) {
    if (r.label == label) return &r;
  }
  return nullptr;
}

const StoredPicture* RegressResult::find_picture(std::int64_t frame) const {
  for (const StoredPicture& p : pictures) {
    if (p.frame == frame) return &p;
  }
  return nullptr;
}

Provenance this_build() {
  Provenance p;
#if defined(__clang__)
  p.compiler = std::string("Clang ") + __clang_version__;
#elif defined(__GNUC__)
  p.compiler = std::string("GCC ") + __VERSION__;
#else
  p.compiler = "unknown";
#endif
  p.build = CLOTHCMP_BUILD_FLAGS;
  p.bullet_version = bullet_ref::bullet_version();
  p.bullet_precision = bullet_ref::uses_double_precision() ? "double" : "float";
  const std::array<std::string, 2>& renderer = render::renderer_identity();
  p.gl_renderer = renderer[0];
  p.gl_version = renderer[1];
  return p;
}

bool same_picture_build(const Provenance& a, const Provenance& b) {
  return build_id(a) == build_id(b) && !a.gl_renderer.empty() && a.gl_renderer == b.gl_renderer &&
         a.gl_version == b.gl_version;
}

std::vector<Vec3> as_stored(std::span<const Vec3> positions) {
  const std::vector<CompactFrame> one = {
      {0, std::vector<Vec3>(positions.begin(), positions.end())}};
  return decode_compact_states(encode_compact_states(one), positions.size(), "a state to store")
      .front()
      .positions;
}

double collider_gap(const Model& model, std::span<const Vec3> positions) {
  double gap = std::numeric_limits<double>::infinity();
  for (const Vec3& x : positions) {
    for (const SphereDef& s : model.spheres) gap = std::min(gap, (x - s.origin).norm() - s.radius);
    for (const PlaneDef& p : model.planes) gap = std::min(gap, (x - p.point).dot(p.normal));
  }
  return gap;
}

std::vector<PictureFrame> choose_picture_frames(const Model& model, const FrameStore& first_run,
                                                const std::vector<std::int64_t>& state_frames,
                                                const std::vector<std::int64_t>& frames,
                                                const std::vector<const FigureSeries*>& rms,
                                                std::int64_t last) {
  std::vector<PictureFrame> chosen;
  // Mid-fall: while the cloth is still more than half its first gap above the collider,
  // the oblique camera sees the collider beside and under it (a sphere, a plane's
  // floor); nearer, a cloth covers a sphere, and on a plane nothing shows how it fell.
  // From the stored-state frames, so that every build has a state there to compare.
  std::vector<std::int64_t> candidates;
  for (std::int64_t f : state_frames) {
    if (f <= last && static_cast<std::size_t>(f) < first_run.size()) candidates.push_back(f);
  }
  if (!candidates.empty()) {
    const double initial = collider_gap(model, first_run[static_cast<std::size_t>(candidates[0])]);
    std::optional<std::int64_t> mid_fall;
    if (std::isfinite(initial) && initial > 0.0) {
      for (std::size_t k = 1; k < candidates.size(); ++k) {
        if (collider_gap(model, first_run[static_cast<std::size_t>(candidates[k])]) <=
            0.5 * initial) {
          mid_fall = candidates[k - 1];
          break;
        }
      }
    }
    if (mid_fall) {
      add_picture_frame(chosen, *mid_fall, "mid-fall");
    } else {  // no collider, or a cloth that never falls halfway to it
      std::int64_t middle = candidates.front();
      for (std::int64_t f : candidates) {
        if (std::abs(2 * f - last) < std::abs(2 * middle - last)) middle = f;
      }
      add_picture_frame(chosen, middle, "mid-run");
    }
  }
  // The largest difference between runs, from the state frames too: a build whose own
  // largest difference falls elsewhere still stores its state there.
  double largest = -1.0;
  std::int64_t at = -1;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (frames[k] > last ||
        !std::binary_search(state_frames.begin(), state_frames.end(), frames[k])) {
      continue;
    }
    for (const FigureSeries* s : rms) {
      if (k < s->values.size() && std::isfinite(s->values[k]) && s->values[k] > largest) {
        largest = s->values[k];
        at = frames[k];
      }
    }
  }
  if (at >= 0) add_picture_frame(chosen, at, "largest difference");
  add_picture_frame(chosen, last, "last frame");
  std::sort(chosen.begin(), chosen.end(),
            [](const PictureFrame& a, const PictureFrame& b) { return a.frame < b.frame; });
  return chosen;
}

std::optional<render::Image> picture_from_states(const RegressResult& result, std::int64_t frame,
                                                 const Model& model) {
  std::vector<std::string> labels;
  std::vector<std::vector<Vec3>> states;
  for (const RunResult& run : result.runs) {
    const auto state = std::find_if(run.states.begin(), run.states.end(),
                                    [frame](const CompactFrame& s) { return s.frame == frame; });
    if (state == run.states.end() ||
        state->positions.size() != static_cast<std::size_t>(model.vertex_count())) {
      return std::nullopt;
    }
    labels.push_back(run.label);
    states.push_back(state->positions);
  }
  if (states.empty()) return std::nullopt;
  return side_by_side_picture(model, labels, states, frame, result.settings, result.frame_interval);
}

std::optional<render::Image> picture_of_runs(const RegressResult& result, std::int64_t frame) {
  const PictureSource* source = result.drawing.get();
  if (source == nullptr || source->positions.empty() || frame < 0) return std::nullopt;
  std::vector<std::vector<Vec3>> states;
  for (const FrameStore& run : source->positions) {
    if (static_cast<std::size_t>(frame) >= run.size()) return std::nullopt;
    states.push_back(as_stored(run[static_cast<std::size_t>(frame)]));
  }
  return side_by_side_picture(*source->model, source->labels, states, frame, result.settings,
                              result.frame_interval);
}

std::string build_class(const Provenance& p) { return p.bullet_precision; }

double spread_for_class(const ClassSpreads& spreads, const std::string& build_class,
                        const std::string& baseline_class, bool* measured) {
  const auto own = spreads.find(build_class);
  if (measured != nullptr) *measured = own != spreads.end() || build_class == baseline_class;
  if (own != spreads.end()) return own->second.spread;
  if (build_class == baseline_class) return 0.0;
  double widest = 0.0;
  for (const auto& entry : spreads) widest = std::max(widest, entry.second.spread);
  return widest;
}

std::string build_id(const Provenance& p) {
  return p.compiler + "; " + p.build + "; Bullet " + std::to_string(p.bullet_version) + " " +
         p.bullet_precision;
}

std::vector<RunSpec> regress_specs(const SceneDef& scene) {
  if (!scene.compare.regress.runs.empty()) return scene.compare.regress.runs;
  if (!scene.compare.runs.empty()) return scene.compare.runs;
  return default_runs("regress's default runs");
}

MeasuredScene measure_scene(const std::string& scene_path, const MeasureOptions& options) {
  const SceneDef scene = load_scene(scene_path);
  const std::vector<PreparedRun> prepared = prepare_runs(regress_specs(scene), scene);
  check_comparable(prepared);

  MeasuredScene measured;
  measured.model = std::make_shared<const Model>(build_model(scene));
  const Model& model = *measured.model;
  measured.runs = run_solvers(prepared, options.threads, options.progress, options.factory);
  const std::vector<PairSeries> pairs = compare_runs(model, measured.runs, options.threads);

  RegressResult& result = measured.result;
  result.scene = scene_path;
  result.scene_name = fs::path(scene_path).stem().string();
  result.scene_sha256 = file_sha256(scene_path);
  result.provenance = this_build();
  result.settings = scene.compare.regress;
  const std::int64_t last = scene.frame_count();
  RegressDef& settings = result.settings;
  if (settings.every_frames == 0)
    settings.every_frames = static_cast<int>(std::max<std::int64_t>(1, (last + 99) / 100));
  if (settings.state_every_frames == 0) {
    // About 30 states: a failure picture is drawn at the last one at or before the first
    // frame out of band, so at most a thirtieth of the run before it (docs/regress.md).
    settings.state_every_frames = static_cast<int>(std::max<std::int64_t>(1, (last + 29) / 30));
  }
  if (settings.short_horizon == 0.0) settings.short_horizon = 0.5 * scene.simulation.duration;
  result.frame_interval = scene.frame_interval();
  result.vertices = model.initial_positions.size();
  result.frames = sampled_frames(last, settings.every_frames);

  std::int64_t picture_frame = last;
  for (const SampledRun& run : measured.runs) {
    RunResult r;
    r.label = run.record.label;
    r.solver = run.record.solver;
    r.spec = run.record.spec;
    r.status = run.record.failure.failed ? "failed" : "ok";
    r.failure = run.record.failure.failed ? failure_line(run.record) : "";
    r.last_frame = static_cast<std::int64_t>(run.positions.size()) - 1;
    picture_frame = std::min(picture_frame, r.last_frame);
    const auto end = static_cast<std::size_t>(r.last_frame);
    r.final_state_sha256 = state_sha256(r.last_frame, run.positions[end], run.velocities[end]);
    for (std::int64_t f : sampled_frames(r.last_frame, settings.state_every_frames)) {
      const auto& x = run.positions[static_cast<std::size_t>(f)];
      r.states.push_back({f, std::vector<Vec3>(x.begin(), x.end())});
    }
    const Model& run_model = run.model ? *run.model : model;
    for (const FigureId id : kRegressRunFigures) {
      FigureSeries s{
          r.label, std::string(figure(id).name), std::string(figure(id).unit.si), {}, {}};
      for (std::int64_t f : result.frames) {
        if (f > r.last_frame) break;
        s.values.push_back(run_figure_value(id, run, run_model, static_cast<std::size_t>(f)));
      }
      result.series.push_back(std::move(s));
    }
    result.runs.push_back(std::move(r));
  }
  for (const PairSeries& pair : pairs) {
    for (const FigureId id : kRegressPairFigures) {
      FigureSeries s{pair.a + " vs " + pair.b,
                     std::string(figure(id).name),
                     std::string(figure(id).unit.si),
                     {},
                     {}};
      std::size_t k = 0;
      for (std::int64_t f : result.frames) {
        while (k < pair.frames.size() && pair.frames[k] < f) ++k;
        if (k == pair.frames.size() || pair.frames[k] != f) break;
        s.values.push_back(pair_figure_value(id, pair.metrics[k]));
      }
      result.series.push_back(std::move(s));
    }
  }
  if (static_cast<long long>(settings.picture_width) *
          static_cast<long long>(measured.runs.size()) >
      kMaxBaselinePictureWidth - 100) {
    throw BadInput(scene_path + ": /compare/regress/picture_width: expected at most " +
                   std::to_string((kMaxBaselinePictureWidth - 100) / measured.runs.size()) +
                   " px for " + std::to_string(measured.runs.size()) + " runs side by side, got " +
                   std::to_string(settings.picture_width));
  }
  add_pictures(measured, picture_frame);
  return measured;
}

void add_spread(RegressResult& result, const RegressResult& other) {
  if (other.frames != result.frames) {
    throw BadInput(other.scene_name +
                   ": the other build's result samples other frames than "
                   "this one (different regress settings?); measure both with the same scene");
  }
  const std::string other_build = build_id(other.provenance);
  if (other_build == build_id(result.provenance)) return;  // no spread between a build and itself
  const std::string other_class = build_class(other.provenance);
  for (FigureSeries& s : result.series) {
    const FigureSeries* o = other.find(s.name());
    if (o == nullptr) continue;
    // The band the other build needs to pass the tube of the measured class: how far each
    // of its values lies outside this build's values within the tube's time window. A
    // contact that comes a frame earlier there is the tube's to absorb, not the band's.
    const double window = result.settings.time_tolerance_frames * result.frame_interval;
    const std::size_t n = std::min(s.values.size(), o->values.size());
    ClassSpread& spread = s.spreads[other_class];
    for (std::size_t k = 0; k < n; ++k) {
      const double b = o->values[k];
      const double t = result.time_of(result.frames[k]);
      // This build's curve (piecewise linear, as the tube reads it) over [t - window,
      // t + window]: its samples inside and its values at the two ends.
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      bool nan_here = false;
      const auto take = [&](double v) {
        nan_here |= std::isnan(v);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      };
      for (std::size_t m = 0; m < s.values.size(); ++m) {
        const double tm = result.time_of(result.frames[m]);
        if (std::abs(tm - t) <= window + 1e-12) take(s.values[m]);
        if (m + 1 < s.values.size()) {
          const double tn = result.time_of(result.frames[m + 1]);
          for (const double end : {t - window, t + window}) {
            if (end > tm && end < tn) {
              const double w = (end - tm) / (tn - tm);
              take(s.values[m] + w * (s.values[m + 1] - s.values[m]));
            }
          }
        }
      }
      if (std::isnan(b) && nan_here) continue;
      const double d = std::max({0.0, b - hi, lo - b});
      // A figure one build cannot compute is no spread to widen a band by.
      if (std::isfinite(d)) spread.spread = std::max(spread.spread, d);
    }
    add_build(spread.builds, other_build);
  }
  for (StoredPicture& picture : result.pictures) {
    // Other's picture of this frame, else other's states there drawn as this build draws
    // them (its own largest difference may fall on another frame).
    std::optional<render::Image> theirs;
    if (const StoredPicture* same = other.find_picture(picture.frame)) {
      theirs = same->image;
    } else if (result.drawing) {
      theirs = picture_from_states(other, picture.frame, *result.drawing->model);
    }
    if (!theirs || theirs->width != picture.image.width || theirs->height != picture.image.height) {
      continue;
    }
    const ImageDiff diff =
        diff_images(*theirs, picture.image, result.settings.picture_channel_tolerance);
    ClassSpread& spread = picture.spreads[other_class];
    if (diff.pixels > 0) {
      spread.spread = std::max(spread.spread, static_cast<double>(diff.pixels_outside) /
                                                  static_cast<double>(diff.pixels));
    }
    add_build(spread.builds, other_build);
  }
}

namespace {

void keep_spreads(ClassSpreads& spreads, const ClassSpreads& older) {
  for (const auto& [name, old] : older) {
    ClassSpread& spread = spreads[name];
    spread.spread = std::max(spread.spread, old.spread);
    for (const std::string& b : old.builds) add_build(spread.builds, b);
  }
}

}  // namespace

void keep_spread(RegressResult& result, const RegressResult& older) {
  for (FigureSeries& s : result.series) {
    const FigureSeries* o = older.find(s.name());
    if (o != nullptr) keep_spreads(s.spreads, o->spreads);
  }
  // A picture keeps the spread of the older one of its frame, else of its reason (the
  // frame of the largest difference may move with a change).
  for (StoredPicture& picture : result.pictures) {
    const StoredPicture* o = older.find_picture(picture.frame);
    for (const StoredPicture& candidate : older.pictures) {
      if (o == nullptr && candidate.reason == picture.reason) o = &candidate;
    }
    if (o == nullptr) continue;
    keep_spreads(picture.spreads, o->spreads);
  }
}

}  // namespace clothcmp
