#include "compare/regress/failure_report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "compare/draw/html.h"
#include "compare/draw/palette.h"
#include "compare/draw/plot.h"
#include "compare/draw/render.h"
#include "core/figure_table.h"
#include "core/file_set.h"
#include "core/metrics.h"
#include "core/text.h"
#include "core/tube.h"

namespace clothcmp {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPage = "failures.html";

bool is_series(const FigureCheck& c) {
  return c.figure != "status" && c.figure != "final_state" && c.figure != "picture" &&
         c.figure != "render";
}

// The unit people are shown a figure in (core/figure_table.h): mm for lengths, % for
// ratios; a figure the table does not know keeps its own unit.
FigureUnit shown_unit(const FigureCheck& c) {
  const Figure* f = find_figure(c.figure);
  return f != nullptr ? f->unit : FigureUnit{c.unit, c.unit, 1.0};
}

std::string at_frame(std::int64_t frame, double time) {
  return format_text("frame %lld (t = %.3f s)", static_cast<long long>(frame), time);
}

// One class's part of a figure's line: the count outside, and the sample farthest out.
std::string class_part(const FigureCheck& c) {
  std::string part = std::string(tolerance_class_name(c.tolerance)) + " " +
                     std::to_string(c.samples_outside) + " of " + std::to_string(c.samples) +
                     " samples outside";
  if (!c.reason.empty() && c.reason != "outside the band") part += " (" + c.reason + ")";
  if (c.worst_frame < 0 || !std::isfinite(c.worst_distance)) return part;
  const FigureUnit unit = shown_unit(c);
  const std::string frame = " at frame " + std::to_string(c.worst_frame);
  if (c.band_half_width > 0.0) {
    return part + format_text(", up to %.3g band widths (", c.deviation_in_bands()) +
           shown_with_unit(unit, c.worst_distance) + " beyond the band)" + frame;
  }
  return part + ", up to " + shown_with_unit(unit, c.worst_distance) + " off" + frame;
}

// The failed checks of one figure of one owner (its tight and measured checks).
struct FailedFigure {
  std::string owner, figure;
  std::vector<const FigureCheck*> checks;
  const FigureCheck* first() const {  // the check out of band first
    const FigureCheck* best = checks.front();
    for (const FigureCheck* c : checks) {
      if (c->frame >= 0 && (best->frame < 0 || c->frame < best->frame)) best = c;
    }
    return best;
  }
};

// The failed checks grouped: per owner in the order they first fail, its series figures
// (each with its failed classes) before its status, hash and picture.
struct OwnerFailures {
  std::string owner;
  std::vector<FailedFigure> figures;
  std::vector<const FigureCheck*> whole;  // status, final_state, picture
};
std::vector<OwnerFailures> grouped(const SceneCheck& check) {
  std::vector<OwnerFailures> owners;
  for (const FigureCheck& c : check.checks) {
    if (!c.failed()) continue;
    auto owner = std::find_if(owners.begin(), owners.end(),
                              [&c](const OwnerFailures& o) { return o.owner == c.owner; });
    if (owner == owners.end()) owner = owners.insert(owners.end(), OwnerFailures{c.owner, {}, {}});
    if (!is_series(c)) {
      owner->whole.push_back(&c);
      continue;
    }
    auto figure = std::find_if(owner->figures.begin(), owner->figures.end(),
                               [&c](const FailedFigure& f) { return f.figure == c.figure; });
    if (figure == owner->figures.end()) {
      figure = owner->figures.insert(owner->figures.end(), FailedFigure{c.owner, c.figure, {}});
    }
    figure->checks.push_back(&c);
  }
  return owners;
}

std::string figure_line(const std::string& scene, const FailedFigure& f) {
  std::string classes;
  for (const FigureCheck* c : f.checks) {
    classes += std::string(classes.empty() ? "" : ", ") + tolerance_class_name(c->tolerance);
  }
  std::string line = scene + ": " + f.owner + ": " + f.figure + " [" + classes + "]";
  const FigureCheck& first = *f.first();
  if (first.frame < 0) return line + ": " + first.detail;  // not measured now
  line += " out of band from " + at_frame(first.frame, first.time) + ":";
  for (std::size_t i = 0; i < f.checks.size(); ++i) {
    line += (i > 0 ? "; " : " ") + class_part(*f.checks[i]);
  }
  return line;
}

std::string whole_line(const std::string& scene, const FigureCheck& c) {
  std::string line =
      scene + ": " + c.owner + ": " + c.figure + " [" + tolerance_class_name(c.tolerance) + "]";
  if (c.frame >= 0) line += " at " + at_frame(c.frame, c.time);
  return line + ": " + c.detail;
}

}  // namespace

