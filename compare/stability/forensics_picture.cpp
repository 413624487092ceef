#include "compare/stability/forensics_picture.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "compare/draw/font.h"
#include "compare/run/run_dir.h"
#include "core/json_input.h"
#include "core/text.h"

namespace clothcmp {

namespace {

namespace fs = std::filesystem;
using render::Image;
using render::Rgb;

constexpr Rgb kBackground{40, 43, 48};  // as the panels' (compare/draw/render.cpp)
constexpr Rgb kSeparator{0, 0, 0};
constexpr Rgb kText{245, 245, 245};
constexpr Rgb kFailedText{255, 160, 70};      // the failing panel's label and the header's rule
constexpr Rgb kHalo{0, 0, 0};                 // around the mark, so it shows on any colour
constexpr int kSeparatorWidth = 2;            // px between panels, as side_by_side's
constexpr double kDrawableCoordinate = 1e12;  // m; beyond it a vertex is not drawn

// ---- framing ----

bool drawable(const Vec3& p) {
  return p.allFinite() && p.cwiseAbs().maxCoeff() <= kDrawableCoordinate;
}

// The state as drawn: coordinates that cannot be drawn become NaN, so the renderer leaves
// their triangles out.
std::vector<Vec3> drawable_positions(std::span<const Vec3> positions) {
  std::vector<Vec3> out(positions.begin(), positions.end());
  for (Vec3& p : out) {
    if (!drawable(p)) p = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

double quantile(std::vector<double>& values, double q) {
  const auto k = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1) + 0.5);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// The first panel's bulk and the spheres, then every later panel's bulk clipped to that
// box grown by twice its radius.
render::Box camera_box(const Model& model, const std::vector<std::vector<Vec3>>& states) {
  render::Box box = render::scene_box(model, {});  // the spheres
  box.add(bulk_box(states.front()));
  if (box.empty()) box = render::scene_box(model, model.initial_positions);
  const double reach = 2.0 * std::max(0.5 * (box.hi - box.lo).norm(), 0.05);
  const Vec3 lo = box.lo - Vec3::Constant(reach), hi = box.hi + Vec3::Constant(reach);
  for (std::size_t k = 1; k < states.size(); ++k) {
    render::Box bulk = bulk_box(states[k]);
    if (bulk.empty()) continue;
    bulk.lo = bulk.lo.cwiseMax(lo);
    bulk.hi = bulk.hi.cwiseMin(hi);
    if (!bulk.empty()) box.add(bulk);
  }
  return box;
}

// ---- the mark ----

struct Mark {
  double x = 0.0, y = 0.0;  // px in the panel
  bool off_view = false;    // clamped to the panel's edge
};

// Where p shows in the panel; a point outside the view (or behind the camera) is put on
// the panel's edge in its direction. Nothing when the projection is not finite.
std::optional<Mark> mark_at(const render::Camera& camera, int width, int height, const Vec3& p,
                            double margin) {
  auto [x, y] = render::project_to_pixel(camera, width, height, p);
  if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
  const double cx = 0.5 * width, cy = 0.5 * height;
  const bool behind = (p - camera.eye).dot(camera.target - camera.eye) <= 0.0;
  if (behind) {  // the perspective divide mirrored it through the centre
    x = 2.0 * cx - x;
    y = 2.0 * cy - y;
  }
  Mark mark{x, y, behind};
  const double half_x = std::max(cx - margin, 1.0), half_y = std::max(cy - margin, 1.0);
  const double dx = x - cx, dy = y - cy;
  const double scale = std::max({std::abs(dx) / half_x, std::abs(dy) / half_y, 0.0});
  if (behind || scale > 1.0) {
    const double s = std::max(scale, 1e-12);
    mark = {cx + dx / s, cy + dy / s, true};
  }
  return mark;
}

// A ring of radius r (and, when `cross`, an X through it) around (x, y), t px thick.
void draw_mark(Image& image, double x, double y, double r, double t, bool cross, Rgb colour) {
  const int x0 = static_cast<int>(std::floor(x - r - t)),
            x1 = static_cast<int>(std::ceil(x + r + t));
  const int y0 = static_cast<int>(std::floor(y - r - t)),
            y1 = static_cast<int>(std::ceil(y + r + t));
  for (int py = std::max(0, y0); py <= std::min(image.height - 1, y1); ++py) {
    for (int px = std::max(0, x0); px <= std::min(image.width - 1, x1); ++px) {
      const double dx = px + 0.5 - x, dy = py + 0.5 - y;
      const double d = std::hypot(dx, dy);
      bool on = std::abs(d - r) <= 0.5 * t;
      if (cross && d <= r) on = on || std::abs(std::abs(dx) - std::abs(dy)) <= 0.7071 * t;
      if (on) std::copy(colour.begin(), colour.end(), image.pixel(px, py));
    }
  }
}

// ---- labels ----

int font_size(int panel_height) { return std::max(12, panel_height / 24); }  // as the panels'

void shade_rect(Image& image, int x0, int y0, int x1, int y1, int keep) {
  for (int y = std::max(0, y0); y < std::min(image.height, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(image.width, x1); ++x) {
      std::uint8_t* p = image.pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(p[c] * keep / 256);
    }
  }
}

void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgb colour) {
  for (int y = std::max(0, y0); y < std::min(image.height, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(image.width, x1); ++x) {
      std::copy(colour.begin(), colour.end(), image.pixel(x, y));
    }
  }
}

struct Line {
  std::string text;
  Rgb colour = kText;
};

// Lines in the top-left corner on a darkened box, as the panels' labels.
void draw_lines(render::Font& font, Image& image, const std::vector<Line>& lines) {
  const int size = font_size(image.height), pad = size / 2, step = size + size / 4;
  int width = 0;
  for (const Line& line : lines) width = std::max(width, font.width(line.text, size));
  shade_rect(image, 0, 0, width + 2 * pad,
             2 * pad + size + step * (static_cast<int>(lines.size()) - 1), 110);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    font.draw(&image, pad, pad + font.ascender(size) + step * static_cast<int>(i), lines[i].text,
              size, lines[i].colour);
  }
}

std::string figure(double value) {
  return std::isfinite(value) ? format_text("%.4g", value) : std::string("n/a");
}

std::string header_text(const Forensics& forensics) {
  const Failure& f = forensics.failure;
  std::string text = (forensics.label.empty() ? std::string("run") : forensics.label) +
                     " failed (" + f.rule + ") at step " + std::to_string(f.step) +
                     format_text(", t = %.4f s", f.time);
  if (f.vertex >= 0) text += ", vertex " + std::to_string(f.vertex);
  text += ": " + f.reason;
  if (std::isfinite(f.value) || std::isfinite(f.bound)) {
    text += " (value " + figure(f.value) + ", bound " + figure(f.bound) + ")";
  }
  return text;
}

}  // namespace

