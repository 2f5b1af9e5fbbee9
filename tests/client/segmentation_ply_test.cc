#include "client/segmentation_ply.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace gallop::client {
namespace {

// Hue in degrees [0, 360) of a colour with some saturation.
double Hue(const FaceColor& c) {
  const double r = c[0] / 255.0, g = c[1] / 255.0, b = c[2] / 255.0;
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  const double d = mx - mn;
  if (d <= 0) return -1;
  double h;
  if (mx == r) {
    h = std::fmod((g - b) / d, 6.0);
  } else if (mx == g) {
    h = (b - r) / d + 2;
  } else {
    h = (r - g) / d + 4;
  }
  h *= 60;
  return h < 0 ? h + 360 : h;
}

TEST(SegmentationPlyTest, WarmColorsAreRedToYellowAndColdColorsGreenToPurple) {
  for (int k = 0; k < 40; ++k) {
    const double warm = Hue(WarmColor(k));
    EXPECT_GE(warm, 0.0) << k;
    EXPECT_LE(warm, 60.0) << k;
    const double cold = Hue(ColdColor(k));
    EXPECT_GE(cold, 115.0) << k;
    EXPECT_LE(cold, 295.0) << k;
  }
}

TEST(SegmentationPlyTest, FirstThirtyColorsOfEachBandAreDistinct) {
  std::set<FaceColor> warm, cold;
  for (int k = 0; k < 30; ++k) {
    warm.insert(WarmColor(k));
    cold.insert(ColdColor(k));
  }
  EXPECT_EQ(warm.size(), 30u);
  EXPECT_EQ(cold.size(), 30u);
}

TEST(SegmentationPlyTest, FacesTakeTheColourOfTheirNode) {
  // Two active segments (2 and 5) as deformed nodes 0 and 1, then two rigid nodes, the second
  // one the larger.
  KeyFrame kf;
  kf.first_frame = 4;
  kf.last_frame = 9;
  kf.active_segments = {2, 5};
  kf.graph.kinds = {NodeKind::kDeformed, NodeKind::kDeformed, NodeKind::kRigid, NodeKind::kRigid};
  kf.graph.sizes = {1, 2, 1, 2};
  kf.node_of_triangle = {3, 0, 1, 1, 2, 3};
  const std::vector<FaceColor> colors = KeyFrameFaceColors(kf);
  ASSERT_EQ(colors.size(), 6u);
  EXPECT_EQ(colors[1], WarmColor(2));
  EXPECT_EQ(colors[2], WarmColor(5));
  EXPECT_EQ(colors[3], WarmColor(5));
  EXPECT_EQ(colors[0], ColdColor(0));
  EXPECT_EQ(colors[5], ColdColor(0));
  EXPECT_EQ(colors[4], ColdColor(1));
  kf.node_of_triangle[4] = 7;  // no such node
  EXPECT_EQ(KeyFrameFaceColors(kf)[4], (FaceColor{128, 128, 128}));
  EXPECT_EQ(KeyFramePlyName(3, kf), "keyframe_003_frames_0004-0009.ply");
}

}  // namespace
}  // namespace gallop::client
