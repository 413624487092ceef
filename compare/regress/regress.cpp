#include "compare/regress/regress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <set>

#include "compare/draw/html.h"
#include "compare/draw/render.h"
#include "compare/regress/directory_swap.h"
#include "compare/regress/image_diff.h"
#include "compare/regress/work_tree_commit.h"
#include "compare/run/resources.h"
#include "compare/run/solvers.h"
#include "core/metrics.h"
#include "core/run_files.h"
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
  const TubeResult tube =
      compare_in_tube(series_of(expected, baseline, horizon), series_of(*got, now, horizon), band);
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
  return c;
}

// What the reader of a check should know: another build made the baseline, the scene or
// its mesh changed since.
std::vector<std::string> baseline_notes(const RegressResult& baseline, const RegressResult& now) {
  std::vector<std::string> notes;
  if (build_id(baseline.provenance) != build_id(now.provenance)) {
    notes.push_back("the baseline was made by another build (" + build_id(baseline.provenance) +
                    "; this is " + build_id(now.provenance) +
                    "): exact and tight hold only within one build; --tolerance measured "
                    "checks what holds across builds");
  }
  if (baseline.scene_sha256 != now.scene_sha256) {
    notes.push_back(now.scene + " differs from the scene the baseline was made with");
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
  FigureCheck measured =
      tube_check(baseline, now, expected, got,
                 tolerance == ToleranceClass::report_only ? tolerance : ToleranceClass::measured,
                 full, TubeTolerance{measured_band(expected, settings), 0.0, frame_time});
  if (!expected.spread_builds.empty()) {
    measured.detail += "; band from the spread measured against " +
                       std::to_string(expected.spread_builds.size()) + " other build" +
                       (expected.spread_builds.size() > 1 ? "s" : "");
  }
  checks.push_back(std::move(measured));
  return checks;
}

// The side-by-side picture now against the baseline's: drawn at the same frame, at the
// same size, with few enough pixels out of the channel tolerance.
FigureCheck picture_check(const RegressResult& baseline, const RegressResult& now) {
  const RegressDef& settings = now.settings;
  FigureCheck picture = whole_run_check(now, "all runs", "picture");
  picture.frame = baseline.picture_frame;
  picture.time = baseline.time_of(baseline.picture_frame);
  if (now.picture_frame != baseline.picture_frame) {
    picture.pass = false;
    picture.detail = "drawn at frame " + std::to_string(now.picture_frame) + ", expected frame " +
                     std::to_string(baseline.picture_frame);
    return picture;
  }
  const ImageDiff diff =
      diff_images(baseline.picture, now.picture, settings.picture_channel_tolerance);
  const double allowed = std::max(2.0 * baseline.picture_spread, settings.picture_max_outside);
  const double outside = !diff.same_size   ? 1.0
                         : diff.pixels > 0 ? static_cast<double>(diff.pixels_outside) /
                                                 static_cast<double>(diff.pixels)
                                           : 0.0;
  picture.expected = 0.0;
  picture.got = outside;
  picture.upper = allowed;
  picture.unit = "of the pixels";
  picture.pass = diff.same_size && outside <= allowed;
  picture.detail = !diff.same_size
                       ? "the picture is " + std::to_string(now.picture.width) + "x" +
                             std::to_string(now.picture.height) + ", expected " +
                             std::to_string(baseline.picture.width) + "x" +
                             std::to_string(baseline.picture.height)
                       : std::to_string(diff.pixels_outside) + " pixels differ by more than " +
                             std::to_string(settings.picture_channel_tolerance) +
                             " in a channel (largest difference " +
                             std::to_string(diff.max_channel_difference) + "), allowed " +
                             number_text(allowed * 100.0) + " %";
  return picture;
}

}  // namespace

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
  if (figure == "final_state") return ToleranceClass::exact;
  if (figure == "picture" || figure == "status") return ToleranceClass::measured;
  return ToleranceClass::tight;
}

double measured_band(const FigureSeries& baseline, const RegressDef& settings) {
  // Twice the spread: one pair of builds is one sample of how far builds drift apart.
  return std::max(2.0 * baseline.spread, settings.tight_relative * scale_of(baseline.values));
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
  add_check(out, picture_check(baseline, now), strictest);
  return out;
}