Forensics read_forensics(const fs::path& run_dir, const Model& model) {
  return read_forensics(run_dir, read_run_summary(run_dir), model);
}

Forensics read_forensics(const fs::path& run_dir, const RunSummary& summary, const Model& model) {
  summary.require({SummaryKey::status});
  if (!summary.failure.failed) {
    throw BadInput(one_line(summary.file +
                            ": status is \"ok\", not \"failed\": the run did not fail, so it "
                            "has no forensics to draw"));
  }
  if (!summary.forensics) {
    summary.fail("/forensics", "an object naming the lead-up's file",
                 std::string(summary.has(SummaryKey::forensics) ? "null" : "nothing") +
                     " (a failed run without forensics; run it again with a clothcmp that "
                     "records them)");
  }
  const int n = model.vertex_count();
  summary.check_failure_vertex(n);
  Forensics out;
  out.label = summary.has(SummaryKey::label) ? summary.label : "";
  out.failure = summary.failure;
  const std::string& file = summary.forensics->file;

  const fs::path states_path = run_dir / file;
  out.states = read_states(states_path, summary.forensics_checks(states_path, n));
  if (out.states.empty()) throw BadInput(states_path.string() + ": holds no state");
  for (std::size_t k = 0; k < out.states.size(); ++k) {
    const StoredFrame& state = out.states[k];
    if (state.positions.size() != static_cast<std::size_t>(n)) {
      throw BadInput(states_path.string() + ": " + std::to_string(state.positions.size()) +
                     " vertices, but the run's scene has " + std::to_string(n));
    }
    if (k > 0 && state.frame <= out.states[k - 1].frame) {
      throw BadInput(
          states_path.string() + ": expected states in increasing step order, got step " +
          std::to_string(state.frame) + " after step " + std::to_string(out.states[k - 1].frame));
    }
  }
  const std::int64_t last = out.states.back().frame;
  if (out.failure.step >= 0 && last != out.failure.step) {
    throw BadInput(states_path.string() + ": expected the states to end with the failing step " +
                   std::to_string(out.failure.step) + " (" + summary.file +
                   ", /failure/step), but the last is step " + std::to_string(last));
  }
  if (out.failure.step < 0) out.failure.step = last;
  return out;
}

std::vector<std::size_t> forensics_picks(std::size_t size, int count) {
  std::vector<std::size_t> picks;
  if (size == 0 || count < 1) return picks;
  const std::size_t m = std::min(size, static_cast<std::size_t>(count));
  if (m == 1) return {size - 1};
  for (std::size_t i = 0; i < m; ++i) {
    picks.push_back((i * (size - 1) + (m - 1) / 2) / (m - 1));
  }
  return picks;
}

