#include "compare/regress/regress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <optional>
#include <set>

#include "compare/draw/html.h"
#include "compare/regress/directory_swap.h"
#include "compare/regress/failure_report.h"
#include "compare/regress/image_diff.h"
#include "compare/regress/work_tree_commit.h"
#include "compare/run/resources.h"
#include "compare/run/solvers.h"
#include "core/run_files.h"
#include "core/text.h"
#include "core/tube.h"

namespace clothcmp {

namespace fs = std::filesystem;

namespace {

std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

std::string with_unit(double value, const std::string& unit) {
  return number_text(value) + (unit.empty() || unit == "1" ? "" : " " + unit);
}

double scale_of(const std::vector<double>& values) {
  double scale = 0.0;
  for (double v : values) {
    if (std::isfinite(v)) scale = std::max(scale, std::abs(v));
  }
  return scale;
}

Series series_of(const FigureSeries& s, const RegressResult& result, double horizon) {
  Series out;
  for (std::size_t k = 0; k < s.values.size() && k < result.frames.size(); ++k) {
    const double t = result.time_of(result.frames[k]);
    if (t > horizon + 1e-12) break;
    out.times.push_back(t);
    out.values.push_back(s.values[k]);
  }
  return out;
}

// A tube check's outcome as a FigureCheck.
FigureCheck tube_check(const RegressResult& baseline, const RegressResult& now,
                       const FigureSeries& expected, const FigureSeries* got,
                       ToleranceClass tolerance, double horizon, const TubeTolerance& band) {
  FigureCheck c;
  c.scene = now.scene_name;
  c.owner = expected.owner;
  c.figure = expected.figure;
  c.tolerance = tolerance;
  c.unit = expected.unit;
  if (got == nullptr) {
    c.pass = false;
    c.detail = "the figure is not measured now";
    return c;
  }
  const Series current = series_of(*got, now, horizon);
  const TubeResult tube = compare_in_tube(series_of(expected, baseline, horizon), current, band);
  c.pass = tube.pass;
  if (tube.pass) {
    c.detail = "within " + with_unit(tube.value_tolerance, c.unit);
    return c;
  }
  // A run that ends early is out of band where it ends.
  const std::size_t reached = std::min(got->values.size(), now.frames.size());
  c.frame = reached == 0 ? -1 : now.frames[std::min(tube.first_index, reached - 1)];
  c.time = c.frame < 0 ? tube.first_time : now.time_of(c.frame);
  c.expected = tube.expected;
  c.got = tube.got;
  if (tube.first_index >= reached && reached > 0) {  // ended early: its last value, there
    c.got = got->values[reached - 1];
  }
  c.lower = tube.lower;
  c.upper = tube.upper;
  c.detail = tube.reason + "; " + std::to_string(tube.samples_outside) + " of " +
             std::to_string(got->values.size()) + " samples outside";
  c.reason = tube.reason;
  c.samples_outside = tube.samples_outside;
  c.samples = current.times.size();
  c.band_half_width = tube.value_tolerance;
  c.worst_distance = tube.worst_distance;
  if (tube.worst_index < reached) {
    c.worst_frame = now.frames[tube.worst_index];
  }
  return c;
}

// What the reader of a check should know: another build made the baseline, the scene or
// its mesh changed since.
std::vector<std::string> baseline_notes(const RegressResult& baseline, const RegressResult& now) {
  std::vector<std::string> notes;
  // First: it explains every failure after it.
  if (baseline.scene_sha256 != now.scene_sha256) notes.push_back(kSceneChangedNote);
  if (build_id(baseline.provenance) != build_id(now.provenance)) {
    notes.push_back("the baseline was made by another build (" + build_id(baseline.provenance) +
                    "; this is " + build_id(now.provenance) +
                    "): exact and tight hold only within one build; --tolerance measured "
                    "checks what holds across builds");
  }
  if (baseline.vertices != now.vertices) {
    notes.push_back("the baseline has " + std::to_string(baseline.vertices) +
                    " vertices, the scene now " + std::to_string(now.vertices));
  }
  return notes;
}

// Adds a check to `out`, unchecked when its class is report-only or stricter than
// `strictest`.
void add_check(SceneCheck& out, FigureCheck c, ToleranceClass strictest) {
  if (c.tolerance == ToleranceClass::report_only) {
    c.checked = false;
  } else if (static_cast<int>(c.tolerance) < static_cast<int>(strictest)) {
    c.checked = false;
    c.detail += std::string(c.detail.empty() ? "" : "; ") + "not checked at --tolerance " +
                tolerance_class_name(strictest);
  }
  out.checks.push_back(std::move(c));
}

// An undecided check of a figure of a whole run (status, final_state, picture), at its
// class.
FigureCheck whole_run_check(const RegressResult& now, const std::string& owner,
                            const std::string& figure) {
  FigureCheck c;
  c.scene = now.scene_name;
  c.owner = owner;
  c.figure = figure;
  c.tolerance = figure_class(now.settings, owner, figure);
  return c;
}

// A baseline run's status now: the same, or where the run now stops (`got` null: the
// scene no longer runs it).
FigureCheck status_check(const RegressResult& now, const RunResult& expected,
                         const RunResult* got) {
  FigureCheck status = whole_run_check(now, expected.label, "status");
  status.pass = got != nullptr && got->status == expected.status;
  status.detail = got == nullptr ? "the scene no longer runs " + expected.label
                  : status.pass  ? got->status
                                 : "expected " + expected.status + ", got " + got->status +
                                      (got->failure.empty() ? "" : " (" + got->failure + ")");
  if (got != nullptr && got->status != expected.status) {
    status.frame = got->last_frame;
    status.time = now.time_of(got->last_frame);
  }
  return status;
}

// The hash of a run's last state against the baseline's, which only a build of the same
// Bullet precision can match.
FigureCheck final_state_check(const RegressResult& baseline, const RegressResult& now,
                              const RunResult& expected, const RunResult& got) {
  FigureCheck hash = whole_run_check(now, expected.label, "final_state");
  hash.frame = got.last_frame;
  hash.time = now.time_of(got.last_frame);
  if (now.provenance.bullet_precision != baseline.provenance.bullet_precision) {
    hash.pass = false;
    hash.detail = "the baseline holds the hash of a " + baseline.provenance.bullet_precision +
                  " build only; this build is " + now.provenance.bullet_precision;
    return hash;
  }
  hash.pass = got.final_state_sha256 == expected.final_state_sha256 &&
              got.last_frame == expected.last_frame;
  hash.detail = hash.pass ? "SHA-256 " + got.final_state_sha256.substr(0, 12) + " equal"
                          : "SHA-256 of frame " + std::to_string(got.last_frame) + " " +
                                got.final_state_sha256.substr(0, 12) + ", expected frame " +
                                std::to_string(expected.last_frame) + " " +
                                expected.final_state_sha256.substr(0, 12);
  return hash;
}

// Where the band's spread comes from, for a check's detail.
std::string spread_origin(const ClassSpreads& spreads, const std::string& now_class,
                          bool class_measured) {
  if (!class_measured) {
    return "no spread measured for " + now_class + " builds: the band is the widest class's";
  }
  const auto own = spreads.find(now_class);
  const std::size_t builds = own == spreads.end() ? 0 : own->second.builds.size();
  return "band from the spread of " + now_class + " builds, measured against " +
         std::to_string(builds) + " other build" + (builds == 1 ? "" : "s");
}

// One baseline series against now, by its class: exact (every sample equal over the whole
// run), or tight (relative to its scale, over the short horizon) and measured (the band of
// measured_band, time_tolerance_frames frames in time); a report-only figure as measured,
// unchecked.
std::vector<FigureCheck> series_checks(const RegressResult& baseline, const RegressResult& now,
                                       const FigureSeries& expected) {
  const RegressDef& settings = now.settings;
  const FigureSeries* got = now.find(expected.name());
  const ToleranceClass tolerance = figure_class(settings, expected.owner, expected.figure);
  const double full = std::numeric_limits<double>::infinity();
  if (tolerance == ToleranceClass::exact) {
    return {tube_check(baseline, now, expected, got, tolerance, full, TubeTolerance{})};
  }
  std::vector<FigureCheck> checks;
  if (tolerance == ToleranceClass::tight) {
    // Relative to the figure's scale over the whole run, not over the horizon: an energy
    // that is 1e-30 J before contact is rounding, not a scale.
    checks.push_back(
        tube_check(baseline, now, expected, got, ToleranceClass::tight, settings.short_horizon,
                   TubeTolerance{settings.tight_relative * scale_of(expected.values), 0.0, 0.0}));
  }
  const double frame_time = settings.time_tolerance_frames * now.frame_interval;
  const std::string now_class = build_class(now.provenance);
  bool class_measured = true;
  const double spread = spread_for_class(expected.spreads, now_class,
                                         build_class(baseline.provenance), &class_measured);
  FigureCheck measured =
      tube_check(baseline, now, expected, got,
                 tolerance == ToleranceClass::report_only ? tolerance : ToleranceClass::measured,
                 full, TubeTolerance{measured_band(expected, settings, spread), 0.0, frame_time});
  measured.detail += "; " + spread_origin(expected.spreads, now_class, class_measured);
  checks.push_back(std::move(measured));
  return checks;
}

// A stored picture's name in a check's detail: its file and why that frame.
std::string picture_name(const StoredPicture& picture) {
  return picture.file + " (" + picture.reason + ")";
}

// Across builds: the runs drawn now at a stored picture's frame (from their states quantised
// as stored) against it, at the same size, with at most max(2 x its spread,
// picture_max_outside) of the pixels outside the channel tolerance.
FigureCheck picture_check(const RegressResult& baseline, const StoredPicture& expected,
                          const RegressResult& now) {
  const RegressDef& settings = now.settings;
  FigureCheck picture = whole_run_check(now, "all runs", "picture");
  picture.frame = expected.frame;
  picture.time = baseline.time_of(expected.frame);
  std::optional<render::Image> drawn;
  if (const StoredPicture* same = now.find_picture(expected.frame)) {
    drawn = same->image;
  } else {
    drawn = picture_of_runs(now, expected.frame);
  }
  if (!drawn) {
    picture.pass = false;
    picture.detail =
        picture_name(expected) + ": a run now ends before frame " + std::to_string(expected.frame);
    return picture;
  }
  const ImageDiff diff = diff_images(expected.image, *drawn, settings.picture_channel_tolerance);
  const double spread = spread_for_class(expected.spreads, build_class(now.provenance),
                                         build_class(baseline.provenance));
  const double allowed = std::max(2.0 * spread, settings.picture_max_outside);
  const double outside = !diff.same_size   ? 1.0
                         : diff.pixels > 0 ? static_cast<double>(diff.pixels_outside) /
                                                 static_cast<double>(diff.pixels)
                                           : 0.0;
  picture.expected = 0.0;
  picture.got = outside;
  picture.upper = allowed;
  picture.unit = "of the pixels";
  picture.pass = diff.same_size && outside <= allowed;
  picture.detail =
      picture_name(expected) + ": " +
      (!diff.same_size
           ? "the picture is " + std::to_string(drawn->width) + "x" +
                 std::to_string(drawn->height) + ", expected " +
                 std::to_string(expected.image.width) + "x" + std::to_string(expected.image.height)
           : std::to_string(diff.pixels_outside) + " pixels differ by more than " +
                 std::to_string(settings.picture_channel_tolerance) +
                 " in a channel (largest difference " +
                 std::to_string(diff.max_channel_difference) + "), allowed " +
                 number_text(allowed * 100.0) + " %");
  return picture;
}

// In the same build: the baseline's own stored states redrawn now must give its stored
// picture pixel for pixel, so that any change of the renderer (or of how a state is drawn)
// fails. Another build or renderer is not held to it: another GL implementation, or another
// compiler's rounding in the camera, moves pixels along every edge.
FigureCheck render_check(const RegressResult& baseline, const StoredPicture& expected,
                         const RegressResult& now) {
  FigureCheck render = whole_run_check(now, "all runs", "render");
  render.frame = expected.frame;
  render.time = baseline.time_of(expected.frame);
  render.unit = "pixels";
  const Provenance& a = baseline.provenance;
  const Provenance& b = now.provenance;
  if (!same_picture_build(a, b)) {
    render.checked = false;
    render.detail = picture_name(expected) +
                    ": not checked: the baseline was drawn by another build or renderer (" +
                    (a.gl_renderer.empty() ? "renderer not recorded" : a.gl_renderer) +
                    "; this is " + b.gl_renderer +
                    "): pixel for pixel holds within one build; the picture check holds across";
    return render;
  }
  if (!now.drawing) {
    render.checked = false;
    render.detail = picture_name(expected) + ": not checked: no model to redraw it with";
    return render;
  }
  const std::optional<render::Image> redrawn =
      picture_from_states(baseline, expected.frame, *now.drawing->model);
  if (!redrawn) {
    render.pass = false;
    render.detail = picture_name(expected) +
                    ": the baseline stores no state of every run at frame " +
                    std::to_string(expected.frame) + " of " + std::to_string(now.vertices) +
                    " vertices to redraw it from";
    return render;
  }
  const ImageDiff diff = diff_images(expected.image, *redrawn, 0);
  render.expected = 0.0;
  render.got = static_cast<double>(diff.pixels_outside);
  render.pass = diff.same_size && diff.pixels_outside == 0;
  render.detail =
      picture_name(expected) + " redrawn from the baseline's states: " +
      (render.pass
           ? std::string("pixel for pixel equal")
           : std::to_string(diff.pixels_outside) + " of " + std::to_string(diff.pixels) +
                 " pixels differ (largest channel difference " +
                 std::to_string(diff.max_channel_difference) + ", first at x " +
                 std::to_string(diff.first_x) + ", y " + std::to_string(diff.first_y) + ")");
  return render;
}

}  // namespace

double FigureCheck::deviation_in_bands() const {
  // Positive / 0 is +inf: any excess over a zero band is infinitely many bands.
  return worst_distance == 0.0 ? 0.0 : worst_distance / band_half_width;
}

std::size_t SceneCheck::failures() const {
  return static_cast<std::size_t>(
      std::count_if(checks.begin(), checks.end(), [](const FigureCheck& c) { return c.failed(); }));
}

ToleranceClass figure_class(const RegressDef& settings, const std::string& owner,
                            const std::string& figure) {
  const std::string own = owner + "/" + figure;
  for (const auto& [key, tolerance] : settings.classes) {
    if (key == own) return tolerance;
  }
  for (const auto& [key, tolerance] : settings.classes) {
    if (key == figure) return tolerance;
  }
  if (figure == "final_state" || figure == "render") return ToleranceClass::exact;
  if (figure == "picture" || figure == "status") return ToleranceClass::measured;
  return ToleranceClass::tight;
}

double measured_band(const FigureSeries& baseline, const RegressDef& settings, double spread) {
  // Twice the spread: one pair of builds is one sample of how far builds drift apart.
  return std::max(2.0 * spread, settings.tight_relative * scale_of(baseline.values));
}

SceneCheck check_against_baseline(const RegressResult& baseline, const RegressResult& now,
                                  ToleranceClass strictest) {
  SceneCheck out;
  out.scene = now.scene_name;
  out.notes = baseline_notes(baseline, now);
  for (const RunResult& expected : baseline.runs) {
    const RunResult* got = now.find_run(expected.label);
    add_check(out, status_check(now, expected, got), strictest);
    if (got != nullptr) add_check(out, final_state_check(baseline, now, expected, *got), strictest);
  }
  for (const RunResult& extra : now.runs) {
    if (baseline.find_run(extra.label) != nullptr) continue;
    FigureCheck c = whole_run_check(now, extra.label, "status");
    c.pass = false;
    c.detail = "the baseline has no run " + extra.label + " (update it to record one)";
    add_check(out, std::move(c), strictest);
  }
  for (const FigureSeries& expected : baseline.series) {
    for (FigureCheck& c : series_checks(baseline, now, expected)) {
      add_check(out, std::move(c), strictest);
    }
  }
  for (const StoredPicture& picture : baseline.pictures) {
    add_check(out, picture_check(baseline, picture, now), strictest);
    add_check(out, render_check(baseline, picture, now), strictest);
  }
  return out;
}

std::vector<std::string> failure_lines(const SceneCheck& check) {
  std::vector<std::string> lines;
  for (const FigureCheck& c : check.checks) {
    if (!c.failed()) continue;
    std::string line = check.scene + ": " + c.owner + ": " + c.figure + " [" +
                       tolerance_class_name(c.tolerance) + "]";
    if (c.frame >= 0) {
      char at[64];
      std::snprintf(at, sizeof at, " at frame %lld (t = %.3f s)", static_cast<long long>(c.frame),
                    c.time);
      line += at;
    }
    const bool banded = c.figure != "status" && c.figure != "final_state";
    if (banded && c.figure != "picture" && std::isfinite(c.lower)) {
      line += ": expected " + with_unit(c.expected, c.unit) + ", got " + with_unit(c.got, c.unit) +
              ", band [" + number_text(c.lower) + ", " + number_text(c.upper) + "]";
    }
    lines.push_back(line + ": " + c.detail);
  }
  return lines;
}

namespace {

// Whether two baselines measured the same spreads, class by class (the builds named aside).
bool same_spreads(const ClassSpreads& a, const ClassSpreads& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const auto& x, const auto& y) {
    return x.first == y.first && x.second.spread == y.second.spread;
  });
}

