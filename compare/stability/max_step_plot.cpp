#include "compare/stability/max_step_plot.h"

#include <cmath>

#include "core/run_files.h"

namespace clothcmp {

WorkPrecisionPlot max_step_plot(const MaxStepStudy& study) {
  WorkPrecisionPlot plot;
  plot.title = "Max stable step against ks" +
               (study.scene_name.empty() ? std::string() : ": " + study.scene_name);
  plot.x_label = "ks (N/m)";
  plot.marker_legend = false;  // no Pareto front here; a lower bound has its own tooltip
  plot.y_label = "max stable step (ms)";
  plot.y_scale = 1e3;
  std::vector<WorkPrecisionCurve> bounds(study.runs.size());
  for (std::size_t r = 0; r < study.runs.size(); ++r) {
    WorkPrecisionCurve curve;
    curve.name = study.runs[r].label;
    bounds[r].name = study.runs[r].label + ": 2/omega_max";
    bounds[r].dashed = true;
    for (const MaxStepPoint& p : study.steps) {
      if (p.run != r) continue;
      WorkPrecisionPoint point;
      point.cost = p.ks;
      point.error = p.search.stable_dt;
      point.failed = !(p.search.stable_dt > 0.0);
      point.label =
          curve.name + " at ks " + format_double(p.ks) + ": " +
          (point.failed ? "no stable step found" : format_double(p.search.stable_dt * 1e3) + " ms");
      if (!point.failed && !std::isfinite(p.search.unstable_dt)) {
        point.label += ", stable at every step tried (a lower bound)";
      }
      const std::string limit = step_limit(p);
      if (!limit.empty()) point.label += "; limit: " + limit;
      curve.points.push_back(point);
      if (std::isfinite(p.bound)) {
        bounds[r].points.push_back({p.ks, p.bound, false, false,
                                    "2/omega_max at ks " + format_double(p.ks) + ": " +
                                        format_double(p.bound * 1e3) + " ms"});
      }
    }
    plot.curves.push_back(std::move(curve));
  }
  bool shared = true;
  for (const WorkPrecisionCurve& b : bounds) {
    shared = shared && b.points.size() == bounds[0].points.size();
    for (std::size_t i = 0; shared && i < b.points.size(); ++i) {
      shared = b.points[i].cost == bounds[0].points[i].cost &&
               b.points[i].error == bounds[0].points[i].error;
    }
  }
  if (shared && !bounds.empty()) {
    bounds.resize(1);
    bounds[0].name = "2/omega_max (Gershgorin)";
  }
  for (WorkPrecisionCurve& b : bounds) {
    if (!b.points.empty()) plot.curves.push_back(std::move(b));
  }
  return plot;
}

std::string max_step_svg(const MaxStepStudy& study) {
  return work_precision_svg(max_step_plot(study));
}

}  // namespace clothcmp