render::Box bulk_box(std::span<const Vec3> positions) {
  std::array<std::vector<double>, 3> axes;
  for (const Vec3& p : positions) {
    if (!drawable(p)) continue;
    for (int c = 0; c < 3; ++c) axes[c].push_back(p[c]);
  }
  render::Box box;
  if (axes[0].empty()) return box;
  Vec3 q1, q3;
  for (int c = 0; c < 3; ++c) {
    q1[c] = quantile(axes[c], 0.25);
    q3[c] = quantile(axes[c], 0.75);
  }
  const double spread = 3.0 * (q3 - q1).maxCoeff();
  const Vec3 lo = q1 - Vec3::Constant(spread), hi = q3 + Vec3::Constant(spread);
  for (const Vec3& p : positions) {
    if (drawable(p) && (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) {
      box.add(p);
    }
  }
  return box;
}

int forensics_header_height(int panel_height) { return 2 * font_size(panel_height); }

render::Image forensics_picture(const Model& model, const Forensics& forensics,
                                const ForensicsPictureOptions& options) {
  const std::vector<std::size_t> picks = forensics_picks(forensics.states.size(), options.count);
  if (picks.empty()) throw std::invalid_argument("forensics_picture: no state to draw");
  const int w = options.render.panel_width, h = options.render.panel_height;
  std::vector<std::vector<Vec3>> shown;
  for (std::size_t k : picks) shown.push_back(drawable_positions(forensics.states[k].positions));
  const render::Camera camera =
      render::camera_for(camera_box(model, shown), static_cast<double>(w) / h);

  render::Renderer renderer(options.render);
  render::Font font(options.render.font);
  const int count = static_cast<int>(picks.size());
  const int header = forensics_header_height(h);
  Image out(count * w + (count - 1) * kSeparatorWidth, header + h);
  fill_rect(out, 0, 0, out.width, out.height, kSeparator);
  fill_rect(out, 0, 0, out.width, header, kBackground);
  const int size = font_size(h);
  font.draw(&out, size / 2, (header - size) / 2 + font.ascender(size), header_text(forensics), size,
            kFailedText);

  const Failure& failure = forensics.failure;
  const double radius = std::max(5.0, h / 30.0), thickness = std::max(1.5, h / 200.0);
  for (int i = 0; i < count; ++i) {
    const StoredFrame& state = forensics.states[picks[i]];
    const bool failing = picks[i] + 1 == forensics.states.size();
    Image panel = renderer.render_panel(model, {shown[i], "", {}}, camera, 0.0);

    std::vector<Line> lines{
        {format_text("step %lld   t = %.4f s", static_cast<long long>(state.frame), state.time)}};
    if (failing) lines.push_back({"FAILED: " + failure.rule, kFailedText});
    const auto hidden = std::count_if(shown[i].begin(), shown[i].end(),
                                      [](const Vec3& p) { return !p.allFinite(); });
    if (hidden > 0) {
      lines.push_back(
          {format_text("%lld %s not drawn (non-finite or > 1e12 m)", static_cast<long long>(hidden),
                       hidden == 1 ? "vertex" : "vertices")});
    }
    // The failing vertex where it is, or a ring where it last was drawable; drawn over
    // the labels so that a mark near the top-left corner stays whole.
    const int v = failure.vertex;
    std::optional<Mark> mark;
    bool here = false;
    if (v >= 0) {
      std::optional<std::size_t> at;
      for (std::size_t k = picks[i] + 1; k-- > 0;) {
        if (drawable(forensics.states[k].positions[v])) {
          at = k;
          break;
        }
      }
      std::string where = "vertex " + std::to_string(v);
      if (at) {
        here = *at == picks[i];
        mark = mark_at(camera, w, h, forensics.states[*at].positions[v], radius + 2.0 * thickness);
        if (!here) {
          where += " not drawn; ring: step " + std::to_string(forensics.states[*at].frame);
        }
        if (mark && mark->off_view) where += here ? " off view" : ", off view";
      } else {
        where += " not drawn in any state so far";
      }
      lines.push_back({where, failing ? kFailedText : kText});
    }
    draw_lines(font, panel, lines);
    if (mark) {
      draw_mark(panel, mark->x, mark->y, radius, thickness + 2.0, here, kHalo);
      draw_mark(panel, mark->x, mark->y, radius, thickness, here, kFailingVertexColour);
    }
    for (int y = 0; y < h; ++y) {
      std::copy_n(panel.pixel(0, y), 3 * w, out.pixel(i * (w + kSeparatorWidth), header + y));
    }
  }
  return out;
}

fs::path draw_forensics(const Model& model, const Forensics& forensics,
                        const ForensicsPictureOptions& options, const fs::path& dir) {
  const fs::path path = dir / "forensics.png";
  render::write_png(path, forensics_picture(model, forensics, options));
  return path;
}

}  // namespace clothcmp
