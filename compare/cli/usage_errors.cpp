#include "compare/cli/usage_errors.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string_view>

#include "core/text.h"

namespace clothcmp::cli {
namespace {

bool is_flag(const std::string& arg) { return arg.size() > 1 && arg.front() == '-'; }

// "--solver=mycloth" and "--solver" name the same flag; "solver" is what is compared.
std::string bare_flag_name(const std::string& arg) {
  const std::string name = arg.substr(0, arg.find('='));
  const std::size_t start = name.find_first_not_of('-');
  return start == std::string::npos ? "" : name.substr(start);
}

std::vector<std::string> command_names(CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* command : app.get_subcommands([](CLI::App*) { return true; })) {
    names.push_back(command->get_name());
  }
  return names;
}

std::string unknown_command(CLI::App& app, const std::string& typed) {
  const std::vector<std::string> names = command_names(app);
  const std::vector<std::string_view> candidates(names.begin(), names.end());
  if (typed.empty()) {
    return "expected a command: one of " + join(names) + " (`clothcmp --help` says what each does)";
  }
  const std::string best = closest_name(typed, candidates);
  return "unknown command \"" + typed + "\"; " +
         (best.empty() ? "" : "did you mean \"" + best + "\"? ") + "expected one of " +
         join(names) + " (`clothcmp --help` says what each does)";
}

// The flags of `command` without their dashes ("solvers", "o").
std::vector<std::string> flag_names(const CLI::App& command) {
  std::vector<std::string> names;
  for (const CLI::Option* option : command.get_options()) {
    for (const std::string& name : option->get_lnames()) names.push_back(name);
    for (const std::string& name : option->get_snames()) names.push_back(name);
  }
  return names;
}

std::string unknown_flag(const CLI::App& command, const std::string& help,
                         const std::string& typed) {
  const std::vector<std::string> names = flag_names(command);
  const std::vector<std::string_view> candidates(names.begin(), names.end());
  const std::string best = closest_name(bare_flag_name(typed), candidates);
  const std::string dashes = best.size() == 1 ? "-" : "--";
  return "unknown flag \"" + typed.substr(0, typed.find('=')) + "\"; " +
         (best.empty() ? "" : "did you mean \"" + dashes + best + "\"? ") + "`" + help +
         "` lists the flags";
}

}  // namespace

std::string usage_error_line(CLI::App& app, const CLI::ParseError& error,
                             const std::vector<std::string>& args) {
  // The program's own flags take no value, so the first other argument names the command.
  const auto named = std::find_if_not(args.begin(), args.end(), is_flag);
  const std::string typed = named == args.end() ? "" : *named;
  const std::vector<std::string> names = command_names(app);
  if (std::find(names.begin(), names.end(), typed) == names.end()) {
    return unknown_command(app, typed);
  }
  CLI::App* command = app.get_subcommand(typed);
  const std::string help = "clothcmp " + typed + " --help";
  const std::vector<std::string> extras = app.remaining(true);
  // An unknown flag first: the argument after it is usually its value.
  for (const std::string& extra : extras) {
    if (is_flag(extra)) return typed + ": " + unknown_flag(*command, help, extra);
  }
  if (!extras.empty()) {
    return typed + ": unexpected argument \"" + extras.front() + "\" (`" + help +
           "` lists what it takes)";
  }
  return typed + ": " + error.what();
}

CLI::Validator whole_number(std::int64_t min, std::int64_t max) {
  const bool bounded = max < std::numeric_limits<int>::max();
  const std::string expected =
      bounded    ? "a whole number from " + std::to_string(min) + " to " + std::to_string(max)
      : min == 1 ? "a positive whole number"
                 : "a whole number of at least " + std::to_string(min);
  // What --help shows after the type.
  const std::string range = bounded
                                ? "in [" + std::to_string(min) + ", " + std::to_string(max) + "]"
                            : min == 1 ? "POSITIVE"
                                       : ">= " + std::to_string(min);
  return CLI::Validator(
      [min, max, expected](std::string& value) -> std::string {
        std::int64_t number = 0;
        const char* end = value.data() + value.size();
        const auto [stop, problem] = std::from_chars(value.data(), end, number);
        if (problem == std::errc() && stop == end && number >= min && number <= max) return "";
        return "expected " + expected + ", got \"" + value + "\"";
      },
      range, "whole number");
}

namespace {

// A check of a number read whole by strtod (in the C locale, as JSON numbers are).
CLI::Validator number_check(const std::function<bool(double)>& admits, const std::string& expected,
                            const std::string& range) {
  return CLI::Validator(
      [admits, expected](std::string& value) -> std::string {
        char* stop = nullptr;
        const double number = std::strtod(value.c_str(), &stop);
        const bool whole = !value.empty() && stop == value.c_str() + value.size();
        if (whole && std::isfinite(number) && admits(number)) return "";
        return "expected " + expected + ", got \"" + value + "\"";
      },
      range, "number");
}

}  // namespace

CLI::Validator number_in(double min, double max) {
  return number_check([min, max](double x) { return x >= min && x <= max; },
                      "a number from " + format_text("%g", min) + " to " + format_text("%g", max),
                      "in [" + format_text("%g", min) + ", " + format_text("%g", max) + "]");
}

CLI::Validator positive_number() {
  return number_check([](double x) { return x > 0.0; }, "a positive number", "POSITIVE");
}

CLI::Validator output_directory() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        const std::filesystem::path wanted(value);
        std::error_code error;
        for (std::filesystem::path at = wanted; !at.empty(); at = at.parent_path()) {
          const std::filesystem::file_status status = std::filesystem::status(at, error);
          if (std::filesystem::exists(status)) {
            if (std::filesystem::is_directory(status)) return "";
            if (at == wanted) return "\"" + value + "\" is a file; expected a directory";
            return "\"" + value + "\" is under \"" + at.string() +
                   "\", a file; expected a directory to write into";
          }
          if (at == at.parent_path()) break;
        }
        return "";
      },
      "DIR", "output directory");
}

}  // namespace clothcmp::cli
