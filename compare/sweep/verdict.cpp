#include "compare/sweep/verdict.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "compare/sweep/result.h"
#include "compare/verdict/refinement.h"
#include "core/text.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The smallest of 1, 2, 5 x 10^k at or above `value`.
double round_up_125(double value) {
  if (!(value > 0) || !std::isfinite(value)) return value;
  const double decade = std::pow(10.0, std::floor(std::log10(value)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade >= value * (1 - 1e-12)) return m * decade;
  }
  return 10 * decade;
}

std::string step_text(const SweepResult& result, int steps) {
  return format_text("dt 1/%g s (%d steps per frame)", result.frames_per_second * steps, steps);
}

std::string order_text(double order) {
  return std::isfinite(order) ? format_text("%.2f", order) : std::string("none");
}

// The phase a phase measure reads when the reference run does not have it, else null.
const char* missing_phase(const SweepReference& ref, ErrorMeasure measure) {
  const MeasureDefinition& m = measure_definition(measure);
  if (m.at != MeasuredAt::end_of_phase || !(ref.phases.*m.phase_range).empty()) return nullptr;
  return m.phase.data();
}

// Why a family is left out of a verdict on a measure, in full (the notes) and in short (the
// verdict line); both empty when it qualifies.
struct LeftOut {
  std::string full;
  std::string brief;
};

// The --reference-factor that would bring a reference's change under the rule, at the
// expected order: the change goes as (reference step)^order, and a twin's reference step
// as 1 / factor^2 (twin.h). NaN when there is nothing to scale.
double factor_needed(const SweepResult& result, const SweepReference& ref, double ratio) {
  const int owner = ref.twin >= 0 ? ref.twin : ref.family;
  const double order = result.families[owner].expected_order * (ref.twin >= 0 ? 2.0 : 1.0);
  if (!(ratio > 1) || !std::isfinite(ratio) || !(order > 0)) return kNaN;
  return std::ceil(result.settings.reference_factor * std::pow(ratio, 1.0 / order));
}

// The reference did not converge on `measure`: its change from the check run, against the
// family's smallest error, and the --reference-factor that would make it.
std::string not_converged_text(const SweepResult& result, const SweepReference& ref,
                               ErrorMeasure measure) {
  const double c = ref.change.value(measure);
  const std::string whose = ref.twin < 0 ? std::string("its reference")
                                         : "its twin reference (" + result.families[ref.twin].name +
                                               format_text(" at %d steps per frame)", ref.steps);
  if (!std::isfinite(c)) {
    return whose + " did not converge: no " + measure_name(measure) + " change from its check run";
  }
  const double s = ref.smallest.value(measure);
  const double ratio = c / (kConvergedFraction * s);
  std::string text = format_text(
      "%s did not converge on the %s (halving its step moves it %s, %.3gx the %g x the "
      "family's smallest error %s allowed)",
      whose.c_str(), measure_name(measure), with_unit(measure, c).c_str(), ratio,
      kConvergedFraction, with_unit(measure, s).c_str());
  const double factor = factor_needed(result, ref, ratio);
  if (std::isfinite(factor)) {
    text +=
        format_text("; at the expected order, --reference-factor %g (now %d) would bring it under",
                    factor, result.settings.reference_factor);
  }
  return text;
}

// The twin's reference does not stand for the Bullet family's: the twin check failed.
std::string twin_text(const SweepResult& result, const SweepTwin& twin) {
  return format_text(
      "its twin %s does not follow it: at %d steps per frame their runs are %s apart "
      "(rms_mean), %.3g of the twin's own error there %s (at most %g)",
      result.families[twin.mycloth].name.c_str(), twin.steps,
      with_unit(ErrorMeasure::rms_mean, twin.gap.rms_mean).c_str(), twin.fraction,
      with_unit(ErrorMeasure::rms_mean, twin.self_difference.rms_mean).c_str(), kTwinFraction);
}