std::vector<fs::path> write_failure_pictures(const SceneCheck& check, const RegressResult& baseline,
                                             const MeasuredScene& now, const fs::path& dir) {
  std::vector<fs::path> written;
  // Per run, the earliest frame at which any of its figures (or a pair's distance to it,
  // drawn on the pair's second run) left its band, and which figure.
  std::vector<std::pair<std::string, const FigureCheck*>> first;
  for (const FigureCheck& c : check.checks) {
    if (!c.failed() || c.frame < 0) continue;
    const std::size_t vs = c.owner.find(" vs ");
    const std::string label = vs == std::string::npos ? c.owner : c.owner.substr(vs + 4);
    const auto it = std::find_if(first.begin(), first.end(),
                                 [&label](const auto& entry) { return entry.first == label; });
    if (it == first.end()) {
      first.emplace_back(label, &c);
    } else if (c.frame < it->second->frame) {
      it->second = &c;
    }
  }
  // Pictures of an earlier check of this scene would be mistaken for this one's.
  std::error_code error;
  if (!first.empty()) fs::create_directories(dir);
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with(check.scene + "-") && name.find("-frame") != std::string::npos &&
        name.ends_with(".png")) {
      fs::remove(entry.path(), error);
    }
  }
  for (const auto& entry : first) {
    const std::string& label = entry.first;
    const FigureCheck& c = *entry.second;
    const RunResult* expected = baseline.find_run(label);
    const auto run = std::find_if(now.runs.begin(), now.runs.end(), [&label](const SampledRun& r) {
      return r.record.label == label;
    });
    if (expected == nullptr || expected->states.empty() || run == now.runs.end()) continue;
    if (expected->states.front().positions.size() != now.model->initial_positions.size()) continue;
    // The first stored baseline state at or after the frame, else the last one.
    const CompactFrame* state = &expected->states.back();
    for (const CompactFrame& s : expected->states) {
      if (s.frame >= c.frame) {
        state = &s;
        break;
      }
    }
    const auto frame = static_cast<std::size_t>(
        std::min<std::int64_t>(state->frame, static_cast<std::int64_t>(run->positions.size()) - 1));
    const std::span<const Vec3> current = run->positions[frame];
    const std::vector<double> heat = vertex_distances(state->positions, current);
    char time[64];
    std::snprintf(time, sizeof time, "frame %lld", static_cast<long long>(state->frame));
    const std::string baseline_label = "baseline " + label + "  " + time;
    std::snprintf(time, sizeof time, "frame %zu", frame);
    const std::string now_label = "now  " + std::string(time) + "  (" + c.figure +
                                  " out of band from frame " + std::to_string(c.frame) + ")";
    render::RenderOptions options;
    options.panel_width = now.result.settings.picture_width * 2;
    options.panel_height = now.result.settings.picture_height * 2;
    render::Renderer renderer(options);
    const std::vector<render::Panel> panels = {{state->positions, baseline_label, {}},
                                               {current, now_label, heat}};
    const render::Image image = renderer.side_by_side(
        *now.model, panels, render::camera_for_panels(*now.model, panels, renderer.options()));
    const fs::path file = dir / (check.scene + "-" + file_name_of(label) + "-frame" +
                                 std::to_string(state->frame) + ".png");
    render::write_png(file, image);
    written.push_back(file);
  }
  return written;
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
    } else if (old->final_state_sha256 != run.final_state_sha256 ||
               older.provenance.bullet_precision != newer.provenance.bullet_precision) {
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
    double largest = 0.0;
    std::size_t at = 0;
    const std::size_t n = std::min(s.values.size(), old->values.size());
    for (std::size_t k = 0; k < n && k < newer.frames.size(); ++k) {
      const double a = old->values[k], b = s.values[k];
      if (a == b || (std::isnan(a) && std::isnan(b))) continue;
      const double d =
          std::isfinite(a - b) ? std::abs(a - b) : std::numeric_limits<double>::infinity();
      if (d > largest) {
        largest = d;
        at = k;
      }
    }
    const bool same_frames = older.frames == newer.frames && s.values.size() == old->values.size();
    if (largest == 0.0 && same_frames && s.spread == old->spread) {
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
    if (s.spread != old->spread) {
      line += "; measured spread " + with_unit(old->spread, s.unit) + " -> " +
              with_unit(s.spread, s.unit);
    }
    lines.push_back(line);
  }
  if (older.picture.width == newer.picture.width && older.picture.height == newer.picture.height) {
    const ImageDiff diff =
        diff_images(older.picture, newer.picture, newer.settings.picture_channel_tolerance);
    if (diff.pixels_outside > 0) {
      lines.push_back(scene + "picture: " + std::to_string(diff.pixels_outside) +
                      " pixels changed by more than " +
                      std::to_string(newer.settings.picture_channel_tolerance));
    } else {
      ++unchanged;
    }
  } else {
    lines.push_back(scene + "picture: size changed");
  }
  lines.push_back(scene + std::to_string(unchanged) + " figures unchanged");
  return lines;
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
// what changed.
std::vector<std::string> update_baseline(const RegressRequest& request, const RegressScene& scene,
                                         const StoredBaseline& stored, const Provenance& commit,
                                         RegressResult& result) {
  result.provenance.commit = commit.commit;
  result.provenance.dirty = commit.dirty;
  result.provenance.date = utc_now();
  if (stored.present && !request.remeasure) keep_spread(result, stored.result);
  for (const RegressResult& other : stored.spreads) add_spread(result, other);
  std::vector<std::string> lines = stored.present
                                       ? update_changes(stored.result, result)
                                       : std::vector<std::string>{scene.name + ": new baseline"};
  write_baseline(baseline_dir(request.baselines, scene.name), result);
  return lines;
}

// Checks the scene measured now against its baseline, counting into `outcome`; pictures
// of the failures are written.
SceneCheck check_scene(const RegressRequest& request, const StoredBaseline& stored,
                       const MeasuredScene& now, RegressOutcome& outcome) {
  SceneCheck check = check_against_baseline(stored.result, now.result, request.strictest);
  for (const FigureCheck& c : check.checks) (c.checked ? outcome.checked : outcome.unchecked) += 1;
  if (check.failures() > 0) {
    outcome.failures += check.failures();
    outcome.failed_scenes += 1;
    check.pictures = write_failure_pictures(check, stored.result, now, request.output_dir);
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
  for (std::size_t i = 0; i < request.scenes.size(); ++i) {
    const RegressScene& scene = request.scenes[i];
    MeasuredScene now = measure_scene(scene.file, measure);
    RegressSceneOutcome done;
    done.name = scene.name;
    if (request.update) {
      done.changes = update_baseline(request, scene, stored[i], outcome.commit, now.result);
    } else {
      done.check = check_scene(request, stored[i], now, outcome);
    }
    if (request.on_scene) request.on_scene(done);
    outcome.scenes.push_back(std::move(done));
  }
  if (!request.update && !request.junit.empty()) {
    std::vector<SceneCheck> checks;
    for (const RegressSceneOutcome& scene : outcome.scenes) checks.push_back(scene.check);
    write_file_atomically(request.junit, junit_xml(checks));
  }
  return outcome;
}

}  // namespace clothcmp
