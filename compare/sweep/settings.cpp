#include "compare/sweep/settings.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string_view>

#include "core/text.h"

namespace clothcmp {
namespace {

// `repeats` (at least 1) or `reference_factor` (at least 2): an integer up to 1000.
int count_from_json(const std::string& key, const nlohmann::json& value, const std::string& where) {
  const bool repeats = key == "repeats";
  if (!value.is_number_integer() || value.get<long long>() < (repeats ? 1 : 2) ||
      value.get<long long>() > 1000) {
    throw BadInput(where + ": expected an integer in [" + (repeats ? "1" : "2") + ", 1000], got " +
                   value.dump());
  }
  return value.get<int>();
}

// The threshold of error_mm or error_percent; `error_key` is the one given before, if any.
double threshold_from_json(const std::string& key, const nlohmann::json& value,
                           const std::string& where, const std::string& error_key) {
  if (!value.is_number() || !(value.get<double>() > 0)) {
    throw BadInput(where + ": expected a number > 0 (" +
                   (key == "error_mm" ? "mm" : "percentage points") + "), got " + value.dump());
  }
  if (!error_key.empty()) {
    throw BadInput(where + ": give one of error_mm and error_percent, not both");
  }
  return value.get<double>();
}

// One key of the section into `settings`; `error_key` records which threshold key was given.
void read_section_key(const std::string& key, const nlohmann::json& value, const std::string& where,
                      SweepSettings& settings, std::string& error_key) {
  if (key == "runs") {
    if (!value.is_array()) throw BadInput(where + ": expected an array of run specifications");
    for (std::size_t i = 0; i < value.size(); ++i) {
      settings.families.push_back(run_spec_from_json(value[i], where + "/" + std::to_string(i)));
    }
  } else if (key == "steps") {
    if (!value.is_array()) throw BadInput(where + ": expected an array of steps per frame");
    settings.steps = ladder_from_json(value, where);
  } else if (key == "reference_factor" || key == "repeats") {
    (key == "repeats" ? settings.repeats : settings.reference_factor) =
        count_from_json(key, value, where);
  } else if (key == "error_mm" || key == "error_percent") {
    settings.error = threshold_from_json(key, value, where, error_key);
    error_key = key;
  } else if (key == "matched") {
    if (!value.is_boolean())
      throw BadInput(where + ": expected true or false, got " + value.dump());
    settings.matched = value.get<bool>();
  } else if (key == "measure") {
    if (!value.is_string()) throw BadInput(where + ": expected a string, got " + value.dump());
    settings.measure = parse_measure(value.get<std::string>(), where);
    settings.measure_given = true;
  }
}

}  // namespace

SweepScene load_sweep_scene(const std::string& path) {
  SweepScene out;
  out.name = std::filesystem::path(path).stem().string();
  out.scene = load_scene(path);  // judges the file, with its own messages; accepts `sweep`
  out.text = out.scene.text;
  const nlohmann::json document = nlohmann::json::parse(out.text, nullptr, false);
  if (!document.is_discarded() && document.is_object() && document.contains("sweep")) {
    out.section = document["sweep"];
    out.section_origin = path + ": /sweep";
  }
  return out;
}

SweepSettings settings_from_section(const SweepScene& scene) {
  SweepSettings settings;
  if (scene.section.is_null()) return settings;
  const std::string& origin = scene.section_origin;
  if (!scene.section.is_object()) throw BadInput(origin + ": expected an object");
  static const std::vector<std::string_view> kKeys = {"runs",    "steps",    "reference_factor",
                                                      "repeats", "error_mm", "error_percent",
                                                      "measure", "matched"};
  std::string error_key;  // the threshold's key, checked against the measure's unit below
  for (const auto& [key, value] : scene.section.items()) {
    const std::string where = origin + "/" + key;
    if (std::find(kKeys.begin(), kKeys.end(), key) == kKeys.end()) {
      const std::string best = closest_name(key, kKeys);
      throw BadInput(where + ": unknown key; " +
                     (best.empty() ? "expected " + join(kKeys) : "did you mean \"" + best + "\"?"));
    }
    read_section_key(key, value, where, settings, error_key);
  }
  const bool percent = std::string(measure_unit(settings.measure)) == "%";
  if (!error_key.empty() && (error_key == "error_percent") != percent) {
    throw BadInput(origin + "/" + error_key + ": the measure " + measure_name(settings.measure) +
                   " is in " +
                   (percent ? "percentage points: give error_percent" : "mm: give error_mm"));
  }
  return settings;
}

std::vector<int> ladder_from_json(const nlohmann::json& value, const std::string& where) {
  std::vector<int> ladder;
  const auto one = [&](const nlohmann::json& v) {
    if (!v.is_number_integer() &&
        !(v.is_number_float() && v.get<double>() == std::floor(v.get<double>()))) {
      throw BadInput(where + ": expected whole steps per frame >= 1, got " + v.dump());
    }
    const double n = v.get<double>();
    if (n < 1 || n > 1e6)
      throw BadInput(where + ": expected steps per frame in [1, 1000000], got " + v.dump());
    ladder.push_back(static_cast<int>(n));
  };
  if (value.is_array()) {
    if (value.empty()) throw BadInput(where + ": expected a non-empty list of steps per frame");
    for (const nlohmann::json& v : value) one(v);
  } else {
    one(value);
  }
  std::sort(ladder.begin(), ladder.end());
  ladder.erase(std::unique(ladder.begin(), ladder.end()), ladder.end());
  return ladder;
}

}  // namespace clothcmp