// "double 0 m, float 0.0021 m", or "none" when no class was measured.
std::string spread_text(const ClassSpreads& spreads, const std::string& unit) {
  std::string text;
  for (const auto& [name, spread] : spreads) {
    text += (text.empty() ? "" : ", ") + name + " " + with_unit(spread.spread, unit);
  }
  return text.empty() ? "none" : text;
}

// How far a figure moved between two baselines: the largest difference of its values over
// the common samples (+inf where one is not finite and the other differs), and at which.
struct Movement {
  double largest = 0.0;
  std::size_t at = 0;  // the sample
};
Movement largest_movement(const FigureSeries& older, const FigureSeries& newer,
                          std::size_t frames) {
  Movement m;
  const std::size_t n = std::min({newer.values.size(), older.values.size(), frames});
  for (std::size_t k = 0; k < n; ++k) {
    const double a = older.values[k], b = newer.values[k];
    if (a == b || (std::isnan(a) && std::isnan(b))) continue;
    const double d =
        std::isfinite(a - b) ? std::abs(a - b) : std::numeric_limits<double>::infinity();
    if (d > m.largest) {
      m.largest = d;
      m.at = k;
    }
  }
  return m;
}

// Whether an update changes a run's exact final state (or the precision its hash is of).
bool hash_changed(const RegressResult& older, const RegressResult& newer, const RunResult& old,
                  const RunResult& run) {
  return old.final_state_sha256 != run.final_state_sha256 ||
         older.provenance.bullet_precision != newer.provenance.bullet_precision;
}

}  // namespace

