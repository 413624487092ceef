#pragma once
// The built-in solvers (builtin_solvers.cpp) and the option builders the registry shares
// with them. Internal to compare/run/: everything else goes through solvers.h.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/run/solvers.h"

namespace clothcmp {

// mycloth, bullet-classic and bullet-deformable, in that order.
std::vector<SolverEntry> builtin_solvers();

// An integer option in [min, max], and a number option in [min, max] (min excluded when
// min_open), each with its default from the scene.
OptionSpec integer(std::string name, double min, double max, std::string description,
                   std::function<nlohmann::json(const SceneDef&)> default_of);
OptionSpec number(std::string name, std::string unit, double min, bool min_open, double max,
                  std::string description,
                  std::function<nlohmann::json(const SceneDef&)> default_of);

// Steps per frame of a prepared run from its options: dt when it was given (it must divide
// the frame interval, and agree with the steps option when both were given), else the
// steps option. Throws BadInput.
int resolve_steps(const PreparedRun& run, const std::string& steps_name);

}  // namespace clothcmp
