#pragma once
// What clothcmp says about a command line it cannot parse: one line naming the command,
// the flag or argument and what was expected, with the closest name when it looks like a
// typo (as the scene and run specification errors do), instead of CLI11's generic text.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace clothcmp::cli {

// The line for `error`, thrown while `app` parsed `args` (argv without the program name):
// no command or an unknown one; an unknown flag or an unexpected argument of the command
// chosen; else CLI11's message (the checks below word their own) after the command's name.
std::string usage_error_line(CLI::App& app, const CLI::ParseError& error,
                             const std::vector<std::string>& args);

// A check for a whole-number flag: from `min` to `max` (no upper bound: the largest int),
// refused as "expected a positive whole number, got "0"" rather than CLI11's range of
// doubles.
CLI::Validator whole_number(std::int64_t min, std::int64_t max = std::numeric_limits<int>::max());

// The same for a number: finite and from `min` to `max`, or above zero.
CLI::Validator number_in(double min, double max);
CLI::Validator positive_number();

// A check for a directory a command will write into: the path, or the nearest of its
// parents that exists, must be a directory (not a file under which nothing can be made).
CLI::Validator output_directory();

}  // namespace clothcmp::cli