std::vector<std::string> update_changes(const RegressResult& older, const RegressResult& newer) {
  std::vector<std::string> lines;
  std::size_t unchanged = 0;
  const std::string scene = newer.scene_name + ": ";
  for (const RunResult& run : newer.runs) {
    const RunResult* old = older.find_run(run.label);
    if (old == nullptr) {
      lines.push_back(scene + run.label + ": new run");
    } else if (old->status != run.status) {
      lines.push_back(scene + run.label + ": status " + old->status + " -> " + run.status);
    } else if (hash_changed(older, newer, *old, run)) {
      lines.push_back(scene + run.label + ": final state hash " +
                      old->final_state_sha256.substr(0, 12) + " -> " +
                      run.final_state_sha256.substr(0, 12));
    } else {
      ++unchanged;
    }
  }
  for (const RunResult& run : older.runs) {
    if (newer.find_run(run.label) == nullptr) lines.push_back(scene + run.label + ": removed");
  }
  for (const FigureSeries& s : newer.series) {
    const FigureSeries* old = older.find(s.name());
    if (old == nullptr) {
      lines.push_back(scene + s.name() + ": new figure");
      continue;
    }
    const auto [largest, at] = largest_movement(*old, s, newer.frames.size());
    const bool same_frames = older.frames == newer.frames && s.values.size() == old->values.size();
    const bool spreads_kept = same_spreads(s.spreads, old->spreads);
    if (largest == 0.0 && same_frames && spreads_kept) {
      ++unchanged;
      continue;
    }
    std::string line = scene + s.name() + ": ";
    if (largest > 0.0) {
      const double scale = scale_of(old->values);
      char text[160];
      std::snprintf(text, sizeof text, "moved by up to %s at frame %lld (%.3g of its scale)",
                    with_unit(largest, s.unit).c_str(), static_cast<long long>(newer.frames[at]),
                    scale > 0 ? largest / scale : 0.0);
      line += text;
    } else {
      line += "values unchanged";
    }
    if (!same_frames) {
      line += "; " + std::to_string(old->values.size()) + " -> " + std::to_string(s.values.size()) +
              " samples";
    }
    if (!spreads_kept) {
      line += "; measured spread " + spread_text(old->spreads, s.unit) + " -> " +
              spread_text(s.spreads, s.unit);
    }
    lines.push_back(line);
  }
  // Per picture: any pixel that moved (the same build's check is pixel for pixel).
  for (const StoredPicture& picture : newer.pictures) {
    const StoredPicture* old = older.find_picture(picture.frame);
    const std::string name = scene + "picture " + picture_name(picture) + ": ";
    if (old == nullptr) {
      lines.push_back(name + "new picture");
      continue;
    }
    const ImageDiff diff = diff_images(old->image, picture.image, 0);
    if (!diff.same_size) {
      lines.push_back(name + "size changed");
    } else if (diff.pixels_outside > 0) {
      const ImageDiff outside =
          diff_images(old->image, picture.image, newer.settings.picture_channel_tolerance);
      lines.push_back(name + std::to_string(diff.pixels_outside) + " pixels changed, " +
                      std::to_string(outside.pixels_outside) + " by more than " +
                      std::to_string(newer.settings.picture_channel_tolerance));
    } else if (!same_spreads(picture.spreads, old->spreads)) {
      lines.push_back(name + "pixels unchanged; measured spread " + spread_text(old->spreads, "") +
                      " -> " + spread_text(picture.spreads, ""));
    } else {
      ++unchanged;
    }
  }
  for (const StoredPicture& picture : older.pictures) {
    if (newer.find_picture(picture.frame) == nullptr) {
      lines.push_back(scene + "picture " + picture_name(picture) + ": removed");
    }
  }
  lines.push_back(scene + std::to_string(unchanged) + " figures unchanged");
  return lines;
}

