#include "compare/cli/command.h"

#include <cstdio>
#include <exception>
#include <iostream>
#include <new>
#include <stdexcept>

#include "compare/cli/usage_errors.h"
#include "compare/run/progress.h"
#include "core/text.h"

namespace clothcmp::cli {

bool GlobalFlags::progress() const { return !quiet && ProgressBar::terminal(); }

ResourceLimits GlobalFlags::limits(const std::filesystem::path& output_dir) const {
  return resource_limits(max_memory.empty() ? 0 : parse_size(max_memory, "--max-memory"),
                         max_disk.empty() ? 0 : parse_size(max_disk, "--max-disk"), output_dir);
}

void add_memory_flag(CLI::App* command, GlobalFlags& flags) {
  command->add_option("--max-memory", flags.max_memory,
                      "Refuse to start when the estimated memory exceeds this (e.g. 4G; "
                      "default: MemAvailable)");
}

void add_resource_flags(CLI::App* command, GlobalFlags& flags) {
  add_memory_flag(command, flags);
  command->add_option("--max-disk", flags.max_disk,
                      "Refuse to start when the estimated scratch ($TMPDIR) and output files "
                      "exceed this (e.g. 20G; default: the free space there)");
}

void add_output_flag(CLI::App* command, std::string& output_dir, const std::string& help) {
  command->add_option("-o,--output", output_dir, help)->check(output_directory());
}

void add_threads_flag(CLI::App* command, int& threads) {
  command->add_option("--threads", threads, "Runs at once (default and at most: one per core)")
      ->check(whole_number(1));
}

void add_quiet_flag(CLI::App* command, GlobalFlags& flags, const std::string& help) {
  command->add_flag("-q,--quiet", flags.quiet, help);
}

void add_matched_flags(CLI::App* command, bool& matched, bool& no_matched,
                       const std::string& matched_help, const std::string& no_matched_help) {
  CLI::Option* required = command->add_flag("--matched", matched, matched_help);
  command->add_flag("--no-matched", no_matched, no_matched_help)->excludes(required);
}

int bad_input(const std::string& message) {
  std::cerr << "clothcmp: error: " << message << '\n';
  return kBadInput;
}

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const BadInput& error) {
    return bad_input(error.what());
  } catch (const std::bad_alloc&) {
    // The estimate let it start (compare/run/resources.h) but the memory was not there.
    std::cerr << "clothcmp: error: out of memory (the machine or a limit refused an "
                 "allocation); use a smaller grid, fewer runs or fewer --threads\n";
  } catch (const std::exception& error) {
    std::cerr << "clothcmp: error: " << error.what() << '\n';
  }
  return kFailed;
}

std::vector<RunSpec> solvers_flag_runs(const std::vector<std::string>& solvers_flag) {
  std::vector<RunSpec> specs;
  for (const std::string& value : solvers_flag) {
    for (const std::string& text : split_outside_json(value, ',')) {
      specs.push_back(parse_run_spec(text, "--solvers"));
    }
  }
  return specs;
}

std::vector<RunSpec> requested_runs(const std::vector<std::string>& solvers_flag,
                                    const SceneDef& scene) {
  if (!solvers_flag.empty()) return solvers_flag_runs(solvers_flag);
  if (!scene.compare.runs.empty()) return scene.compare.runs;
  return default_runs("default runs");
}

std::filesystem::path default_output_dir(const std::string& scene_path, const std::string& name) {
  return std::filesystem::path("out") / std::filesystem::path(scene_path).stem() / name;
}

}  // namespace clothcmp::cli
