// The Bullet body is our mesh: same nodes in the same order, same springs (kind, rest
// length), same masses and pins, for every CS184 scene and both Bullet paths. Read back
// from btSoftBody after a few steps, so Bullet's own rest-length reset would show.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "bullet_ref/bullet_ref.h"
#include "core/model.h"
#include "core/scene.h"

namespace {

using bullet_ref::Path;
using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::Vec3;

const char* const kScenes[] = {"pinned2", "pinned4", "plane", "selfCollision", "sphere"};

SceneDef cs184_scene(const std::string& name) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/" + name + ".json");
}

// Bit-equal in the double build; the float build rounds every value to float.
double tolerance(double value) {
  return bullet_ref::uses_double_precision() ? 0.0 : 1e-6 * std::abs(value);
}

void expect_same_body(const Model& model, const bullet_ref::Topology& body,
                      const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(body.node_mass.size(), static_cast<std::size_t>(model.vertex_count()));
  for (int i = 0; i < model.vertex_count(); ++i) {
    const double mass = model.pinned[i] ? 0.0 : model.mass[i];
    EXPECT_NEAR(body.node_mass[i], mass, tolerance(mass)) << "node " << i;
  }

  std::size_t j = 0;
  for (const clothcmp::Spring& s : model.springs) {
    if (!model.kind_enabled[static_cast<int>(s.kind)]) continue;
    ASSERT_LT(j, body.links.size());
    const bullet_ref::Topology::Link& l = body.links[j];
    EXPECT_EQ(l.a, s.a) << "link " << j;
    EXPECT_EQ(l.b, s.b) << "link " << j;
    EXPECT_NEAR(l.rest_length, s.rest_length, tolerance(s.rest_length)) << "link " << j;
    EXPECT_EQ(l.bending, s.kind == clothcmp::SpringKind::bending) << "link " << j;
    ++j;
  }
  EXPECT_EQ(body.links.size(), j) << "Bullet has links the Model does not";

  ASSERT_EQ(body.faces.size(), model.triangles.size());
  for (std::size_t f = 0; f < model.triangles.size(); ++f) {
    EXPECT_EQ(body.faces[f][0], model.triangles[f][0]);
    EXPECT_EQ(body.faces[f][1], model.triangles[f][1]);
    EXPECT_EQ(body.faces[f][2], model.triangles[f][2]);
  }
}

class BulletTopology : public testing::TestWithParam<const char*> {};

TEST_P(BulletTopology, BodyEqualsModelAfterSteps) {
  const SceneDef scene = cs184_scene(GetParam());
  const Model model = clothcmp::build_model(scene);
  for (Path path : {Path::classic, Path::deformable}) {
    expect_same_body(model, bullet_ref::inspect(path, model, scene, 3),
                     std::string(GetParam()) + " " + bullet_ref::path_name(path));
  }
}

TEST_P(BulletTopology, NodesStartAtTheModelsPositions) {
  const SceneDef scene = cs184_scene(GetParam());
  const Model model = clothcmp::build_model(scene);
  const bullet_ref::Topology body = bullet_ref::inspect(Path::classic, model, scene, 0);
  ASSERT_EQ(body.node_position.size(), model.initial_positions.size());
  for (int i = 0; i < model.vertex_count(); ++i) {
    const Vec3& x = model.initial_positions[i];
    EXPECT_LE((body.node_position[i] - x).norm(), tolerance(x.norm())) << "node " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Cs184Scenes, BulletTopology, testing::ValuesIn(kScenes));

TEST(BulletTopology, DisabledKindsMakeNoLinks) {
  SceneDef scene = cs184_scene("pinned2");
  scene.cloth.enable_bending = false;
  scene.cloth.enable_shearing = false;
  const Model model = clothcmp::build_model(scene);
  const bullet_ref::Topology body = bullet_ref::inspect(Path::classic, model, scene, 1);
  for (const bullet_ref::Topology::Link& l : body.links) EXPECT_FALSE(l.bending);
  const int nw = model.nw, nh = model.nh;
  EXPECT_EQ(body.links.size(), static_cast<std::size_t>((nw - 1) * nh + nw * (nh - 1)));
  expect_same_body(model, body, "structural only");
}

// kLST follows the link's combined inverse mass: a link to a pin gets its own material.
TEST(BulletTopology, LinksToPinsGetTheirOwnStiffness) {
  const SceneDef scene = cs184_scene("pinned2");
  const Model model = clothcmp::build_model(scene);
  const bullet_ref::Topology body = bullet_ref::inspect(Path::classic, model, scene, 0);
  std::size_t j = 0;
  double free_klst = 0.0, pinned_klst = 0.0;
  for (const clothcmp::Spring& s : model.springs) {
    if (!model.kind_enabled[static_cast<int>(s.kind)]) continue;
    if (s.kind == clothcmp::SpringKind::structural) {
      const bool to_pin = model.pinned[s.a] || model.pinned[s.b];
      (to_pin ? pinned_klst : free_klst) = body.links[j].klst;
    }
    ++j;
  }
  EXPECT_GT(free_klst, 0.0);
  EXPECT_GT(pinned_klst, 0.0);
  EXPECT_LT(pinned_klst, free_klst) << "one free end needs less kLST for the same ks";
}

}  // namespace