std::string update_summary(const RegressResult& older, const RegressResult& newer,
                           const std::vector<std::string>& changes) {
  std::size_t moved = 0, added = 0;
  double largest = -1.0;  // of the figure that moved the most against its scale
  std::string largest_text;
  for (const FigureSeries& s : newer.series) {
    const FigureSeries* old = older.find(s.name());
    if (old == nullptr) {
      ++added;
      continue;
    }
    const Movement m = largest_movement(*old, s, newer.frames.size());
    if (m.largest == 0.0) continue;
    ++moved;
    const double scale = scale_of(old->values);
    const double relative =
        scale > 0.0 ? m.largest / scale : std::numeric_limits<double>::infinity();
    if (relative > largest) {
      largest = relative;
      largest_text = s.name() + " " +
                     (std::isfinite(relative) ? format_text("%.3g %% of its scale", 100 * relative)
                                              : std::string("from a scale of 0")) +
                     " at frame " + std::to_string(newer.frames[m.at]);
    }
  }
  std::size_t hashes = 0, statuses = 0, runs_changed = 0;
  for (const RunResult& run : newer.runs) {
    const RunResult* old = older.find_run(run.label);
    if (old == nullptr) {
      ++runs_changed;
    } else {
      statuses += old->status != run.status ? 1 : 0;
      hashes += hash_changed(older, newer, *old, run) ? 1 : 0;
    }
  }
  for (const RunResult& run : older.runs) runs_changed += newer.find_run(run.label) ? 0 : 1;
  std::vector<std::string> parts;
  if (moved > 0) {
    parts.push_back(count_of(moved, "figure moved", "figures moved") + ", largest " + largest_text);
  }
  if (added > 0) parts.push_back(count_of(added, "new figure", "new figures"));
  if (runs_changed > 0)
    parts.push_back(count_of(runs_changed, "run added or removed", "runs added or removed"));
  if (statuses > 0) parts.push_back(count_of(statuses, "status changed", "statuses changed"));
  if (hashes > 0) parts.push_back(count_of(hashes, "hash changed", "hashes changed"));
  const std::string picture = newer.scene_name + ": picture";
  if (std::any_of(changes.begin(), changes.end(),
                  [&picture](const std::string& line) { return line.starts_with(picture); })) {
    parts.push_back("picture changed");
  }
  std::string line = newer.scene_name + ": ";
  if (parts.empty()) return line + "nothing moved";
  for (std::size_t i = 0; i < parts.size(); ++i) line += (i > 0 ? "; " : "") + parts[i];
  return line;
}

