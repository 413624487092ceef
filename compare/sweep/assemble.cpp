#include "compare/sweep/assemble.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "compare/sweep/pareto.h"
#include "compare/verdict/observed_order.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// Wall seconds per simulated second, the median over the repeats.
double cost_of(const RunOutcome& outcome) {
  std::vector<double> per_second;
  for (double w : outcome.wall_seconds)
    per_second.push_back(outcome.simulated_seconds > 0 ? w / outcome.simulated_seconds : kNaN);
  return median(per_second);
}

// A run's errors against its family's reference, with the phase figures read at the
// reference's `phases`.
ErrorFigures errors_of(const RunOutcome& outcome, const RunPhases& phases) {
  ErrorFigures errors = outcome.failed ? ErrorFigures{} : outcome.errors;
  set_phase_errors(errors, outcome.rms_series, phases);
  return errors;
}

const RunOutcome& reference_outcome(const SweepGrid& grid, const std::vector<RunOutcome>& outcomes,
                                    int family) {
  return outcomes[grid.reference_run(family)];
}

// The phases of each family's reference, where the rms_<phase> figures are read.
std::vector<RunPhases> reference_phases(const SweepGrid& grid,
                                        const std::vector<RunOutcome>& outcomes,
                                        const Model& model) {
  std::vector<RunPhases> phases(grid.families.size());
  for (std::size_t f = 0; f < grid.families.size(); ++f) {
    const RunOutcome& ref = reference_outcome(grid, outcomes, static_cast<int>(f));
    if (!ref.failed) phases[f] = sweep_phases(model, ref.times, ref.kinetic, ref.frames);
  }
  return phases;
}

// One point per ladder run, in grid order.
std::vector<SweepPoint> ladder_points(const SweepGrid& grid,
                                      const std::vector<RunOutcome>& outcomes,
                                      const std::vector<RunPhases>& phases, const Model& model) {
  std::vector<SweepPoint> points;
  for (std::size_t r = 0; r < grid.runs.size(); ++r) {
    const SweepRun& run = grid.runs[r];
    const std::vector<int>& ladder = grid.families[run.family].ladder;
    if (std::find(ladder.begin(), ladder.end(), run.steps) == ladder.end()) continue;
    const RunOutcome& o = outcomes[r];
    SweepPoint p;
    p.run = static_cast<int>(r);
    p.family = run.family;
    p.steps = run.steps;
    p.label = run.spec.label;
    p.failed = o.failed;
    p.failure = o.failure;
    p.errors = errors_of(o, phases[run.family]);
    p.order = ErrorFigures{};
    p.cost = cost_of(o);
    const double wall = median(o.wall_seconds);
    p.us_per_step = o.steps > 0 ? 1e6 * wall / static_cast<double>(o.steps) : kNaN;
    p.ns_per_vertex_step = p.us_per_step * 1e3 / model.vertex_count();
    p.repeats = static_cast<int>(o.wall_seconds.size());
    points.push_back(p);
  }
  return points;
}

// Each point's observed order from the previous rung of the same family.
void set_rung_orders(std::vector<SweepPoint>& points) {
  for (std::size_t i = 1; i < points.size(); ++i) {
    SweepPoint& p = points[i];
    const SweepPoint& q = points[i - 1];
    if (q.family != p.family) continue;
    const double h = std::log(static_cast<double>(p.steps) / q.steps);
    for (ErrorMeasure m : kAllMeasures)
      p.order.at(m) = observed_order(std::log(q.errors.value(m) / p.errors.value(m)), h);
  }
}

