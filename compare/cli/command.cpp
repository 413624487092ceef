#include "compare/cli/command.h"

#include <cstdio>
#include <exception>
#include <iostream>
#include <new>

#include "compare/progress.h"
#include "core/text.h"

namespace clothcmp::cli {

bool GlobalFlags::progress() const { return !quiet && ProgressBar::terminal(); }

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
    std::cerr << "clothcmp: error: out of memory\n";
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
                                    const SceneDef& scene,
                                    const std::vector<std::string>& fallback) {
  if (!solvers_flag.empty()) return solvers_flag_runs(solvers_flag);
  if (!scene.compare.runs.empty()) return scene.compare.runs;
  std::vector<RunSpec> specs;
  for (const std::string& text : fallback) specs.push_back(parse_run_spec(text, "default runs"));
  return specs;
}

std::filesystem::path default_output_dir(const std::string& scene_path, const std::string& name) {
  return std::filesystem::path("out") / std::filesystem::path(scene_path).stem() / name;
}

void check_output_dir(const std::filesystem::path& dir) {
  std::error_code error;
  if (std::filesystem::exists(dir, error) && !std::filesystem::is_directory(dir, error)) {
    throw BadInput(dir.string() + ": expected a directory for the outputs");
  }
}

}  // namespace clothcmp::cli