std::string junit_xml(const std::vector<SceneCheck>& scenes) {
  // XML 1.0 has no control characters but tab and line breaks: those become spaces.
  const auto escape = [](const std::string& text) {
    std::string clean = text;
    for (char& c : clean) {
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') c = ' ';
    }
    return html_escape(clean);
  };
  std::size_t tests = 0, failures = 0, skipped = 0;
  for (const SceneCheck& s : scenes) {
    tests += s.checks.size();
    failures += s.failures();
    for (const FigureCheck& c : s.checks) skipped += c.checked ? 0 : 1;
  }
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"clothcmp regress\" tests=\"" +
      std::to_string(tests) + "\" failures=\"" + std::to_string(failures) + "\" skipped=\"" +
      std::to_string(skipped) + "\">\n";
  const std::vector<std::string> no_lines;
  for (const SceneCheck& s : scenes) {
    std::size_t scene_skipped = 0;
    for (const FigureCheck& c : s.checks) scene_skipped += c.checked ? 0 : 1;
    xml += "  <testsuite name=\"" + escape(s.scene) + "\" tests=\"" +
           std::to_string(s.checks.size()) + "\" failures=\"" + std::to_string(s.failures()) +
           "\" skipped=\"" + std::to_string(scene_skipped) + "\">\n";
    SceneCheck one;
    one.scene = s.scene;
    for (const FigureCheck& c : s.checks) {
      xml += "    <testcase classname=\"" + escape(s.scene + "." + c.owner) + "\" name=\"" +
             escape(c.figure + " [" + tolerance_class_name(c.tolerance) + "]") + "\">";
      if (c.failed()) {
        one.checks = {c};
        const std::string line = failure_lines(one).front();
        xml += "<failure message=\"" + escape(line) + "\">" + escape(line) + "</failure>";
      } else if (!c.checked) {
        xml += "<skipped message=\"" + escape(c.detail.empty() ? "report-only" : c.detail) + "\"/>";
      }
      xml += "</testcase>\n";
    }
    xml += "  </testsuite>\n";
  }
  return xml + "</testsuites>\n";
}

