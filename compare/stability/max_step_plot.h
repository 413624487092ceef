#pragma once
// The max stable step against ks, log-log: one curve per run (integrator) of a max step study
// (compare/stability/max_step.h) and the explicit bound 2 / omega_max dashed. Drawn as a
// work-precision plot (compare/draw/work_precision_plot.h), so it looks like the sweep's.
#include <string>

#include "compare/draw/work_precision_plot.h"
#include "compare/stability/max_step.h"

namespace clothcmp {

// The plot's content: x = ks (N/m), y = the largest stable step (shown in ms). A search that
// found no unstable step is drawn at the largest step it tried (a lower bound; its tooltip
// says so); one that found no stable step is marked failed. One dashed bound curve when every
// run has the same bound, else one per run.
WorkPrecisionPlot max_step_plot(const MaxStepStudy& study);

// An inline <svg> element (no script, no external resource). Pure.
std::string max_step_svg(const MaxStepStudy& study);

}  // namespace clothcmp
