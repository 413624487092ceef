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

// The whole page. Deterministic: the same arguments give the same bytes. `extra_sections`
// (HTML, e.g. the verdict of compare/verdict/refinement.h, with id "verdict") go after the summary.
std::string report_html(const SceneDef& scene, const Model& model,
                        const std::vector<SampledRun>& runs, const std::vector<PairSeries>& pairs,
                        const std::vector<ReportImage>& images,
                        std::string_view extra_sections = {});

}  // namespace clothcmp
