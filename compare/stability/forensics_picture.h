#pragma once
// The lead-up of a failed run (`clothcmp render RUN_DIR --forensics`): states picked
// evenly from the run's forensics.bin, ending with the failing one, drawn side by side
// in forensics.png with the failing vertex marked, each panel labelled with its step and
// time, under a header naming the rule and the reason.
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "compare/draw/render.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/solver.h"

namespace clothcmp {

struct RunSummary;

// A failed run's forensics: its failure and the states before it.
struct Forensics {
  std::string label;  // the run's label ("" when the summary has none)
  Failure failure;    // summary.json's "failure"; value and bound NaN where it has null
  std::vector<StoredFrame> states;  // oldest first; `frame` holds the STEP; the last failed
};

// Reads RUN_DIR/summary.json (status "failed", its "failure" and "forensics" fields) and
// the forensics file it names, for `model`'s vertices. Throws BadInput naming the file
// and the field for a run that did not fail or has no forensics, a missing or mistyped
// field, a defective file, or states that do not end with the failing step.
Forensics read_forensics(const std::filesystem::path& run_dir, const Model& model);
// The same with RUN_DIR's summary already read (read_run_summary of compare/run/run_dir.h).
Forensics read_forensics(const std::filesystem::path& run_dir, const RunSummary& summary,
                         const Model& model);

// Indices of min(count, size) states spread evenly over [0, size), the first and the
// last (size - 1) included; count >= 1.
std::vector<std::size_t> forensics_picks(std::size_t size, int count);

// The box the camera frames for one state: the vertices within three interquartile
// ranges (the largest axis's) of the quartiles on every axis, so that a few vertices
// flung a kilometre away do not shrink the cloth to a pixel. Empty when no vertex is
// finite.
render::Box bulk_box(std::span<const Vec3> positions);

struct ForensicsPictureOptions {
  render::RenderOptions render;
  int count = 6;  // states drawn, ending with the failing one
};

// Colour of the failing vertex's mark: a ring with a cross where the vertex is, a ring
// alone where it last was finite when the state drawn has it non-finite.
inline constexpr std::array<std::uint8_t, 3> kFailingVertexColour{230, 30, 30};

// The picture: a header line (the run, the rule, the reason, the value and bound), then
// the picked states left to right, panel_width x panel_height each, 2 px apart, one
// camera for all, fitted to the first panel's bulk box (and the spheres) and grown by
// later panels' bulk boxes up to twice its radius. Triangles with a non-finite corner,
// or a coordinate beyond 1e12 m, are not drawn.
render::Image forensics_picture(const Model& model, const Forensics& forensics,
                                const ForensicsPictureOptions& options);

// Height in px of the picture's header for panels `panel_height` high.
int forensics_header_height(int panel_height);

// Writes forensics_picture() to DIR/forensics.png atomically and returns its path.
std::filesystem::path draw_forensics(const Model& model, const Forensics& forensics,
                                     const ForensicsPictureOptions& options,
                                     const std::filesystem::path& dir);

}  // namespace clothcmp
