#pragma once
// The one vocabulary of figures: every figure clothcmp names, whichever command reports it,
// is one row here with its name, label, unit, whether it is of a pair of runs or of one run,
// and whether it is fold-insensitive. Its users add only what is theirs:
//   - compare's columns (compare/figures/figures.h): how a row is computed, shown, plotted;
//   - regress's baselines (kRegressRunFigures and kRegressPairFigures, core/scene.h);
//   - the sweep's error measures (compare/sweep/measure.h): a row read at a time (averaged
//     over the frames, at the last frame, at the end of a phase).
// It lives in core/ because the scene loader checks the figure names of a scene's regress
// tolerances (core/scene_sections.cpp), and core/ may include nothing of compare/.
// The formulas are in docs/metrics.md; adding a figure is in docs/extending.md.
#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace clothcmp {

// The unit of a figure's value in the files, and how people are shown it.
struct FigureUnit {
  std::string_view si;     // the value's unit in CSV and JSON: "m", "J", "1" (a ratio)
  std::string_view shown;  // the unit of the report and the terminal: "mm", "J", "%"
  double scale = 1.0;      // shown value = scale * value
};
inline constexpr FigureUnit kMetres{"m", "mm", 1e3};
inline constexpr FigureUnit kJoules{"J", "J", 1.0};
inline constexpr FigureUnit kRatio{"1", "%", 100.0};
inline constexpr FigureUnit kVertexIndex{"vertex", "vertex", 1.0};

// A value as the terminal and the report show it, three significant digits in the shown
// unit: shown_number "12.3", shown_with_unit "12.3 mm".
std::string shown_number(const FigureUnit& unit, double value);
std::string shown_with_unit(const FigureUnit& unit, double value);

// What a figure is a figure of: one frame of a pair of runs a and b, or of one run.
enum class FigureOf { pair, run };

// Every figure, in the order of kFigureTable's rows.
enum class FigureId {
  rms,
  mean,
  max,
  max_vertex,
  chamfer,
  hausdorff,
  centre_offset,
  kinetic,
  gravitational,
  elastic,
  total,
  dissipated,
  centre_height,
  drape_coefficient,
  contact_sphere,
  contact_plane,
  min_height,
  max_strain,
  max_penetration,
  penetration_sphere,
  penetration_plane,
  strain_max,
  strain_mean,
  com_x,
  com_y,
  com_z,
};

struct Figure {
  FigureId id;
  // The CSV column, JSON key and regress figure, e.g. "rms". In a figure of each collider or
  // spring kind, "{}" in the name and the label stands for the instance: "contact_sphere{}".
  std::string_view name;
  std::string_view label;  // for people, e.g. "RMS vertex distance"
  FigureUnit unit;
  FigureOf of;
  // The figure does not depend on which vertex lies in which fold: it pairs no vertex of one
  // run with the same vertex of the other, so it still compares runs whose folds differ.
  // Every run figure is (two runs are compared by the difference of their values); of the
  // pair figures, the surface distances and the centre-of-mass offset are, the vertex
  // distances are not.
  bool fold_insensitive = false;
  bool is_index = false;  // an index (a vertex), not a value: written as an integer
};

inline constexpr std::array kFigureTable = {
    Figure{FigureId::rms, "rms", "RMS vertex distance", kMetres, FigureOf::pair},
    Figure{FigureId::mean, "mean", "mean vertex distance", kMetres, FigureOf::pair},
    Figure{FigureId::max, "max", "max vertex distance", kMetres, FigureOf::pair},
    Figure{FigureId::max_vertex, "max_vertex", "vertex of the max distance", kVertexIndex,
           FigureOf::pair, false, /*is_index=*/true},
    Figure{FigureId::chamfer, "chamfer", "Chamfer distance", kMetres, FigureOf::pair, true},
    Figure{FigureId::hausdorff, "hausdorff", "Hausdorff distance", kMetres, FigureOf::pair, true},
    Figure{FigureId::centre_offset, "centre_offset", "centre-of-mass offset", kMetres,
           FigureOf::pair, true},
    Figure{FigureId::kinetic, "kinetic", "kinetic energy", kJoules, FigureOf::run, true},
    Figure{FigureId::gravitational, "gravitational", "gravitational energy", kJoules, FigureOf::run,
           true},
    Figure{FigureId::elastic, "elastic", "elastic energy", kJoules, FigureOf::run, true},
    Figure{FigureId::total, "total", "total energy", kJoules, FigureOf::run, true},
    Figure{FigureId::dissipated, "dissipated", "dissipated energy (initial total - total)", kJoules,
           FigureOf::run, true},
    Figure{FigureId::centre_height, "centre_height", "centre-of-mass height", kMetres,
           FigureOf::run, true},
    Figure{FigureId::drape_coefficient, "drape_coefficient", "drape coefficient", kRatio,
           FigureOf::run, true},
    Figure{FigureId::contact_sphere, "contact_sphere{}", "cloth in contact with sphere {}", kRatio,
           FigureOf::run, true},
    Figure{FigureId::contact_plane, "contact_plane{}", "cloth in contact with plane {}", kRatio,
           FigureOf::run, true},
    Figure{FigureId::min_height, "min_height", "lowest vertex height", kMetres, FigureOf::run,
           true},
    Figure{FigureId::max_strain, "max_strain", "max strain", kRatio, FigureOf::run, true},
    Figure{FigureId::max_penetration, "max_penetration", "max penetration", kMetres, FigureOf::run,
           true},
    Figure{FigureId::penetration_sphere, "penetration_sphere{}", "penetration into sphere {}",
           kMetres, FigureOf::run, true},
    Figure{FigureId::penetration_plane, "penetration_plane{}", "penetration below plane {}",
           kMetres, FigureOf::run, true},
    Figure{FigureId::strain_max, "strain_max_{}", "max strain of {} springs", kRatio, FigureOf::run,
           true},
    Figure{FigureId::strain_mean, "strain_mean_{}", "mean strain of {} springs", kRatio,
           FigureOf::run, true},
    Figure{FigureId::com_x, "com_x", "centre-of-mass x", kMetres, FigureOf::run, true},
    Figure{FigureId::com_y, "com_y", "centre-of-mass y", kMetres, FigureOf::run, true},
    Figure{FigureId::com_z, "com_z", "centre-of-mass z", kMetres, FigureOf::run, true},
};

// The row of `id`.
constexpr const Figure& figure(FigureId id) { return kFigureTable[static_cast<std::size_t>(id)]; }

// The rows are in FigureId's order, so that figure(id) is the row of id.
static_assert([] {
  for (std::size_t i = 0; i < kFigureTable.size(); ++i) {
    if (static_cast<std::size_t>(kFigureTable[i].id) != i) return false;
  }
  return true;
}());

// Names a figure had in files written before this table: regress's baselines and a scene's
// regress tolerances still read with them, as the figure's name now.
struct OldFigureName {
  std::string_view name;
  FigureId figure;
};
inline constexpr OldFigureName kOldFigureNames[] = {
    {"vertex_rms", FigureId::rms},
    {"vertex_max", FigureId::max},
};

// The figure named `name` (its name, or an old name), or null.
const Figure* find_figure(std::string_view name);
// `name` as the table names it now: an old name's figure's name; any other name as it is.
std::string_view current_figure_name(std::string_view name);

}  // namespace clothcmp
