// Which frames compare draws by default: first, middle, last, and the frame where the runs
// differ most, which the other three may all miss.
#include <gtest/gtest.h>

#include <vector>

#include "compare/comparison/pictures.h"

namespace {

using clothcmp::SampledRun;
using clothcmp::Vec3;

// A run of two vertices over `frames` frames, its second vertex `offset(k)` m up at frame k.
template <class Offset>
SampledRun two_vertices(int frames, Offset offset) {
  SampledRun run;
  for (int k = 0; k < frames; ++k) {
    const std::vector<Vec3> x = {Vec3::Zero(), Vec3(0.0, offset(k), 0.0)};
    run.positions.push_back(x);
    run.velocities.push_back(std::vector<Vec3>(2, Vec3::Zero()));
  }
  return run;
}

TEST(PictureFrames, TheDefaultIncludesTheFrameOfTheLargestVertexDistance) {
  const SampledRun a = two_vertices(11, [](int) { return 0.0; });
  const SampledRun b = two_vertices(11, [](int k) { return k == 3 ? 0.5 : 0.01 * k; });
  const std::vector<std::int64_t> frames = clothcmp::picture_frames({a, b}, {});
  EXPECT_EQ(frames, (std::vector<std::int64_t>{0, 3, 5, 10}));
  // Where the largest distance is at the last frame, nothing is drawn twice.
  const SampledRun c = two_vertices(11, [](int k) { return 0.01 * k; });
  EXPECT_EQ(clothcmp::picture_frames({a, c}, {}), (std::vector<std::int64_t>{0, 5, 10}));
  // Frames the user chose are drawn as chosen.
  EXPECT_EQ(clothcmp::picture_frames({a, b}, {7}), (std::vector<std::int64_t>{7}));
}

}  // namespace
