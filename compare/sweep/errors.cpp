#include "compare/sweep/errors.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/metrics.h"

namespace clothcmp {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

ErrorAccumulator::ErrorAccumulator(const Model& model, const FrameStore* reference)
    : model_(model), reference_(reference) {}

void ErrorAccumulator::add(std::int64_t frame, std::span<const Vec3> positions) {
  last_.assign(positions.begin(), positions.end());
  ++frames_;
  if (!reference_ || frame >= static_cast<std::int64_t>(reference_->size())) {
    reference_short_ = true;
    rms_series_.push_back(kNaN);
    return;
  }
  const std::span<const Vec3> ref = (*reference_)[frame];
  const double rms = vertex_distance(ref, positions).rms;
  rms_series_.push_back(rms);
  if (frame > 0) {
    rms_sum_ += rms;
    centre_sum_ +=
        std::abs(centre_of_mass_height(model_, positions) - centre_of_mass_height(model_, ref));
  }
  rms_last_ = rms;
}

ErrorFigures ErrorAccumulator::finish() const {
  const std::int64_t n = model_.frame_count;
  if (reference_short_ || frames_ != n + 1) return {};
  ErrorFigures out;
  out.rms_mean = n > 0 ? rms_sum_ / static_cast<double>(n) : rms_last_;
  out.rms_last = rms_last_;
  out.centre_height = n > 0 ? centre_sum_ / static_cast<double>(n) : 0.0;
  const auto finite = [](std::span<const Vec3> x) {
    return std::all_of(x.begin(), x.end(), [](const Vec3& p) { return p.allFinite(); });
  };
  const std::span<const Vec3> ref = (*reference_)[n];
  const bool comparable = finite(ref) && finite(last_);
  out.chamfer_last = comparable ? surface_distance(model_, ref, last_).chamfer : kNaN;
  out.drape_last = comparable ? std::abs(drape_figures(model_, last_).coefficient -
                                         drape_figures(model_, ref).coefficient)
                              : kNaN;
  return out;
}

RunPhases sweep_phases(const Model& model, std::span<const double> times,
                       std::span<const double> kinetic, const FrameStore& frames) {
  const std::size_t n = std::min({times.size(), kinetic.size(), frames.size()});
  std::vector<double> contact(n);
  for (std::size_t k = 0; k < n; ++k) contact[k] = contact_areas(model, frames[k]).any_area;
  return run_phases(times.first(n), kinetic.first(n), contact);
}

void set_phase_errors(ErrorFigures& figures, std::span<const double> rms_series,
                      const RunPhases& phases) {
  for (const MeasureDefinition& m : kMeasures) {
    if (m.at != MeasuredAt::end_of_phase) continue;
    const FrameRange& range = phases.*m.phase_range;
    const bool known = std::isfinite(figures.rms_mean) && !range.empty() &&
                       static_cast<std::size_t>(range.end - 1) < rms_series.size();
    figures.*m.value = known ? rms_series[range.end - 1] : kNaN;
  }
}

}  // namespace clothcmp