std::vector<std::string> failure_report(const SceneCheck& check) {
  std::vector<std::string> lines;
  if (check.failures() == 0) return lines;
  // The scene changed: every line after it is expected, so it comes first.
  for (const std::string& note : check.notes) {
    if (note == kSceneChangedNote) lines.push_back(check.scene + ": " + note);
  }
  for (const std::string& note : check.notes) {
    if (note != kSceneChangedNote) lines.push_back(check.scene + ": note: " + note);
  }
  for (const OwnerFailures& owner : grouped(check)) {
    for (const FailedFigure& f : owner.figures) lines.push_back(figure_line(check.scene, f));
    for (const FigureCheck* c : owner.whole) lines.push_back(whole_line(check.scene, *c));
  }
  return lines;
}

std::string failure_summary(const SceneCheck& check) {
  if (check.failures() == 0) return "";
  std::vector<std::string> parts;
  std::size_t hashes = 0;
  bool picture = false, render = false;
  for (const OwnerFailures& owner : grouped(check)) {
    if (!owner.figures.empty()) {
      std::int64_t from = -1;
      for (const FailedFigure& f : owner.figures) {
        const std::int64_t frame = f.first()->frame;
        if (frame >= 0 && (from < 0 || frame < from)) from = frame;
      }
      parts.push_back(count_of(owner.figures.size(), "figure", "figures") + " of " + owner.owner +
                      " out of band" +
                      (from >= 0 ? ", from frame " + std::to_string(from) : std::string()));
    }
    for (const FigureCheck* c : owner.whole) {
      if (c->figure == "status") parts.push_back("the status of " + owner.owner);
      hashes += c->figure == "final_state" ? 1 : 0;
      picture |= c->figure == "picture";
      render |= c->figure == "render";
    }
  }
  if (hashes > 0) parts.push_back(count_of(hashes, "final-state hash", "final-state hashes"));
  if (picture) parts.push_back("the picture");
  if (render) parts.push_back("the renderer (a stored picture redrawn differs)");
  std::string line = check.scene + ": ";
  for (std::size_t i = 0; i < parts.size(); ++i) line += (i > 0 ? "; " : "") + parts[i];
  return line;
}

std::vector<PictureOfRun> runs_to_picture(const SceneCheck& check) {
  std::vector<PictureOfRun> runs;
  // The earliest failure of `run` among those that count for it.
  const auto note = [&runs](const std::string& run, std::int64_t frame, const std::string& why) {
    auto it = std::find_if(runs.begin(), runs.end(),
                           [&run](const PictureOfRun& p) { return p.run == run; });
    if (it == runs.end()) {
      runs.push_back({run, frame, why});
    } else if (frame < it->first_failure) {
      *it = {run, frame, why};
    }
  };
  // A run's own figures and its status: it moved.
  for (const FigureCheck& c : check.checks) {
    if (!c.failed() || c.frame < 0 || c.owner.find(" vs ") != std::string::npos) continue;
    if (is_series(c) || c.figure == "status") note(c.owner, c.frame, c.figure);
  }
  // A pair that moved while neither of its runs' own figures did: its first run.
  const std::vector<PictureOfRun> own = runs;
  const auto moved = [&own](const std::string& run) {
    return std::any_of(own.begin(), own.end(),
                       [&run](const PictureOfRun& p) { return p.run == run; });
  };
  for (const FigureCheck& c : check.checks) {
    const std::size_t vs = c.owner.find(" vs ");
    if (!c.failed() || c.frame < 0 || vs == std::string::npos) continue;
    const std::string a = c.owner.substr(0, vs), b = c.owner.substr(vs + 4);
    if (!moved(a) && !moved(b)) note(a, c.frame, c.name());
  }
  return runs;
}

