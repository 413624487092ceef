// What regress measures on one scene (the figures of every run and pair, the hashes and
// the picture), which build measured it, and the spreads measured across builds. The
// baseline's files are baseline_file.cpp's.
#include "compare/regress/baseline.h"

#include <algorithm>
#include <cmath>
#include <limits>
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

render::Image side_by_side_picture(const Model& model, const std::vector<SampledRun>& runs,
                                   std::int64_t frame, const RegressDef& settings,
                                   double frame_interval) {
  render::RenderOptions options;
  options.panel_width = settings.picture_width;
  options.panel_height = settings.picture_height;
  render::Renderer renderer(options);
  std::vector<render::Panel> panels;
  char time[32];
  std::snprintf(time, sizeof time, "   t = %.3f s", static_cast<double>(frame) * frame_interval);
  for (const SampledRun& run : runs) {
    panels.push_back({run.positions[static_cast<std::size_t>(frame)], run.record.label + time, {}});
  }
  return renderer.side_by_side(model, panels,
                               render::camera_for_panels(model, panels, renderer.options()));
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
  return p;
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
    settings.state_every_frames = static_cast<int>(std::max<std::int64_t>(1, (last + 9) / 10));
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
          r.label, std::string(figure(id).name), std::string(figure(id).unit.si), {}, 0.0, {}};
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
                     0.0,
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
  result.picture_frame = picture_frame;
  if (static_cast<long long>(settings.picture_width) *
          static_cast<long long>(measured.runs.size()) >
      kMaxBaselinePictureWidth - 100) {
    throw BadInput(scene_path + ": /compare/regress/picture_width: expected at most " +
                   std::to_string((kMaxBaselinePictureWidth - 100) / measured.runs.size()) +
                   " px for " + std::to_string(measured.runs.size()) + " runs side by side, got " +
                   std::to_string(settings.picture_width));
  }
  result.picture =
      side_by_side_picture(model, measured.runs, picture_frame, settings, result.frame_interval);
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
  for (FigureSeries& s : result.series) {
    const FigureSeries* o = other.find(s.name());
    if (o == nullptr) continue;
    // The band the other build needs to pass the tube of the measured class: how far each
    // of its values lies outside this build's values within the tube's time window. A
    // contact that comes a frame earlier there is the tube's to absorb, not the band's.
    const double window = result.settings.time_tolerance_frames * result.frame_interval;
    const std::size_t n = std::min(s.values.size(), o->values.size());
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
      if (std::isfinite(d)) s.spread = std::max(s.spread, d);
    }
    add_build(s.spread_builds, other_build);
  }
  if (other.picture.width == result.picture.width &&
      other.picture.height == result.picture.height) {
    const ImageDiff diff =
        diff_images(other.picture, result.picture, result.settings.picture_channel_tolerance);
    if (diff.pixels > 0) {
      result.picture_spread =
          std::max(result.picture_spread,
                   static_cast<double>(diff.pixels_outside) / static_cast<double>(diff.pixels));
    }
    add_build(result.picture_spread_builds, other_build);
  }
}

void keep_spread(RegressResult& result, const RegressResult& older) {
  for (FigureSeries& s : result.series) {
    const FigureSeries* o = older.find(s.name());
    if (o == nullptr) continue;
    s.spread = std::max(s.spread, o->spread);
    for (const std::string& b : o->spread_builds) add_build(s.spread_builds, b);
  }
  result.picture_spread = std::max(result.picture_spread, older.picture_spread);
  for (const std::string& b : older.picture_spread_builds)
    add_build(result.picture_spread_builds, b);
}

}  // namespace clothcmp
