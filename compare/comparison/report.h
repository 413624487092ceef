#pragma once
// report.html of `clothcmp compare`: one self-contained page (pictures as data: URIs,
// plots as inline SVG, no script and no external resource) with the scene, every run's
// settings, plots against time and the summary table of summary.json.
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/draw/html.h"
#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {

// A picture to show, e.g. one side_by_side_<frame>.png.
struct ReportImage {
  std::string caption;
  std::string png_bytes;  // the PNG file's content
};

// The error bands of one pair: per pair figure (its name, e.g. "rms"), the half-width
// e_a + e_b of its error bar at each frame index of the pair (SI, the figure's unit; NaN
// where either run has no error bar).
using PairErrorBands = std::map<std::string, std::vector<double>>;

// What the comparison concluded, as HTML sections from compare/verdict/.
struct ReportSections {
  std::string summary_card;  // first: the conclusion per pair (id "summary-card")
  std::string verdict;       // after the pictures: the verdict tables (id "verdict"), the
                             // matched model and the warnings
  std::string animation;     // the animation file's name beside report.html, "" for none
  // Per pair, in the order of the pairs: the bands drawn around its line in the plots of
  // its pair figures, where finite. Empty, or a pair or figure missing: no band.
  std::vector<PairErrorBands> error_bands;
};

// The whole page, the answer first: the summary card, the pictures (and the animation's
// link), the verdict, the plots, the tables of figures, then the scene and each run's
// settings, collapsed. Every plot against time is shaded with the phases of the first run
// (fall, impact, settling, rest) and takes a log axis when its values call for one
// (AxisScale::automatic). Deterministic: the same arguments give the same bytes.
std::string report_html(const SceneDef& scene, const Model& model,
                        const std::vector<SampledRun>& runs, const std::vector<PairSeries>& pairs,
                        const std::vector<ReportImage>& images,
                        const ReportSections& sections = {});

}  // namespace clothcmp