std::vector<RegressScene> regress_scenes(const std::vector<std::string>& files) {
  std::vector<RegressScene> scenes;
  for (const std::string& file : files) {
    const std::string name = fs::path(file).stem().string();
    for (const RegressScene& other : scenes) {
      if (other.name == name) {
        throw BadInput(file + ": a second scene named \"" + name +
                       "\"; a baseline is kept per scene name, so give scenes distinct names");
      }
    }
    scenes.push_back({file, name});
  }
  return scenes;
}

namespace {

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// What a scene's check or update starts from, read before anything is simulated.
struct StoredBaseline {
  bool present = false;  // false: no readable baseline (only on update)
  RegressResult result;
  std::vector<RegressResult> spreads;  // update: the --spread-from baselines of the scene
};

void tell_note(const RegressRequest& request, const std::string& note) {
  if (request.on_note) request.on_note(note);
}

// A scene's stored baseline, after checking that the scene can be run within the limits.
// On update an unreadable baseline is noted and replaced; a check needs a readable one.
StoredBaseline read_stored(const RegressRequest& request, const RegressScene& scene) {
  const SceneDef def = load_scene(scene.file);
  const std::vector<RunSpec> specs = regress_specs(def);
  check_resources(runs_need(footprints(def, specs), request.threads, true, true, 0, 64ull << 20),
                  request.limits, scene.file + ": checking it");
  const fs::path dir = baseline_dir(request.baselines, scene.name);
  // An update killed between its renames may have left the baseline beside its place.
  for (const std::string& note : recover_swapped_directory(dir)) tell_note(request, note);
  StoredBaseline stored;
  if (!request.update) {
    stored.result = read_baseline(dir);
    stored.present = true;
    return stored;
  }
  if (fs::exists(dir / "baseline.json")) {
    // An update is how a damaged baseline is replaced: say so, and write a new one.
    try {
      stored.result = read_baseline(dir);
      stored.present = true;
    } catch (const BadInput& error) {
      tell_note(request, std::string("replacing an unreadable baseline: ") + error.what());
    }
  }
  for (const fs::path& other : request.spread_from) {
    stored.spreads.push_back(read_baseline(baseline_dir(other, scene.name)));
  }
  return stored;
}

// Writes the scene's new baseline, with the commit, its kept and measured spreads; returns
// what changed, and sets `summary` to it in one line.
std::vector<std::string> update_baseline(const RegressRequest& request, const RegressScene& scene,
                                         const StoredBaseline& stored, const Provenance& commit,
                                         RegressResult& result, std::string& summary) {
  result.provenance.commit = commit.commit;
  result.provenance.dirty = commit.dirty;
  result.provenance.date = utc_now();
  if (stored.present && !request.remeasure) keep_spread(result, stored.result);
  for (const RegressResult& other : stored.spreads) add_spread(result, other);
  std::vector<std::string> lines = stored.present
                                       ? update_changes(stored.result, result)
                                       : std::vector<std::string>{scene.name + ": new baseline"};
  summary = stored.present ? update_summary(stored.result, result, lines) : lines.front();
  write_baseline(baseline_dir(request.baselines, scene.name), result);
  return lines;
}

// Checks the scene measured now against its baseline, counting into `outcome`; the
// pictures and the page's section of its failures go to `files`, written at the end.
SceneCheck check_scene(const RegressRequest& request, const StoredBaseline& stored,
                       const MeasuredScene& now, RegressOutcome& outcome, FailureFiles& files) {
  SceneCheck check = check_against_baseline(stored.result, now.result, request.strictest);
  for (const FigureCheck& c : check.checks) (c.checked ? outcome.checked : outcome.unchecked) += 1;
  files.scenes.push_back(check.scene);
  if (check.failures() > 0) {
    outcome.failures += check.failures();
    outcome.failed_scenes += 1;
    std::vector<FailurePicture> pictures =
        failure_pictures(check, stored.result, now, request.output_dir);
    for (const FailurePicture& p : pictures) check.pictures.push_back(p.file);
    files.sections.push_back(failures_section_html(check, stored.result, now.result, pictures));
    for (FailurePicture& p : pictures) files.pictures.push_back(std::move(p));
  }
  return check;
}

}  // namespace

