#include "core/synthetic/tube.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/mesh_topology.h"
#include "tests/test_support.h"

namespace gallop::synthetic {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

Eigen::Vector3d Position(const DeformingMesh& mesh, int frame, int vertex) {
  return mesh.frame(frame).row(vertex).transpose().cast<double>();
}

TubeOptions OneJoint(std::vector<BendKey> schedule) {
  TubeOptions o;
  o.rings = 13;
  o.segments = 8;
  o.num_frames = 5;
  TubeJoint joint;
  joint.schedule = std::move(schedule);
  o.joints = {joint};
  return o;
}

TEST(TubeTest, CountsFollowRingsSegmentsAndCaps) {
  TubeOptions o = OneJoint({});
  absl::StatusOr<DeformingMesh> capped = MakeTube(o);
  ASSERT_THAT(capped, IsOk());
  EXPECT_EQ(capped->num_vertices(), 13 * 8 + 2);
  EXPECT_EQ(capped->num_triangles(), 2 * 12 * 8 + 2 * 8);
  EXPECT_EQ(capped->num_frames(), 5);
  o.capped = false;
  absl::StatusOr<DeformingMesh> open = MakeTube(o);
  ASSERT_THAT(open, IsOk());
  EXPECT_EQ(open->num_vertices(), 13 * 8);
  EXPECT_EQ(open->num_triangles(), 2 * 12 * 8);
}

TEST(TubeTest, CappedTubeIsClosedAndOpenTubeHasTwoBoundaryRings) {
  TubeOptions o = OneJoint({});
  const TriangleAdjacency closed = BuildTriangleAdjacency(MakeTube(o)->triangles());
  for (int t = 0; t < closed.num_triangles(); ++t) EXPECT_EQ(closed.of(t).size(), 3u) << t;
  o.capped = false;
  const TriangleAdjacency open = BuildTriangleAdjacency(MakeTube(o)->triangles());
  int boundary = 0;
  for (int t = 0; t < open.num_triangles(); ++t) boundary += open.of(t).size() == 2;
  EXPECT_EQ(boundary, 2 * 8);  // one triangle per quad on the first and last ring
}

TEST(TubeTest, TrianglesFaceOutward) {
  const DeformingMesh mesh = *MakeTube(OneJoint({}));
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3d a = Position(mesh, 0, mesh.triangles()(t, 0));
    const Eigen::Vector3d b = Position(mesh, 0, mesh.triangles()(t, 1));
    const Eigen::Vector3d c = Position(mesh, 0, mesh.triangles()(t, 2));
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    const Eigen::Vector3d centroid = (a + b + c) / 3;
    Eigen::Vector3d outward(centroid.x(), centroid.y(), 0);  // side: away from the axis
    if (t >= 2 * 12 * 8) outward = Eigen::Vector3d(0, 0, centroid.z() > 6 ? 1 : -1);  // caps
    EXPECT_GT(normal.dot(outward), 0) << "triangle " << t;
  }
}

TEST(TubeTest, ScheduleIsPiecewiseLinearAndHeldOutsideItsKeys) {
  const std::vector<BendKey> keys = {{10, 0}, {20, 90}, {30, 90}, {40, 30}};
  EXPECT_EQ(ScheduledAngle(keys, 0), 0);
  EXPECT_EQ(ScheduledAngle(keys, 10), 0);
  EXPECT_DOUBLE_EQ(ScheduledAngle(keys, 15), 45);
  EXPECT_EQ(ScheduledAngle(keys, 20), 90);
  EXPECT_EQ(ScheduledAngle(keys, 25), 90);
  EXPECT_DOUBLE_EQ(ScheduledAngle(keys, 35), 60);
  EXPECT_EQ(ScheduledAngle(keys, 99), 30);
  EXPECT_EQ(ScheduledAngle({}, 5), 0);
}

