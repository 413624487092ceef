// A cloth that starts inside a collider (core/initial_contact.h, docs/hardening.md): the free
// vertices deeper than CS184's surface offset inside a sphere or behind a plane are counted,
// and check_initial_contact refuses the scene in one line naming the file, the collider's JSON
// path, how many vertices and how deep, unless simulation.allow_initial_penetration is set. A
// cloth resting on a plane at its height, or within the offset, is not inside.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "core/initial_contact.h"
#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {
namespace {

using nlohmann::json;

// A horizontal 10x10 cloth at y = 1 (grid spacing 1/9 m), no collider.
json small_cloth() {
  return {{"cloth", {{"num_width_points", 10}, {"num_height_points", 10}}},
          {"simulation", {{"duration", 0.1}}}};
}

// The sphere of radius 0.2 m with its centre 0.1 m under the cloth's centre.
json with_sphere_through_the_cloth(json scene) {
  scene["sphere"] = {{"origin", {0.5, 0.9, 0.5}}, {"radius", 0.2}, {"friction", 0.3}};
  return scene;
}

json plane_at(double height) {
  return {{"point", {0.0, height, 0.0}}, {"normal", {0.0, 1.0, 0.0}}, {"friction", 0.5}};
}

SceneDef scene_of(const json& document) { return parse_scene(document.dump(), "inside.json"); }

// The message check_initial_contact throws for `document` ("" when it accepts it).
std::string refusal(const json& document) {
  const SceneDef scene = scene_of(document);
  try {
    check_initial_contact(scene, build_model(scene), scene.source);
  } catch (const SceneError& error) {
    return error.what();
  }
  return "";
}

TEST(InitialContact, ACentreBelowTheClothCountsTheVerticesInsideTheSphere) {
  const SceneDef scene = scene_of(with_sphere_through_the_cloth(small_cloth()));
  const Model model = build_model(scene);
  // Counted here from the grid itself: the points of the cloth within the radius.
  int inside = 0;
  double deepest = 0.0;
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 10; ++x) {
      const double dx = x / 9.0 - 0.5, dz = y / 9.0 - 0.5;
      const double depth = 0.2 - std::sqrt(dx * dx + 0.01 + dz * dz);
      if (depth > kInitialContactTolerance) ++inside;
      deepest = std::max(deepest, depth);
    }
  }
  ASSERT_GT(inside, 0);
  const std::vector<InitialPenetration> found = initial_penetrations(model);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_TRUE(found[0].sphere);
  EXPECT_EQ(found[0].index, 0u);
  EXPECT_EQ(found[0].vertices, inside);
  EXPECT_NEAR(found[0].depth, deepest, 1e-12);
  ASSERT_GE(found[0].deepest_vertex, 0);
  EXPECT_NEAR(0.2 - (model.initial_positions[found[0].deepest_vertex] - Vec3(0.5, 0.9, 0.5)).norm(),
              deepest, 1e-12);
}

TEST(InitialContact, IsBadInputInOneLineNamingTheFileTheColliderAndTheDepth) {
  const SceneDef scene = scene_of(with_sphere_through_the_cloth(small_cloth()));
  const InitialPenetration found = initial_penetrations(build_model(scene)).at(0);
  const std::string message = refusal(with_sphere_through_the_cloth(small_cloth()));
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_EQ(message.rfind("inside.json: /sphere: expected the cloth to start outside the sphere, "
                          "got " +
                              std::to_string(found.vertices) + " of 100 free vertices inside it",
                          0),
            0u)
      << message;
  EXPECT_NE(message.find(format_text("up to %.3g m deep", found.depth)), std::string::npos)
      << message;
  EXPECT_NE(message.find("/simulation/allow_initial_penetration"), std::string::npos) << message;
}

TEST(InitialContact, TheSceneMayAllowIt) {
  json document = with_sphere_through_the_cloth(small_cloth());
  document["simulation"]["allow_initial_penetration"] = true;
  EXPECT_EQ(refusal(document), "");
  // The key is a boolean like any other.
  document["simulation"]["allow_initial_penetration"] = 1;
  EXPECT_THROW(scene_of(document), SceneError);
}

TEST(InitialContact, PinnedVerticesDoNotCount) {
  json document = small_cloth();
  // A sphere around the corner (0, 0) alone: 0.071 m from it, 0.169 m from its neighbours.
  document["sphere"] = {{"origin", {-0.05, 1.0, -0.05}}, {"radius", 0.1}, {"friction", 0.3}};
  EXPECT_NE(refusal(document), "");
  document["cloth"]["pinned"] = {{0, 0}};
  EXPECT_EQ(refusal(document), "");
}

TEST(InitialContact, ARestingClothIsNotInsideAPlane) {
  for (const double offset : {0.0, 0.5 * kInitialContactTolerance}) {
    json document = small_cloth();
    document["plane"] = plane_at(1.0 + offset);
    EXPECT_EQ(refusal(document), "") << "plane at 1 + " << offset;
  }
  json document = small_cloth();
  document["plane"] = plane_at(1.0 + 2.0 * kInitialContactTolerance);
  const std::string message = refusal(document);
  EXPECT_NE(message.find("inside.json: /plane: expected the cloth to start in front of the plane, "
                         "got 100 of 100 free vertices behind it, up to 0.0002 m deep"),
            std::string::npos)
      << message;
}

TEST(InitialContact, NamesEachColliderByItsPathInTheFile) {
  json document = small_cloth();
  document["plane"] = plane_at(0.0);
  document["planes"] = json::array({plane_at(0.5), plane_at(1.05)});
  EXPECT_EQ(collider_json_path(scene_of(document), false, 0), "/plane");
  EXPECT_EQ(collider_json_path(scene_of(document), false, 2), "/planes/1");
  EXPECT_NE(refusal(document).find("inside.json: /planes/1: "), std::string::npos);

  json listed = with_sphere_through_the_cloth(small_cloth());
  listed["spheres"] = json::array({listed["sphere"]});
  listed.erase("sphere");
  listed["planes"] = json::array({plane_at(1.05)});
  const std::string message = refusal(listed);
  EXPECT_EQ(message.rfind("inside.json: /spheres/0: ", 0), 0u) << message;
  EXPECT_NE(message.find("; also in /planes/0;"), std::string::npos) << message;
}

}  // namespace
}  // namespace clothcmp
