#pragma once
// The conclusion first: a few lines per pair that open the terminal's output and the
// report's summary card. What differs (at the last frame and in any phase, energies
// included), what agrees within informative bars, what the bars could not resolve, what
// gave no verdict and why, where the bars came from, what makes up the gap (the matched
// model's terms), and the command that would resolve what is left open.
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/verdict/matched.h"
#include "compare/verdict/verdict_tables.h"

namespace clothcmp {

struct PairHeadline {
  std::string title;               // "mycloth vs bullet-deformable at t = 3.000 s"
  std::vector<std::string> lines;  // "differ: ...", "agree: ...", "model: ...", "next: ..."
};

// One headline per pair with frames. `scene_path`: the scene file, for the commands of the
// "next:" line ("" when the comparison read saved runs).
std::vector<PairHeadline> pair_headlines(const VerdictSources& sources,
                                         const std::vector<PairSeries>& pairs,
                                         const MatchedReport& matched,
                                         const std::string& scene_path);

std::string headlines_text(const std::vector<PairHeadline>& headlines);
// The report's summary card (<section id="summary-card">).
std::string headlines_html(const std::vector<PairHeadline>& headlines);

}  // namespace clothcmp