std::vector<FailurePicture> failure_pictures(const SceneCheck& check, const RegressResult& baseline,
                                             const MeasuredScene& now, const fs::path& dir) {
  std::vector<FailurePicture> pictures;
  for (const PictureOfRun& wanted : runs_to_picture(check)) {
    const RunResult* expected = baseline.find_run(wanted.run);
    const auto run = std::find_if(now.runs.begin(), now.runs.end(), [&wanted](const SampledRun& r) {
      return r.record.label == wanted.run;
    });
    if (expected == nullptr || expected->states.empty() || run == now.runs.end()) continue;
    if (expected->states.front().positions.size() != now.model->initial_positions.size()) continue;
    // The last stored state at or before the first failure (states are in frame order).
    const CompactFrame* state = &expected->states.front();
    for (const CompactFrame& s : expected->states) {
      if (s.frame <= wanted.first_failure) state = &s;
    }
    const auto frame = static_cast<std::size_t>(
        std::min<std::int64_t>(state->frame, static_cast<std::int64_t>(run->positions.size()) - 1));
    const std::span<const Vec3> current = run->positions[frame];
    const std::vector<double> heat = vertex_distances(state->positions, current);
    FailurePicture picture;
    picture.run = wanted.run;
    picture.frame = state->frame;
    picture.first_failure = wanted.first_failure;
    // The panel's width holds about 50 characters: the why on the right, the where on the left.
    picture.now_label = "now  frame " + std::to_string(frame) + "  (" + wanted.why +
                        " out of band from " + std::to_string(wanted.first_failure) + ")";
    picture.baseline_label = "baseline " + wanted.run + "  frame " + std::to_string(state->frame);
    if (state->frame != wanted.first_failure) {
      picture.baseline_label += ", the last stored before " + std::to_string(wanted.first_failure);
    }
    render::RenderOptions options;
    options.panel_width = now.result.settings.picture_width * 2;
    options.panel_height = now.result.settings.picture_height * 2;
    render::Renderer renderer(options);
    const std::vector<render::Panel> panels = {{state->positions, picture.baseline_label, {}},
                                               {current, picture.now_label, heat}};
    picture.png = render::encode_png(renderer.side_by_side(
        *now.model, panels, render::camera_for_panels(*now.model, panels, renderer.options())));
    picture.file = dir / (check.scene + "-" + file_name_of(wanted.run) + "-frame" +
                          std::to_string(state->frame) + ".png");
    pictures.push_back(std::move(picture));
  }
  return pictures;
}

namespace {

// The band the check held a series to, at each of the baseline's samples: the tube's range
// there (core/tube.h) widened by its half-width.
void band_points(PlotSeries& trace, const Series& baseline, double window, double half_width,
                 double scale) {
  for (std::size_t k = 0; k < trace.points.size() && k < baseline.times.size(); ++k) {
    const std::optional<TubeRange> range = tube_range(baseline, baseline.times[k], window);
    if (!range) continue;
    trace.points[k].lower = scale * (range->min - half_width);
    trace.points[k].upper = scale * (range->max + half_width);
  }
}

PlotSeries time_trace(const std::string& name, std::size_t colour, const std::vector<double>& times,
                      const std::vector<double>& values, double scale) {
  PlotSeries trace;
  trace.name = name;
  trace.colour = palette_colour(Palette::runs, colour);
  for (std::size_t k = 0; k < std::min(times.size(), values.size()); ++k) {
    PlotPoint& p = trace.points.emplace_back();
    p.x = times[k];
    p.y = scale * values[k];
  }
  return trace;
}

std::vector<double> sample_times(const RegressResult& result) {
  std::vector<double> times;
  for (std::int64_t f : result.frames) times.push_back(result.time_of(f));
  return times;
}

// The plot of one failed figure: the baseline with the band of its loosest failed class,
// the curve now, shaded from the first frame out of band.
std::string figure_plot(const FailedFigure& f, const RegressResult& baseline,
                        const RegressResult& now) {
  const FigureSeries* expected = baseline.find(f.owner + "/" + f.figure);
  const FigureSeries* got = now.find(f.owner + "/" + f.figure);
  if (expected == nullptr) return "";
  const FigureCheck* widest = f.checks.front();
  for (const FigureCheck* c : f.checks) {
    if (c->band_half_width > widest->band_half_width) widest = c;
  }
  const FigureUnit unit = shown_unit(*widest);
  const Figure* row = find_figure(f.figure);
  Plot plot;
  plot.title = f.owner + ": " + (row != nullptr ? std::string(row->label) : f.figure);
  plot.x = {"time (s)", AxisScale::linear, true};
  plot.y = {f.figure + " (" + std::string(unit.shown) + ")", AxisScale::linear, false};
  const std::vector<double> base_times = sample_times(baseline);
  PlotSeries base =
      time_trace("baseline, band " + std::string(tolerance_class_name(widest->tolerance)), 0,
                 base_times, expected->values, unit.scale);
  const double window = widest->tolerance == ToleranceClass::measured
                            ? now.settings.time_tolerance_frames * now.frame_interval
                            : 0.0;
  if (base_times.size() >= expected->values.size() && !expected->values.empty()) {
    const Series reached{
        std::vector<double>(base_times.begin(), base_times.begin() + static_cast<std::ptrdiff_t>(
                                                                         expected->values.size())),
        expected->values};
    band_points(base, reached, window, widest->band_half_width, unit.scale);
  }
  plot.series.push_back(std::move(base));
  if (got != nullptr) {
    plot.series.push_back(time_trace("now", 1, sample_times(now), got->values, unit.scale));
  }
  const FigureCheck& first = *f.first();
  if (first.frame >= 0 && !now.frames.empty()) {
    plot.shaded.push_back({first.time, now.time_of(now.frames.back()),
                           "out of band from frame " + std::to_string(first.frame)});
  }
  return plot_svg(plot);
}

}  // namespace