LeftOut why_left_out(const SweepResult& result, const std::vector<FamilyOrders>& orders, int family,
                     ErrorMeasure measure) {
  const SweepReference* ref = reference_of(result, family);
  if (!ref) return {"it has no reference", "its reference failed"};  // short: as when failed
  if (ref->failed) return {"its reference failed (" + ref->failure + ")", "its reference failed"};
  if (const SweepTwin* twin = ref->twin >= 0 ? twin_of(result, family) : nullptr;
      twin && !twin->follows) {
    return {twin_text(result, *twin), "its twin does not follow it"};
  }
  if (const char* phase = missing_phase(*ref, measure)) {
    const std::string text = std::string("its reference run has no ") + phase + " phase";
    return {text, text};
  }
  if (!ref->converged(measure)) {
    return {not_converged_text(result, *ref, measure), ref->twin >= 0
                                                           ? "its twin reference did not converge"
                                                           : "its reference did not converge"};
  }
  for (const FamilyOrders& fo : orders) {
    if (fo.family != family) continue;
    const MeasureOrder& o = fo.of(measure);
    if (o.converges) return {};
    return {std::string("its ") + measure_name(measure) +
                " does not converge along its ladder: " + o.why,
            format_text("its %s does not converge (observed order %s, expected %d)",
                        measure_name(measure), order_text(o.order).c_str(), fo.expected_order)};
  }
  return {"it has no observed order", "it has no observed order"};
}

// The families that qualify on `measure`.
std::vector<int> qualifying(const SweepResult& result, const std::vector<FamilyOrders>& orders,
                            ErrorMeasure measure) {
  std::vector<int> used;
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    if (why_left_out(result, orders, static_cast<int>(f), measure).full.empty())
      used.push_back(static_cast<int>(f));
  }
  return used;
}

// Whether `families` hold a Bullet family (`bullet`) or a mycloth one.
bool has_kind(const SweepResult& result, const std::vector<int>& families, bool bullet) {
  return std::any_of(families.begin(), families.end(),
                     [&](int f) { return result.families[f].bullet == bullet; });
}

struct MeasureChoice {
  ErrorMeasure measure = ErrorMeasure::rms_mean;
  std::string switched;  // why the measure was switched from the default; "" when kept
};

// The verdict compares mycloth with Bullet, so without --measure it prefers a measure that
// qualifies both; failing that, one that qualifies mycloth at all. A threshold given in one
// unit keeps the measures of that unit.
MeasureChoice choose_measure(const SweepResult& result, const std::vector<FamilyOrders>& orders) {
  const ErrorMeasure given = result.settings.measure;
  if (result.settings.measure_given) return {given, ""};
  const std::vector<int> used = qualifying(result, orders, given);
  const bool any_mycloth = std::any_of(result.families.begin(), result.families.end(),
                                       [](const SweepFamily& f) { return !f.bullet; });
  const bool any_bullet = std::any_of(result.families.begin(), result.families.end(),
                                      [](const SweepFamily& f) { return f.bullet; });
  // The first fallback that qualifies a mycloth family (and a Bullet one, with `bullet_too`).
  const auto first_fallback = [&](bool bullet_too) -> std::optional<ErrorMeasure> {
    for (ErrorMeasure m : kFallbackMeasures) {
      if (m == given ||
          (result.settings.error && std::string(measure_unit(m)) != measure_unit(given)))
        continue;
      const std::vector<int> other = qualifying(result, orders, m);
      if (has_kind(result, other, false) && (!bullet_too || has_kind(result, other, true)))
        return m;
    }
    return std::nullopt;
  };
  std::optional<ErrorMeasure> chosen;
  const char* why = "";
  if (any_mycloth && any_bullet &&
      !(has_kind(result, used, false) && has_kind(result, used, true))) {
    chosen = first_fallback(true);
    why = "qualifies no mycloth and Bullet family together";
  }
  if (!chosen && any_mycloth && !has_kind(result, used, false)) {
    chosen = first_fallback(false);
    why = "converges for no mycloth family";
  }
  if (!chosen) return {given, ""};
  return {*chosen, format_text("measure chosen automatically: the %s %s, the fold-insensitive %s "
                               "does (--measure keeps one)",
                               measure_name(given), why, measure_name(*chosen))};
}

