#pragma once
// The pictures of a comparison: side_by_side_<frame>.png for chosen frames and an
// animation of every frame, one panel per run, drawn by compare/draw/render.h.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/comparison/report.h"
#include "compare/draw/render.h"
#include "core/file_set.h"
#include "core/model.h"

namespace clothcmp {

struct PictureOptions {
  render::RenderOptions render;
  std::vector<std::int64_t> frames;  // frames to draw; empty = picture_frames()'s default
  bool heatmap = false;              // colour vertices by their distance to the other run
  bool animation = false;            // also animation.mp4 (ffmpeg) or animation/*.png
  bool progress = false;
};

// Throws BadInput naming `source` (the flag or field that chose the frames) and the
// allowed range [0, last] unless every chosen frame is in it. The second form takes `last`
// from the runs: the last frame of the longest; the first is for runs not yet simulated
// (last: the model's frame_count).
void check_picture_frames(std::int64_t last, const std::vector<std::int64_t>& chosen,
                          const std::string& source);
void check_picture_frames(const std::vector<SampledRun>& runs,
                          const std::vector<std::int64_t>& chosen, const std::string& source);

// The frames drawn: the chosen ones, or first, middle, last and the frame where a vertex is
// farthest from its counterpart in the first run. A chosen frame past the
// end of a run that stopped early is drawn at the last frame every run reached; one that
// no run has throws BadInput (check_picture_frames).
std::vector<std::int64_t> picture_frames(const std::vector<SampledRun>& runs,
                                         const std::vector<std::int64_t>& chosen);

// Adds the pictures an older command left in `dir` (side_by_side_*.png, the animation) to
// the removals of `files`: those drawn again are replaced, the others removed on commit.
void remove_older_pictures(const std::filesystem::path& dir, FileSet& files);

// Adds side_by_side_<frame>.png (and the animation) in `dir` to `files`, committed by the
// caller with its other outputs, and the pictures an older command left there that this
// one does not draw to its removals; returns the pictures for the report. Every panel of
// a picture uses one camera, fitted to that frame of every run; the animation one fitted
// to all frames.
std::vector<ReportImage> draw_pictures(const Model& model, const std::vector<SampledRun>& runs,
                                       const PictureOptions& options,
                                       const std::filesystem::path& dir, FileSet& files);

}  // namespace clothcmp
