#pragma once
// The malformed scene files of tests/data/bad_scenes/, each with the JSON path its
// message must name and a fragment of what it must say was expected. Read by scene_test
// (the library) and cli_scene_test (the clothcmp command); every file of the directory is
// in the table (scene_test checks).
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <ostream>
#include <string>

namespace clothcmp::testing_data {

struct BadScene {
  const char* file;
  const char* path;
  const char* expectation;
};

inline const BadScene kBadScenes[] = {
    {"ks_string.json", "/cloth/ks", "expected a number > 0, got \"5000\""},
    {"ks_zero.json", "/cloth/ks", "expected a number > 0, got 0"},
    {"fractional_points.json", "/cloth/num_width_points",
     "expected an integer in [1, 16777216], got 50.5"},
    {"one_point.json", "/cloth", "expected at least 2 grid points, got 1 x 1"},
    {"zero_normal.json", "/plane/normal", "expected a non-zero vector, got [0, 0, 0]"},
    {"friction_above_one.json", "/sphere/friction", "expected a number in [0, 1], got 1.5"},
    {"pin_outside_grid.json", "/cloth/pinned/2/0", "expected an integer in [0, 49], got 50"},
    {"pin_not_pair.json", "/cloth/pinned/0", "expected an [x, y] pair"},
    {"damping_above_100.json", "/cloth/damping", "expected a number in [0, 100], got 150"},
    {"overflow_to_inf.json", "/cloth/ks", "expected a finite number, got 1e400"},
    {"nan_literal.json", "/", "expected valid JSON, got an error at line 1, column 18 (byte 17)"},
    {"grid_too_large.json", "/cloth", "expected at most 16777216 grid points, got 5000 x 5000"},
    {"unknown_key.json", "/cloth/kss", "unknown key; did you mean \"ks\"?"},
    {"misspelt_section.json", "/spehre", "unknown key; did you mean \"sphere\"?"},
    {"compare_unknown_key.json", "/compare/metric",
     "unknown key; expected one of \"frames\", \"runs\""},
    {"missing_cloth.json", "/cloth", "expected a \"cloth\" object"},
    {"malformed.json", "/", "expected valid JSON, got an error at line 4, column 3 (byte 33)"},
    {"empty.json", "/", "expected valid JSON, got an error at line 1, column 1"},
    {"top_level_array.json", "/", "expected an object, got an array"},
    {"duplicate_key.json", "/cloth/ks", "expected each key once"},
    {"bool_as_number.json", "/cloth/enable_bending", "expected true or false, got 1"},
    {"orientation_two.json", "/cloth/orientation", "expected an integer in [0, 1], got 2"},
    {"second_sphere_radius.json", "/spheres/1/radius", "expected a number > 0, got -1"},
    {"sphere_missing_radius.json", "/sphere/radius", "expected a number > 0, got nothing"},
    {"gravity_two_numbers.json", "/simulation/gravity", "expected an array of 3 numbers"},
    {"dt_not_dividing.json", "/simulation/dt", "expected a step dividing the frame interval"},
    {"dt_steps_conflict.json", "/simulation/dt",
     "expected the frame interval divided by steps_per_frame (30)"},
    {"duration_under_a_frame.json", "/simulation/duration", "expected a duration of between 1 and"},
    {"unknown_integrator.json", "/mycloth/integrator",
     "expected one of \"verlet\", \"symplectic_euler\", \"implicit_euler\", \"xpbd\", got "
     "\"rk4\""},
    {"integrator_wrong_case.json", "/mycloth/integrator",
     "expected one of \"verlet\", \"symplectic_euler\", \"implicit_euler\", \"xpbd\", got "
     "\"Verlet\""},
    {"damping_model_unknown.json", "/mycloth/damping_model",
     "expected one of \"per_step\", \"per_second\", got \"per_frame\""},
    {"friction_model_number.json", "/mycloth/friction_model",
     "expected one of \"per_step\", \"per_second\", got 1"},
    {"cap_ratio_one.json", "/mycloth/deformation_cap_ratio", "expected a number > 1, got 1"},
    {"contact_hardness.json", "/bullet/contact_hardness", "expected a number in [0, 1], got 2"},
    {"bullet_negative_iterations.json", "/bullet/position_iterations",
     "expected an integer >= 1, got -3"},
    {"bullet_unknown_key.json", "/bullet/sdf_voxels", "unknown key; did you mean \"sdf_voxel\"?"},
    {"deformable_mode.json", "/bullet/deformable_mode",
     "expected one of \"explicit\", \"implicit\""},
    {"bullet_substeps_zero.json", "/bullet/substeps_per_frame", "expected an integer >= 1, got 0"},
    {"compare_negative_frame.json", "/compare/frames/1", "expected an integer >= 0, got -1"},
    {"compare_runs_empty.json", "/compare/runs", "expected a non-empty array of runs, got []"},
    {"compare_runs_not_array.json", "/compare/runs",
     "expected a non-empty array of runs, got \"mycloth\""},
    {"compare_run_number.json", "/compare/runs/0",
     "expected \"SOLVER:KEY=VALUE...\" or an object with \"solver\""},
    {"compare_run_unknown_key.json", "/compare/runs/1/option",
     "expected \"solver\" (text), \"label\" (text), \"options\" (object), \"scene\" (object) "
     "or \"refine\" (0 to 6)"},
    {"compare_run_no_solver.json", "/compare/runs/0/solver", "expected the solver's name"},
    {"compare_run_bad_label.json", "/compare/runs/0",
     "label \".hidden\": expected 1 to 120 characters"},
    {"compare_run_no_value.json", "/compare/runs/0",
     "\"steps_per_frame\" in \"mycloth:steps_per_frame\": expected KEY=VALUE"},
};

inline std::filesystem::path bad_scene_dir() {
  return std::filesystem::path(CLOTHCMP_SOURCE_DIR) / "tests/data/bad_scenes";
}

inline void PrintTo(const BadScene& bad, std::ostream* out) { *out << bad.file; }

// The file's stem with every non-alphanumeric character as '_', for test names.
inline std::string bad_scene_name(const ::testing::TestParamInfo<BadScene>& info) {
  std::string name = std::filesystem::path(info.param.file).stem().string();
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

}  // namespace clothcmp::testing_data
