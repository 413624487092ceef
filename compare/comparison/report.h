#pragma once
// report.html of `clothcmp compare`: one self-contained page (pictures as data: URIs,
// plots as inline SVG, no script and no external resource) with the scene, every run's
// settings, plots against time and the summary table of summary.json.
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

// What the comparison concluded, as HTML sections from compare/verdict/.
struct ReportSections {
  std::string summary_card;  // first: the conclusion per pair (id "summary-card")
  std::string verdict;       // after the pictures: the verdict tables (id "verdict"), the
                             // matched model and the warnings
  std::string animation;     // the animation file's name beside report.html, "" for none
};

// The whole page, the answer first: the summary card, the pictures (and the animation's
// link), the verdict, the plots, the tables of figures, then the scene and each run's
// settings, collapsed. Deterministic: the same arguments give the same bytes.
std::string report_html(const SceneDef& scene, const Model& model,
                        const std::vector<SampledRun>& runs, const std::vector<PairSeries>& pairs,
                        const std::vector<ReportImage>& images,
                        const ReportSections& sections = {});

}  // namespace clothcmp
