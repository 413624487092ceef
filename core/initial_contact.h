#pragma once
// A cloth that starts inside a collider is bad input: every solver pushes it out (or not) in
// its own way, and the penetration rule stops the run at its first check with nothing saying
// the cloth began there. Measured on the Model every solver builds from, with the penetration
// of core/energy.h (the stability rule's and the metrics' own), over the free vertices (a pin
// never moves, and the penetration rule skips it too). A scene that means it sets
// simulation.allow_initial_penetration.
#include <string>
#include <vector>

#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {

// How deep a free vertex may start in a collider and still count as on its surface, m:
// CS184's SURFACE_OFFSET, where its plane collision leaves a point. A cloth resting on a
// plane at its height, or touching a sphere, is not inside.
inline constexpr double kInitialContactTolerance = 1e-4;

// The free vertices of the initial state deeper than the tolerance inside one collider.
struct InitialPenetration {
  bool sphere = true;       // else a plane
  std::size_t index = 0;    // in the Model's spheres or planes
  int vertices = 0;         // free vertices inside
  double depth = 0.0;       // m, the deepest of them
  int deepest_vertex = -1;  // its index
};

// One entry per collider the initial state is inside, spheres first, each list in the scene's
// order; empty when the cloth starts outside every collider.
std::vector<InitialPenetration> initial_penetrations(const Model& model);

// The collider's JSON pointer in the scene file: CS184's single "/sphere" (or "/plane") first,
// then "/spheres/K" (or "/planes/K"), as the loader reads them.
std::string collider_json_path(const SceneDef& scene, bool sphere, std::size_t index);

// Throws SceneError, one line naming `source` (the scene file), the collider's JSON path, how
// many free vertices start inside it and how deep, unless the scene allows it.
void check_initial_contact(const SceneDef& scene, const Model& model, const std::string& source);

}  // namespace clothcmp
