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

std::vector<std::string> split_runs(const std::string& text) {
  std::vector<std::string> parts;
  std::string current;
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\' && i + 1 < text.size()) {
        current += c;
        current += text[++i];
        continue;
      }
      if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == ',' && depth == 0) {
      parts.push_back(current);
      current.clear();
      continue;
    }
    current += c;
  }
  parts.push_back(current);
  return parts;
}

std::vector<RunSpec> requested_runs(const std::vector<std::string>& solvers_flag,
                                    const SceneDef& scene,
                                    const std::vector<std::string>& fallback) {
  std::vector<RunSpec> specs;
  if (!solvers_flag.empty()) {
    for (const std::string& value : solvers_flag) {
      for (const std::string& text : split_runs(value)) {
        specs.push_back(parse_run_spec(text, "--solvers"));
      }
    }
    return specs;
  }
  if (!scene.compare.runs.empty()) return scene.compare.runs;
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
