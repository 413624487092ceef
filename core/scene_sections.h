#pragma once
// The scene loader's section readers (scene_sections.cpp), for scene.cpp: a parsed scene
// document to a validated SceneDef.
#include <nlohmann/json.hpp>

#include "core/json_input.h"
#include "core/scene.h"

namespace clothcmp {

// Reads every section of `document`; fails through `input` (a SceneError) naming the JSON
// path of the first bad value. Leaves SceneDef::source and ::text empty.
SceneDef read_scene_document(const JsonInput& input, const nlohmann::json& document);

}  // namespace clothcmp
