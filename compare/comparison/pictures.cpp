#include "compare/comparison/pictures.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include "compare/run/program.h"
#include "compare/run/progress.h"
#include "core/json_input.h"
#include "core/metrics.h"
#include "core/run_files.h"
#include "core/text.h"

namespace clothcmp {

namespace {

// Frames every run reached.
std::size_t common_frames(const std::vector<SampledRun>& runs) {
  std::size_t reached = runs.empty() ? 0 : runs.front().positions.size();
  for (const SampledRun& run : runs) reached = std::min(reached, run.positions.size());
  return reached;
}

}  // namespace

void check_picture_frames(std::int64_t last, const std::vector<std::int64_t>& chosen,
                          const std::string& source) {
  for (std::int64_t f : chosen) {
    if (f < 0 || f > last) {
      throw BadInput(source + ": frame " + std::to_string(f) + " is not a frame of the runs" +
                     (last < 0 ? std::string(", which have no frames")
                               : "; expected a frame in [0, " + std::to_string(last) + "]"));
    }
  }
}

void check_picture_frames(const std::vector<SampledRun>& runs,
                          const std::vector<std::int64_t>& chosen, const std::string& source) {
  std::size_t longest = 0;
  for (const SampledRun& run : runs) longest = std::max(longest, run.positions.size());
  check_picture_frames(static_cast<std::int64_t>(longest) - 1, chosen, source);
}

namespace {

// The frame at which a vertex of some run is farthest from the same vertex of the first
// run: where the runs differ most, which first, middle and last frames may all miss.
std::int64_t largest_distance_frame(const std::vector<SampledRun>& runs, std::size_t reached) {
  std::int64_t best_frame = 0;
  double best = -1.0;
  for (std::size_t k = 0; k < reached; ++k) {
    for (std::size_t r = 1; r < runs.size(); ++r) {
      const std::vector<double> d = vertex_distances(runs[0].positions[k], runs[r].positions[k]);
      const auto farthest = std::max_element(d.begin(), d.end());
      if (farthest != d.end() && *farthest > best) {
        best = *farthest;
        best_frame = static_cast<std::int64_t>(k);
      }
    }
  }
  return best_frame;
}

}  // namespace

std::vector<std::int64_t> picture_frames(const std::vector<SampledRun>& runs,
                                         const std::vector<std::int64_t>& chosen) {
  check_picture_frames(runs, chosen, "--frames");
  const std::size_t reached = common_frames(runs);
  if (reached == 0) return {};
  const auto last = static_cast<std::int64_t>(reached - 1);
  std::vector<std::int64_t> frames;
  if (chosen.empty()) {
    frames = {0, last / 2, last, largest_distance_frame(runs, reached)};
  } else {
    for (std::int64_t f : chosen) frames.push_back(std::min(f, last));
  }
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  return frames;
}

namespace {

// Heat values of every panel at one frame: the first run against the second, every
// other run against the first.
std::vector<std::vector<double>> frame_heat(const std::vector<SampledRun>& runs, std::size_t k) {
  std::vector<std::vector<double>> heat(runs.size());
  if (runs.size() < 2) return heat;
  heat[0] = vertex_distances(runs[0].positions[k], runs[1].positions[k]);
  for (std::size_t r = 1; r < runs.size(); ++r) {
    heat[r] = vertex_distances(runs[r].positions[k], runs[0].positions[k]);
  }
  return heat;
}

render::Image frame_picture(render::Renderer& renderer, const Model& model,
                            const std::vector<SampledRun>& runs, std::size_t k, bool heatmap,
                            const render::Camera& camera) {
  const std::vector<std::vector<double>> heat =
      heatmap ? frame_heat(runs, k) : std::vector<std::vector<double>>(runs.size());
  std::vector<render::Panel> panels;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    char label[160];
    std::snprintf(label, sizeof label, "%s   t = %.3f s", runs[r].record.label.c_str(),
                  runs[r].record.samples[k].time);
    panels.push_back({runs[r].positions[k], label, heat[r]});
  }
  return renderer.side_by_side(model, panels, camera);
}

// A camera fitted to the given frames of every run.
render::Camera common_camera(const Model& model, const std::vector<SampledRun>& runs,
                             const std::vector<std::size_t>& frames,
                             const render::RenderOptions& options) {
  render::Box box;
  for (const SampledRun& run : runs) {
    for (std::size_t k : frames) box.add(render::scene_box(model, run.positions[k]));
  }
  return render::camera_for(box, static_cast<double>(options.panel_width) / options.panel_height);
}

// `path` for an ffmpeg image-sequence pattern: a literal '%' is written "%%".
std::string escape_percent(const std::string& path) {
  std::string out;
  for (char c : path) {
    if (c == '%') out += '%';
    out += c;
  }
  return out;
}

// The animation, into `files`: animation.mp4 when ffmpeg is found (its frames drawn into a
// scratch directory removed afterwards), else, or when ffmpeg fails, animation/ of PNGs.
void write_animation(render::Renderer& renderer, const Model& model,
                     const std::vector<SampledRun>& runs, const PictureOptions& options,
                     const render::Camera& camera, const std::filesystem::path& dir,
                     FileSet& files) {
  namespace fs = std::filesystem;
  const std::size_t reached = common_frames(runs);
  const fs::path ffmpeg = find_program("ffmpeg");
  const bool encode = !ffmpeg.empty();
  const fs::path frames_dir = files.add_directory(dir / "animation");
  ProgressBar bar("animation", static_cast<std::int64_t>(reached), options.progress);
  for (std::size_t k = 0; k < reached; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu.png", k);
    render::write_png(frames_dir / name,
                      frame_picture(renderer, model, runs, k, options.heatmap, camera));
    bar.update(static_cast<std::int64_t>(k + 1));
  }
  bar.finish();
  if (!encode) {
    std::cerr << "clothcmp: ffmpeg not found: the animation's frames are in "
              << (dir / "animation").string() << "\n";
    return;
  }
  const double fps =
      1.0 / (runs.front().record.samples.size() > 1
                 ? runs.front().record.samples[1].time - runs.front().record.samples[0].time
                 : 1.0 / 30.0);
  // Absolute paths, so that no path is read as an option ("-x") or a protocol ("a:b").
  const fs::path movie = fs::absolute(files.add_written_elsewhere(dir / "animation.mp4"));
  const fs::path log = dir / (".ffmpeg.log.tmp-" + std::to_string(::getpid()));
  const RemoveOnSignal log_on_signal(log, RemoveOnSignal::Kind::file);
  // yuv420p needs even sizes; the pad keeps any panel size playable everywhere.
  const std::string failure =
      run_program(ffmpeg,
                  {"-nostdin", "-loglevel", "error", "-y", "-framerate",
                   std::to_string(static_cast<int>(fps + 0.5)), "-i",
                   escape_percent(fs::absolute(frames_dir).string()) + "/frame_%04d.png", "-vf",
                   "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                   "-bitexact", "-f", "mp4", movie.string()},
                  log);
  std::error_code ignored;
  fs::remove(log, ignored);
  if (!failure.empty()) {
    files.drop(dir / "animation.mp4");  // the frames are kept, as without ffmpeg
    std::cerr << "clothcmp: ffmpeg failed to encode the animation (" << one_line(failure)
              << "); its frames are in " << (dir / "animation").string() << "\n";
    return;
  }
  files.drop(dir / "animation");  // the movie holds the frames
}

}  // namespace

void remove_older_pictures(const std::filesystem::path& dir, FileSet& files) {
  namespace fs = std::filesystem;
  std::error_code error;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.starts_with("side_by_side_") && name.ends_with(".png")) {
      files.remove_on_commit(it->path());
    }
  }
  for (const char* name : {"animation.mp4", "animation"}) {
    if (fs::exists(fs::symlink_status(dir / name, error))) files.remove_on_commit(dir / name);
  }
}