// The families that qualify on the verdict's measure into verdict.families_used, the others
// with their full reasons into verdict.left_out; returns the verdict line's short reasons.
std::string qualify_families(const SweepResult& result, const std::vector<FamilyOrders>& orders,
                             SweepVerdict& verdict) {
  std::string line;
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    const LeftOut why = why_left_out(result, orders, static_cast<int>(f), verdict.measure);
    if (why.full.empty()) {
      verdict.families_used.push_back(static_cast<int>(f));
      continue;
    }
    const std::string who = result.families[f].name + " left out: ";
    verdict.left_out.push_back(who + why.full);
    line += "; " + who + why.brief;
  }
  return line;
}

// A point the verdict may name: of a qualifying family, finished, with an error and a cost.
bool usable(const SweepVerdict& verdict, const SweepPoint& p) {
  const std::vector<int>& used = verdict.families_used;
  const double e = p.errors.value(verdict.measure);
  return std::find(used.begin(), used.end(), p.family) != used.end() && !p.failed &&
         std::isfinite(e) && std::isfinite(p.cost) && p.cost > 0;
}

// The smallest error of the usable mycloth and Bullet points (NaN when there are none).
struct SmallestErrors {
  double mycloth = kNaN;
  double bullet = kNaN;
};

SmallestErrors smallest_errors(const SweepResult& result, const SweepVerdict& verdict) {
  SmallestErrors best;
  for (const SweepPoint& p : result.points) {
    if (!usable(verdict, p)) continue;
    double& smallest = result.families[p.family].bullet ? best.bullet : best.mycloth;
    const double e = p.errors.value(verdict.measure);
    if (!(smallest <= e)) smallest = e;
  }
  return best;
}

// The threshold given; else the smallest round threshold that both mycloth and Bullet
// reach, else the one that whichever has points reaches.
void choose_threshold(const SweepResult& result, const SmallestErrors& best,
                      SweepVerdict& verdict) {
  if (result.settings.error) {
    verdict.threshold = *result.settings.error / measure_scale(verdict.measure);
    verdict.threshold_given = true;
    return;
  }
  const double needed = std::isfinite(best.mycloth) && std::isfinite(best.bullet)
                            ? std::max(best.mycloth, best.bullet)
                        : std::isfinite(best.mycloth) ? best.mycloth
                                                      : best.bullet;
  verdict.threshold = round_up_125(needed);
}

// The cheapest usable point at or under the threshold: of any kind (-1), mycloth (0) or
// Bullet (1); -1 when there is none.
int fastest_of(const SweepResult& result, const SweepVerdict& verdict, int kind) {
  int best = -1;
  for (std::size_t i = 0; i < result.points.size(); ++i) {
    const SweepPoint& p = result.points[i];
    if (!usable(verdict, p) || p.errors.value(verdict.measure) > verdict.threshold) continue;
    if (kind >= 0 && result.families[p.family].bullet != (kind == 1)) continue;
    if (best < 0 || p.cost < result.points[best].cost) best = static_cast<int>(i);
  }
  return best;
}

// The fastest qualifying point, the fastest of the other kind and their cost ratio.
void pick_fastest(const SweepResult& result, SweepVerdict& verdict) {
  verdict.fastest = fastest_of(result, verdict, -1);
  if (verdict.fastest < 0) return;
  const SweepPoint& fast = result.points[verdict.fastest];
  verdict.fastest_other = fastest_of(result, verdict, result.families[fast.family].bullet ? 0 : 1);
  if (verdict.fastest_other >= 0)
    verdict.ratio = result.points[verdict.fastest_other].cost / fast.cost;
}

// The verdict's note of each same-model pair: equal error by construction, so their cost
// ratio holds whatever converged.
std::string same_model_brief(const SweepResult& result) {
  std::string text;
  for (const SameModel& same : result.same) {
    const auto [low, high] = std::minmax_element(same.ratio.begin(), same.ratio.end());
    text += format_text(
        "; at every step of its ladder %s costs %.3gx to %.3gx %s, which follows "
        "its discrete motion (same error; \"same model\" above)",
        result.families[same.bullet].name.c_str(), *low, *high,
        result.families[same.mycloth].name.c_str());
  }
  return text;
}