TEST(TubeTest, BendingRotatesTheTipRigidlyAboutThePivot) {
  // 90 degrees at frame 4 about the pivot (0, 0, 6): the top centre (0, 0, 12) goes to (6, 0, 6)
  // when bending toward +x and to (0, 6, 6) toward +y.
  for (const auto& [direction, expected] :
       {std::pair(0.0, Eigen::Vector3d(6, 0, 6)), std::pair(90.0, Eigen::Vector3d(0, 6, 6))}) {
    TubeOptions o = OneJoint({{0, 0}, {4, 90}});
    o.joints[0].direction_deg = direction;
    const DeformingMesh mesh = *MakeTube(o);
    const int top = mesh.num_vertices() - 1, bottom = top - 1;
    EXPECT_LT((Position(mesh, 4, top) - expected).norm(), 1e-5) << direction;
    EXPECT_LT((Position(mesh, 4, bottom) - Eigen::Vector3d::Zero()).norm(), 1e-6);
    // The last ring keeps its shape: distances to the top centre are the radius.
    for (int k = 0; k < 8; ++k) {
      EXPECT_NEAR((Position(mesh, 4, 12 * 8 + k) - Position(mesh, 4, top)).norm(), 1, 1e-5);
    }
  }
}

TEST(TubeTest, ChainedJointsCompose) {
  // Figure 5-22 at rest end: both joints at 90 degrees toward +x. Rotating (0,0,12) about
  // (0,0,8) gives (4,0,8); then about (0,0,4) gives (4,0,0).
  const DeformingMesh mesh = Figure522Tube();
  const int top = mesh.num_vertices() - 1;
  EXPECT_LT((Position(mesh, 59, top) - Eigen::Vector3d(4, 0, 0)).norm(), 1e-5);
  EXPECT_LT((Position(mesh, 10, top) - Eigen::Vector3d(0, 0, 12)).norm(), 1e-6);
}

TEST(TubeTest, PresetsAreSmallAndHoldStillWhereTheThesisDoes) {
  const DeformingMesh a = Figure520Tube();
  EXPECT_EQ(a.num_frames(), 60);
  EXPECT_EQ(a.num_triangles(), 3136);
  const size_t frame_floats = static_cast<size_t>(a.num_vertices()) * 3;
  auto same = [&](const DeformingMesh& m, int p, int q) {
    return std::equal(m.positions().begin() + p * frame_floats,
                      m.positions().begin() + (p + 1) * frame_floats,
                      m.positions().begin() + q * frame_floats);
  };
  EXPECT_TRUE(same(a, 0, 10));
  EXPECT_TRUE(same(a, 25, 35));
  EXPECT_TRUE(same(a, 0, 59));
  EXPECT_FALSE(same(a, 10, 11));
  const DeformingMesh b = Figure522Tube();
  EXPECT_EQ(b.num_frames(), 60);
  EXPECT_TRUE(same(b, 40, 59));
  EXPECT_FALSE(same(b, 0, 40));
  EXPECT_EQ(Figure520Tube().positions(), a.positions());  // deterministic
}

TEST(TubeTest, InvalidOptionsAreRejectedNamingTheField) {
  struct Case {
    std::string name;
    void (*edit)(TubeOptions&);
    std::string message;
  };
  const std::vector<Case> cases = {
      {"radius", [](TubeOptions& o) { o.radius = 0; }, "radius"},
      {"length", [](TubeOptions& o) { o.length = -1; }, "length"},
      {"rings", [](TubeOptions& o) { o.rings = 1; }, "rings"},
      {"segments", [](TubeOptions& o) { o.segments = 2; }, "segments"},
      {"frames", [](TubeOptions& o) { o.num_frames = 1; }, "num_frames"},
      {"blend width", [](TubeOptions& o) { o.joints[0].blend_half_width = 0; }, "blend_half_width"},
      {"zone outside", [](TubeOptions& o) { o.joints[0].height = 11; }, "blend zone"},
      {"zones overlap",
       [](TubeOptions& o) {
         o.joints.push_back(o.joints[0]);
         o.joints[1].height = 7;
       },
       "previous joint"},
      {"schedule order",
       [](TubeOptions& o) {
         o.joints[0].schedule = {{5, 0}, {5, 10}};
       },
       "schedule key 1"},
  };
  for (const Case& c : cases) {
    TubeOptions o = OneJoint({{0, 0}, {4, 45}});
    c.edit(o);
    const absl::StatusOr<DeformingMesh> mesh = MakeTube(o);
    EXPECT_THAT(mesh, StatusIs(absl::StatusCode::kInvalidArgument)) << c.name;
    EXPECT_THAT(std::string(mesh.status().message()), ::testing::HasSubstr(c.message)) << c.name;
  }
}

}  // namespace
}  // namespace gallop::synthetic