RegressOutcome run_regress(const RegressRequest& request) {
  // Everything that can be refused is refused before anything is simulated.
  std::vector<StoredBaseline> stored;
  for (const RegressScene& scene : request.scenes) stored.push_back(read_stored(request, scene));
  RegressOutcome outcome;
  if (request.update) outcome.commit = work_tree_commit(request.baselines);

  MeasureOptions measure;
  measure.threads = request.threads;
  measure.progress = request.progress;
  FailureFiles failure_files;
  for (std::size_t i = 0; i < request.scenes.size(); ++i) {
    const RegressScene& scene = request.scenes[i];
    MeasuredScene now = measure_scene(scene.file, measure);
    RegressSceneOutcome done;
    done.name = scene.name;
    if (request.update) {
      done.changes =
          update_baseline(request, scene, stored[i], outcome.commit, now.result, done.summary);
    } else {
      done.check = check_scene(request, stored[i], now, outcome, failure_files);
    }
    if (request.on_scene) request.on_scene(done);
    outcome.scenes.push_back(std::move(done));
  }
  if (!request.update) {
    outcome.failures_page = write_failure_files(request.output_dir, failure_files);
  }
  if (!request.update && !request.junit.empty()) {
    std::vector<SceneCheck> checks;
    for (const RegressSceneOutcome& scene : outcome.scenes) checks.push_back(scene.check);
    write_file_atomically(request.junit, junit_xml(checks));
  }
  return outcome;
}

}  // namespace clothcmp