// Beside a verdict comparing two families: the model discrepancy between their references
// (each family's errors are against its own), and whose reference a twin gave.
std::string discrepancy_brief(const SweepResult& result, const SweepVerdict& verdict, int a,
                              int b) {
  std::string text;
  for (const SweepDiscrepancy& d : result.discrepancies) {
    if (!((d.a == a && d.b == b) || (d.a == b && d.b == a))) continue;
    text += format_text("; model discrepancy between their references: %s",
                        with_unit(verdict.measure, d.figures.value(verdict.measure)).c_str());
  }
  for (int f : {a, b}) {
    const SweepReference* ref = reference_of(result, f);
    const SweepTwin* twin = twin_of(result, f);
    if (!ref || !twin || ref->twin < 0) continue;
    text += format_text(
        " (%s's reference is its twin %s's at %d steps per frame, which follows it: %.2g of "
        "the twin's own error at %d, at most %g)",
        result.families[f].name.c_str(), result.families[twin->mycloth].name.c_str(), ref->steps,
        twin->fraction, twin->steps, kTwinFraction);
  }
  return text;
}

// The printed line; `left_out` is its part on the families left out and the measure.
std::string verdict_line(const SweepResult& result, const SweepVerdict& verdict,
                         const SmallestErrors& best, const std::string& left_out) {
  const ErrorMeasure measure = verdict.measure;
  if (verdict.families_used.empty()) {
    return format_text(
               "no family qualifies for a verdict on %s (its reference and its %s "
               "must converge), so no configuration is named",
               result.scene_name.c_str(), measure_name(measure)) +
           left_out + same_model_brief(result);
  }
  if (!std::isfinite(verdict.threshold)) {
    return "no configuration finished with a measurable error on " + result.scene_name + left_out;
  }
  std::string text =
      format_text("for %s <= %s on %s ", measure_description(measure).c_str(),
                  with_unit(measure, verdict.threshold).c_str(), result.scene_name.c_str());
  if (verdict.fastest < 0) {
    const double smallest =
        std::isfinite(best.mycloth)
            ? std::min(best.mycloth, std::isfinite(best.bullet) ? best.bullet : best.mycloth)
            : best.bullet;
    return text + "no configuration qualifies (smallest error: " + with_unit(measure, smallest) +
           ")" + left_out;
  }
  const SweepPoint& fast = result.points[verdict.fastest];
  const bool fast_bullet = result.families[fast.family].bullet;
  text += format_text("the fastest is %s at %s: %.3g s per simulated second",
                      result.families[fast.family].name.c_str(),
                      step_text(result, fast.steps).c_str(), fast.cost);
  const char* other = fast_bullet ? "mycloth" : "Bullet";
  if (verdict.fastest_other >= 0) {
    const SweepPoint& slow = result.points[verdict.fastest_other];
    text += format_text(
        ", %.3gx faster than the fastest %s run at that error (%s at %s: %.3g s per "
        "simulated second)",
        verdict.ratio, other, result.families[slow.family].name.c_str(),
        step_text(result, slow.steps).c_str(), slow.cost);
    text += discrepancy_brief(result, verdict, fast.family, slow.family);
  } else {
    const double best_other = fast_bullet ? best.mycloth : best.bullet;
    text += format_text("; no qualifying %s run reaches that error", other);
    if (std::isfinite(best_other))
      text += " (its smallest: " + with_unit(measure, best_other) + ")";
  }
  return text + left_out + same_model_brief(result);
}

}  // namespace

std::string left_out_reason(const SweepResult& result, const std::vector<FamilyOrders>& orders,
                            int family, ErrorMeasure measure) {
  return why_left_out(result, orders, family, measure).full;
}

SweepVerdict sweep_verdict(const SweepResult& result) {
  SweepVerdict verdict;
  const std::vector<FamilyOrders> orders = family_orders(result);
  const MeasureChoice choice = choose_measure(result, orders);
  verdict.measure = choice.measure;
  verdict.measure_automatic = !choice.switched.empty();
  std::string left_out = qualify_families(result, orders, verdict);
  if (!choice.switched.empty()) left_out += "; " + choice.switched;
  verdict.notes = verdict.left_out;
  const SmallestErrors best = smallest_errors(result, verdict);
  choose_threshold(result, best, verdict);
  if (!verdict.families_used.empty() && std::isfinite(verdict.threshold))
    pick_fastest(result, verdict);
  verdict.text = verdict_line(result, verdict, best, left_out);
  return verdict;
}

}  // namespace clothcmp
