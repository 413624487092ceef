#pragma once
// What `clothcmp sweep` is asked for: from flags, else the scene's `sweep` section, else
// defaults (docs/sweep.md, "Families and ladders").
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "compare/sweep/measure.h"
#include "core/run_spec.h"
#include "core/scene.h"

namespace clothcmp {

// A scene file that may hold a `sweep` section (the scene loader accepts the key and
// leaves it alone): the scene and the section. Throws BadInput (SceneError) naming the file.
struct SweepScene {
  SceneDef scene;
  std::string name;            // the file's stem: "drape_sphere"
  std::string text;            // the scene's JSON text (what `run` reads)
  nlohmann::json section;      // the `sweep` section, or null
  std::string section_origin;  // "FILE: /sweep", for messages
};
SweepScene load_sweep_scene(const std::string& path);

struct SweepSettings {
  // One family each, SOLVER[:KEY=VALUE]...; a step option given as a list
  // (steps_per_frame=[1,2,4] or substeps_per_frame=[10,20]) is that family's ladder.
  std::vector<RunSpec> families;
  std::vector<int> steps;    // the ladder of families that give none; empty: per-solver default
  int reference_factor = 8;  // reference steps = factor x the finest of the ladder
  int repeats = 3;           // timed runs per configuration (median)
  // The verdict's threshold in its measure's unit (mm, or % for drape_last); none: from
  // the data.
  std::optional<double> error;
  ErrorMeasure measure = ErrorMeasure::rms_mean;
  // --measure or the section's `measure` given: the verdict keeps it even when it does not
  // converge; otherwise it may switch to a fold-insensitive measure (sweep_verdict).
  bool measure_given = false;
  // Beside each bullet-deformable family, mycloth running its model
  // (compare/verdict/matched.h) over the same ladder, "mycloth-matched", whose finer
  // reference is the Bullet family's (compare/sweep/twin.h). Unset: on when there is a
  // bullet-deformable family; true (--matched): there must be one; false: off (--no-matched).
  std::optional<bool> matched;
};
// The settings of a scene's `sweep` section (defaults for what it leaves out). Throws
// BadInput naming the section's key.
SweepSettings settings_from_section(const SweepScene& scene);

// A ladder of steps per frame, one number or a non-empty list of whole numbers in
// [1, 1000000], sorted and without repeats. Throws BadInput naming `where`.
std::vector<int> ladder_from_json(const nlohmann::json& value, const std::string& where);

}  // namespace clothcmp