// Family `f`'s reference: its run, its change from the check run, its ladder's smallest
// errors.
SweepReference family_reference(const SweepGrid& grid, const std::vector<RunOutcome>& outcomes,
                                const std::vector<RunPhases>& phases,
                                const std::vector<SweepPoint>& points, int f) {
  // A family with a twin takes the twin's reference and check (compare/sweep/twin.h).
  const int owner = grid.families[f].twin >= 0 ? grid.families[f].twin : f;
  const SweepFamily& family = grid.families[owner];
  SweepReference ref;
  ref.family = f;
  ref.twin = owner == f ? -1 : owner;
  ref.steps = family.reference_steps;
  const int r = grid.reference_run(f);
  ref.label = grid.runs[r].spec.label;
  ref.failed = outcomes[r].failed;
  ref.failure = outcomes[r].failure;
  ref.cost = cost_of(outcomes[r]);
  ref.check_steps = family.check_steps;
  const int c = family.check_steps > 0 ? grid.find(owner, family.check_steps) : -1;
  ref.change = c >= 0 && !outcomes[c].failed && !ref.failed ? errors_of(outcomes[c], phases[f])
                                                            : ErrorFigures{};
  ref.phases = phases[f];
  ref.smallest = ErrorFigures{};
  for (const SweepPoint& p : points) {
    if (p.family != ref.family || p.failed) continue;
    for (ErrorMeasure m : kAllMeasures) {
      double& s = ref.smallest.at(m);
      const double e = p.errors.value(m);
      if (std::isfinite(e) && !(s <= e)) s = e;
    }
  }
  return ref;
}

// Every pair of families' references against each other; a Bullet family and its twin,
// which share one reference, by the twin check's gap at the Bullet family's finest step.
std::vector<SweepDiscrepancy> discrepancies(const SweepGrid& grid,
                                            const std::vector<RunOutcome>& outcomes,
                                            const std::vector<RunPhases>& phases,
                                            const Model& model,
                                            const std::vector<SweepTwin>& twins) {
  std::vector<SweepDiscrepancy> out;
  for (std::size_t a = 0; a < grid.families.size(); ++a) {
    for (std::size_t b = a + 1; b < grid.families.size(); ++b) {
      SweepDiscrepancy d;
      d.a = static_cast<int>(a);
      d.b = static_cast<int>(b);
      const auto twin = std::find_if(twins.begin(), twins.end(), [&](const SweepTwin& t) {
        return (t.bullet == d.a && t.mycloth == d.b) || (t.bullet == d.b && t.mycloth == d.a);
      });
      if (twin != twins.end()) {
        d.figures = twin->gap;
        out.push_back(d);
        continue;
      }
      const RunOutcome& ra = reference_outcome(grid, outcomes, d.a);
      const RunOutcome& rb = reference_outcome(grid, outcomes, d.b);
      if (ra.failed || rb.failed) {
        d.figures = ErrorFigures{};
      } else {
        ErrorAccumulator acc(model, &ra.frames);
        for (std::size_t k = 0; k < rb.frames.size(); ++k)
          acc.add(static_cast<std::int64_t>(k), rb.frames[k]);
        d.figures = acc.finish();
        set_phase_errors(d.figures, acc.rms_series(), phases[a]);
      }
      out.push_back(d);
    }
  }
  return out;
}

// The front on the verdict's measure (the default, or the one it chose).
void mark_front(SweepResult& result) {
  std::vector<double> cost, error;
  for (const SweepPoint& p : result.points) {
    cost.push_back(p.cost);
    error.push_back(p.failed ? kNaN : p.errors.value(result.verdict.measure));
  }
  const std::vector<bool> front = pareto_front(cost, error);
  for (std::size_t i = 0; i < result.points.size(); ++i) result.points[i].pareto = front[i];
}

}  // namespace

SweepResult assemble_sweep(const SweepScene& scene, const SweepGrid& grid,
                           const SweepSettings& settings, std::vector<RunOutcome>& outcomes,
                           const Model& model, bool collected) {
  SweepResult result;
  result.scene_name = scene.name;
  result.settings = settings;
  result.families = grid.families;
  result.collected = collected;
  result.vertices = model.vertex_count();
  result.frames_per_second = scene.scene.simulation.frames_per_second;
  const std::vector<RunPhases> phases = reference_phases(grid, outcomes, model);
  result.points = ladder_points(grid, outcomes, phases, model);
  set_rung_orders(result.points);
  for (std::size_t f = 0; f < grid.families.size(); ++f) {
    result.references.push_back(
        family_reference(grid, outcomes, phases, result.points, static_cast<int>(f)));
  }
  result.twins = sweep_twins(grid, outcomes, model);
  result.discrepancies = discrepancies(grid, outcomes, phases, model, result.twins);
  result.orders = family_orders(result);
  result.same = same_models(result);
  result.verdict = sweep_verdict(result);
  mark_front(result);
  return result;
}

}  // namespace clothcmp