std::vector<ReportImage> draw_pictures(const Model& model, const std::vector<SampledRun>& runs,
                                       const PictureOptions& options,
                                       const std::filesystem::path& dir, FileSet& files) {
  std::vector<ReportImage> images;
  remove_older_pictures(dir, files);
  const std::vector<std::int64_t> frames = picture_frames(runs, options.frames);
  if (frames.empty()) return images;
  render::Renderer renderer(options.render);
  for (std::int64_t frame : frames) {
    // One camera for the panels of a picture, fitted to that frame of every run.
    const auto k = static_cast<std::size_t>(frame);
    const render::Camera camera = common_camera(model, runs, {k}, options.render);
    const render::Image image = frame_picture(renderer, model, runs, k, options.heatmap, camera);
    const std::string png = render::encode_png(image);
    char name[48];
    std::snprintf(name, sizeof name, "side_by_side_%04lld.png", static_cast<long long>(frame));
    files.add(dir / name, png);
    char caption[96];
    std::snprintf(caption, sizeof caption, "frame %lld, t = %.3f s", static_cast<long long>(frame),
                  runs.front().record.samples[k].time);
    images.push_back({caption, png});
  }
  if (options.animation) {
    // The animation keeps one camera, fitted to every frame.
    std::vector<std::size_t> all_frames(common_frames(runs));
    for (std::size_t k = 0; k < all_frames.size(); ++k) all_frames[k] = k;
    write_animation(renderer, model, runs, options,
                    common_camera(model, runs, all_frames, options.render), dir, files);
  }
  return images;
}

}  // namespace clothcmp
