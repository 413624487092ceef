#include "core/initial_contact.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/energy.h"
#include "core/json_input.h"
#include "core/text.h"

namespace clothcmp {
namespace {

template <class Collider, class Penetration>
InitialPenetration inside(const Model& model, const Collider& collider, Penetration penetration) {
  InitialPenetration found;
  for (std::size_t i = 0; i < model.initial_positions.size(); ++i) {
    if (model.pinned[i]) continue;
    const double depth = penetration(collider, model.initial_positions[i]);
    if (!(depth > kInitialContactTolerance)) continue;
    ++found.vertices;
    if (depth > found.depth) {
      found.depth = depth;
      found.deepest_vertex = static_cast<int>(i);
    }
  }
  return found;
}

int free_vertex_count(const Model& model) {
  return static_cast<int>(std::count(model.pinned.begin(), model.pinned.end(), 0));
}

}  // namespace

std::vector<InitialPenetration> initial_penetrations(const Model& model) {
  std::vector<InitialPenetration> found;
  for (std::size_t s = 0; s < model.spheres.size(); ++s) {
    InitialPenetration p = inside(model, model.spheres[s], sphere_penetration);
    p.sphere = true;
    p.index = s;
    if (p.vertices > 0) found.push_back(p);
  }
  for (std::size_t k = 0; k < model.planes.size(); ++k) {
    InitialPenetration p = inside(model, model.planes[k], plane_penetration);
    p.sphere = false;
    p.index = k;
    if (p.vertices > 0) found.push_back(p);
  }
  return found;
}

std::string collider_json_path(const SceneDef& scene, bool sphere, std::size_t index) {
  const std::string single = sphere ? "sphere" : "plane";
  // Only a scene read from a file can have CS184's single collider; read once more, on the
  // way to an error only.
  const nlohmann::json document = nlohmann::json::parse(scene.text, nullptr, false);
  const bool has_single = document.is_object() && document.contains(single);
  if (has_single && index == 0) return "/" + single;
  return "/" + single + "s/" + std::to_string(has_single ? index - 1 : index);
}

void check_initial_contact(const SceneDef& scene, const Model& model, const std::string& source) {
  if (scene.simulation.allow_initial_penetration) return;
  const std::vector<InitialPenetration> found = initial_penetrations(model);
  if (found.empty()) return;
  const InitialPenetration& first = found.front();
  std::string others;
  for (std::size_t k = 1; k < found.size(); ++k) {
    others +=
        (k == 1 ? "; also in " : ", ") + collider_json_path(scene, found[k].sphere, found[k].index);
  }
  throw SceneError(one_line(format_text(
      "%s: %s: expected the cloth to start %s, got %d of %d free vertices %s it, up to %.3g m "
      "deep (vertex %d)%s; move the cloth or the collider, or set "
      "/simulation/allow_initial_penetration to true",
      source.empty() ? "<scene>" : source.c_str(),
      collider_json_path(scene, first.sphere, first.index).c_str(),
      first.sphere ? "outside the sphere" : "in front of the plane", first.vertices,
      free_vertex_count(model), first.sphere ? "inside" : "behind", first.depth,
      first.deepest_vertex, others.c_str())));
}

}  // namespace clothcmp