std::string failures_section_html(const SceneCheck& check, const RegressResult& baseline,
                                  const RegressResult& now,
                                  const std::vector<FailurePicture>& pictures) {
  std::string html = "<section><h2>" + html_escape(check.scene) + "</h2>\n";
  const std::string summary = failure_summary(check);
  // The notes lead the report's lines; the page gives them first too.
  html += "<ul class=\"notes\">\n";
  for (const std::string& note : check.notes) html += "<li>" + html_escape(note) + "</li>\n";
  html += "</ul>\n<p>" + html_escape(summary) + "</p>\n";
  for (const OwnerFailures& owner : grouped(check)) {
    for (const FailedFigure& f : owner.figures) {
      html += "<div class=\"failed-figure\" data-figure=\"" +
              html_escape(f.owner + "/" + f.figure) + "\">\n" + figure_plot(f, baseline, now) +
              "\n<p>" + html_escape(figure_line(check.scene, f)) + "</p></div>\n";
    }
    for (const FigureCheck* c : owner.whole) {
      html += "<p>" + html_escape(whole_line(check.scene, *c)) + "</p>\n";
    }
  }
  for (const FailurePicture& p : pictures) {
    const std::string name = p.file.filename().string();
    html += "<figure><img src=\"" + html_escape(name) + "\" alt=\"" + html_escape(p.run) +
            "\"><figcaption>" + html_escape(name + ": " + p.baseline_label + "; " + p.now_label) +
            "</figcaption></figure>\n";
  }
  return html + "</section>\n";
}

fs::path write_failure_files(const fs::path& dir, const FailureFiles& files) {
  // Pictures of an earlier check of these scenes would be mistaken for this one's.
  std::vector<fs::path> older;
  std::error_code error;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    for (const std::string& scene : files.scenes) {
      if (name.starts_with(scene + "-") && name.find("-frame") != std::string::npos &&
          name.ends_with(".png")) {
        older.push_back(it->path());
      }
    }
  }
  const fs::path page = dir / kPage;
  if (files.sections.empty()) {
    // Nothing failed: what an earlier failure left would be read as this check's.
    for (const fs::path& file : older) fs::remove(file, error);
    if (fs::is_regular_file(fs::symlink_status(page, error))) fs::remove(page, error);
    return {};
  }
  fs::create_directories(dir);
  FileSet set;
  for (const FailurePicture& p : files.pictures) set.add(p.file, p.png);
  for (const fs::path& file : older) set.remove_on_commit(file);
  std::string body = "<h1>clothcmp regress: failures</h1>\n";
  for (const std::string& section : files.sections) body += section;
  set.add(page, html_page("clothcmp regress: failures", body));
  set.commit();
  return page;
}

std::string count_of(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace clothcmp
