// Scene loading and validation. Every failure is a SceneError with one line:
// "FILE: JSON_PATH: expected WHAT, got WHAT", JSON_PATH being a JSON pointer
// (RFC 6901) into the file, "/" for the document itself. The loader must survive
// any input (it is fuzzed): JSON is parsed by parse_json (core/json_input.h), so that a
// number overflowing a double is reported at its path and a duplicate key is caught,
// and nothing here lets a nlohmann exception escape. The sections are read in
// scene_sections.cpp.
#include "core/scene.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/bounded_file.h"
#include "core/json_input.h"
#include "core/scene_sections.h"

namespace clothcmp {

namespace {

// Scenes are shallow; refusing deep nesting keeps every later pass bounded.
constexpr std::size_t kMaxNesting = 64;

[[noreturn]] void raise_scene_error(const std::string& message) { throw SceneError(message); }

// Scene files are written by hand: 50.0 is the integer 50.
constexpr JsonInputOptions kSceneInput{PathStyle::pointer, /*whole_numbers_are_integers=*/true,
                                       raise_scene_error};

}  // namespace

std::vector<std::string> scene_files(const std::vector<std::string>& paths,
                                     const std::string& command) {
  std::vector<std::string> files;
  for (const std::string& path : paths) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
      std::vector<std::string> found;
      for (const auto& entry : std::filesystem::directory_iterator(path, error)) {
        if (entry.path().extension() == ".json") found.push_back(entry.path().string());
      }
      if (error) throw BadInput(path + ": cannot list: " + error.message());
      if (found.empty()) throw BadInput(path + ": expected scene files (*.json), found none");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      files.push_back(path);
    }
  }
  if (files.empty()) throw BadInput(command + ": expected at least one scene");
  return files;
}

int SceneDef::frame_count() const {
  return static_cast<int>(std::llround(simulation.duration * simulation.frames_per_second));
}

SceneDef parse_scene(const std::string& json_text, const std::string& source) {
  const JsonInput input(source.empty() ? "<scene>" : source, kSceneInput);
  try {
    const nlohmann::json document = parse_json(json_text, input, kMaxNesting);
    SceneDef scene = read_scene_document(input, document);
    scene.source = source;
    scene.text = json_text;
    return scene;
  } catch (const nlohmann::json::exception& error) {
    // Not expected: every access above checks types first. Still bad input, not a crash.
    input.fail("/", "a scene the loader can read",
               "an internal JSON error: " + std::string(error.what()));
  }
}

SceneDef load_scene(const std::string& path) {
  // A regular file only, read to a bound: a FIFO or a device named as a scene is refused,
  // not waited on or read until memory runs out.
  std::string text;
  try {
    text = read_regular_file(path, kMaxSceneBytes, "a scene file");
  } catch (const BadInput& error) {
    throw SceneError(error.what());
  }
  return parse_scene(text, path);
}

}  // namespace clothcmp
