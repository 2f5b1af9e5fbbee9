#include "core/synthetic/quadruped.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/analysis/strain.h"
#include "core/mesh_topology.h"
#include "tests/test_support.h"

namespace gallop::synthetic {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::AllOf;
using ::testing::HasSubstr;

std::vector<QuadrupedRig> StandardRigs() {
  std::vector<QuadrupedRig> rigs;
  for (const BodyShape& body : StandardBodies()) {
    absl::StatusOr<QuadrupedRig> rig = BuildQuadrupedRig(body);
    EXPECT_THAT(rig, IsOk()) << body.name;
    if (rig.ok()) rigs.push_back(*std::move(rig));
  }
  return rigs;
}

bool SameFrame(const DeformingMesh& a, int p, const DeformingMesh& b, int q) {
  const size_t n = static_cast<size_t>(a.num_vertices()) * 3;
  return a.num_vertices() == b.num_vertices() &&
         std::memcmp(a.positions().data() + p * n, b.positions().data() + q * n,
                     n * sizeof(float)) == 0;
}

Eigen::Vector3d Position(const DeformingMesh& mesh, int frame, int v) {
  return mesh.frame(frame).row(v).cast<double>().transpose();
}

// Least-squares rotation taking the centred points `from` onto the centred points `to`
// (Kabsch).
Eigen::Matrix3d FitRotation(const std::vector<Eigen::Vector3d>& from,
                            const std::vector<Eigen::Vector3d>& to) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    ca += from[i];
    cb += to[i];
  }
  ca /= from.size();
  cb /= to.size();
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) h += (from[i] - ca) * (to[i] - cb).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixV() * d * svd.matrixU().transpose();
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// World rotation of every joint: the product of the local rotations down the chain.
std::array<Eigen::Matrix3d, kNumJoints> WorldRotations(const SkeletonPose& pose) {
  std::array<Eigen::Matrix3d, kNumJoints> world;
  for (int j = 0; j < kNumJoints; ++j) {
    const double angle = pose.rotation[j].norm();
    const Eigen::Matrix3d local =
        angle > 0 ? Eigen::AngleAxisd(angle, pose.rotation[j] / angle).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
    world[j] = JointParent(j) < 0 ? local : Eigen::Matrix3d(world[JointParent(j)] * local);
  }
  return world;
}

// Vertices that only `joint` moves (a single influence).
std::vector<int> RigidVertices(const QuadrupedRig& rig, int joint) {
  std::vector<int> out;
  for (size_t v = 0; v < rig.skin.size(); ++v) {
    if (rig.skin[v].count == 1 && rig.skin[v].joint[0] == joint) out.push_back(static_cast<int>(v));
  }
  return out;
}

double MaxAbsAngle(const SkeletonPose& pose, int joint) { return pose.rotation[joint].norm(); }

TEST(QuadrupedTest, MotionNamesRoundTrip) {
  const std::vector<Motion> motions = AllMotions();
  const std::vector<std::string> names = {"walk", "trot", "gallop", "jump", "head-nod", "stand"};
  ASSERT_EQ(motions.size(), names.size());
  for (size_t i = 0; i < motions.size(); ++i) {
    EXPECT_EQ(MotionName(motions[i]), names[i]);
    EXPECT_EQ(MotionFromName(names[i]), motions[i]);
  }
  EXPECT_EQ(MotionFromName("canter"), std::nullopt);
}

TEST(QuadrupedTest, StandardBodiesAreClosedOrientedSingleComponents) {
  for (const QuadrupedRig& rig : StandardRigs()) {
    SCOPED_TRACE(rig.body);
    const TriangleMatrix& t = rig.triangles;
    const int num_vertices = static_cast<int>(rig.bind_positions.size());
    ASSERT_EQ(rig.skin.size(), rig.bind_positions.size());
    ASSERT_EQ(rig.part.size(), rig.bind_positions.size());

    // Each directed edge exactly once and its reverse present: a closed, consistently oriented
    // surface in which every edge has two triangles.
    std::map<std::pair<int, int>, int> directed;
    std::vector<char> used(num_vertices, 0);
    double area_sum = 0, area_min = 1e300, volume = 0;
    for (Eigen::Index i = 0; i < t.rows(); ++i) {
      ASSERT_TRUE(t(i, 0) != t(i, 1) && t(i, 1) != t(i, 2) && t(i, 0) != t(i, 2)) << i;
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(t(i, k), 0);
        ASSERT_LT(t(i, k), num_vertices);
        used[t(i, k)] = 1;
        ++directed[{t(i, k), t(i, (k + 1) % 3)}];
      }
      const Eigen::Vector3d& a = rig.bind_positions[t(i, 0)];
      const Eigen::Vector3d& b = rig.bind_positions[t(i, 1)];
      const Eigen::Vector3d& c = rig.bind_positions[t(i, 2)];
      const double area = 0.5 * (b - a).cross(c - a).norm();
      area_sum += area;
      area_min = std::min(area_min, area);
      volume += a.dot(b.cross(c)) / 6;
    }
    for (const auto& [edge, count] : directed) {
      ASSERT_EQ(count, 1) << edge.first << "->" << edge.second;
      ASSERT_TRUE(directed.count({edge.second, edge.first})) << edge.first << "->" << edge.second;
    }
    EXPECT_TRUE(std::all_of(used.begin(), used.end(), [](char u) { return u != 0; }));
    // Genus 0: V - E + F = 2 (a pinched vertex or a handle would lower it).
    const int num_edges = static_cast<int>(directed.size() / 2);
    EXPECT_EQ(num_vertices - num_edges + t.rows(), 2);
    EXPECT_GT(area_min, 1e-3 * area_sum / t.rows());
    EXPECT_GT(volume, 0) << "triangles must face outward";

    // One edge-connected component.
    const TriangleAdjacency adjacency = BuildTriangleAdjacency(t);
    std::vector<char> seen(t.rows(), 0);
    std::vector<int> stack = {0};
    seen[0] = 1;
    int reached = 0;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      ++reached;
      for (int g : adjacency.of(f)) {
        if (!seen[g]) {
          seen[g] = 1;
          stack.push_back(g);
        }
      }
    }
    EXPECT_EQ(reached, t.rows());
  }
}

TEST(QuadrupedTest, StandardBodiesDifferInProportionsAndResolution) {
  const std::vector<BodyShape> bodies = StandardBodies();
  const std::vector<QuadrupedRig> rigs = StandardRigs();
  ASSERT_GE(rigs.size(), 5u);
  std::set<std::string> names;
  std::set<Eigen::Index> triangle_counts;
  std::vector<Eigen::Vector3d> extents;
  for (const QuadrupedRig& rig : rigs) {
    names.insert(rig.body);
    triangle_counts.insert(rig.triangles.rows());
    EXPECT_GE(rig.triangles.rows(), 1500) << rig.body;
    EXPECT_LE(rig.triangles.rows(), 6000) << rig.body;
    Eigen::Vector3d lo = rig.bind_positions[0], hi = rig.bind_positions[0];
    for (const Eigen::Vector3d& p : rig.bind_positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    EXPECT_NEAR(lo.z(), 0, 1e-9) << rig.body << " must stand on the ground";
    extents.push_back(hi - lo);
  }
  for (const char* name : {"pony", "horse", "greyhound", "dachshund", "giraffe"}) {
    EXPECT_TRUE(names.count(name)) << name;
  }
  EXPECT_EQ(names.size(), rigs.size());
  EXPECT_EQ(triangle_counts.size(), rigs.size()) << "every body needs its own topology";
  // Proportions: height over length and width over length differ between every two bodies.
  for (size_t a = 0; a < extents.size(); ++a) {
    for (size_t b = a + 1; b < extents.size(); ++b) {
      const Eigen::Vector2d pa(extents[a].z() / extents[a].x(), extents[a].y() / extents[a].x());
      const Eigen::Vector2d pb(extents[b].z() / extents[b].x(), extents[b].y() / extents[b].x());
      EXPECT_GT((pa - pb).norm(), 0.03) << rigs[a].body << " vs " << rigs[b].body;
    }
  }
}

TEST(QuadrupedTest, EveryBodyHasTheSameSkeletonLayout) {
  for (const QuadrupedRig& rig : StandardRigs()) {
    SCOPED_TRACE(rig.body);
    const auto& jp = rig.joint_positions;
    auto at = [&](Joint j) { return jp[static_cast<int>(j)]; };
    const std::pair<Joint, Joint> mirrored[] = {{Joint::kHipLeft, Joint::kHipRight},
                                                {Joint::kKneeLeft, Joint::kKneeRight},
                                                {Joint::kShoulderLeft, Joint::kShoulderRight},
                                                {Joint::kElbowLeft, Joint::kElbowRight}};
    for (const auto& [left, right] : mirrored) {
      EXPECT_GT(at(left).y(), 0);
      EXPECT_DOUBLE_EQ(at(right).y(), -at(left).y());
    }
    EXPECT_LT(at(Joint::kHipLeft).x(), at(Joint::kShoulderLeft).x());
    EXPECT_LT(at(Joint::kKneeLeft).z(), at(Joint::kHipLeft).z());
    EXPECT_LT(at(Joint::kElbowLeft).z(), at(Joint::kShoulderLeft).z());
    EXPECT_GT(at(Joint::kNeck).x(), at(Joint::kRoot).x());
    EXPECT_GT(at(Joint::kHead).z(), at(Joint::kNeck).z());
    EXPECT_LT(at(Joint::kTail).x(), at(Joint::kHipLeft).x());
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_LT(JointParent(j), j);
      double weight = 0;
      for (const SkinInfluences& s : rig.skin) weight += s.WeightOf(j);
      if (j == static_cast<int>(Joint::kRoot)) {
        EXPECT_EQ(weight, 0) << "the root moves the body only through its children";
      } else {
        EXPECT_GT(weight, 0) << JointName(static_cast<Joint>(j)) << " moves no vertex";
        EXPECT_GE(RigidVertices(rig, j).size(), 3u)
            << JointName(static_cast<Joint>(j)) << " has no rigid segment";
      }
    }
    for (const SkinInfluences& s : rig.skin) {
      double sum = 0;
      for (int i = 0; i < s.count; ++i) sum += s.weight[i];
      ASSERT_NEAR(sum, 1, 1e-12);
    }
  }
}

TEST(QuadrupedTest, GenerationIsDeterministicAndSeeded) {
  const BodyShape horse = *FindStandardBody("horse");
  QuadrupedOptions options;
  options.frames = 12;
  const absl::StatusOr<DeformingMesh> a = GenerateQuadruped(horse, Motion::kGallop, options);
  const absl::StatusOr<DeformingMesh> b = GenerateQuadruped(horse, Motion::kGallop, options);
  ASSERT_THAT(a, IsOk());
  ASSERT_THAT(b, IsOk());
  ASSERT_EQ(a->positions().size(), b->positions().size());
  EXPECT_EQ(std::memcmp(a->positions().data(), b->positions().data(),
                        a->positions().size() * sizeof(float)),
            0);
  EXPECT_EQ(a->source(), "synthetic:horse-gallop");
  options.seed = 2;
  const absl::StatusOr<DeformingMesh> c = GenerateQuadruped(horse, Motion::kGallop, options);
  ASSERT_THAT(c, IsOk());
  EXPECT_NE(a->positions(), c->positions());
}

TEST(QuadrupedTest, StandIsExactlyStill) {
  for (const QuadrupedRig& rig : StandardRigs()) {
    QuadrupedOptions options;
    options.frames = 10;
    options.seed = 7;
    const absl::StatusOr<DeformingMesh> mesh = AnimateQuadruped(rig, Motion::kStand, options);
    ASSERT_THAT(mesh, IsOk());
    for (int f = 1; f < mesh->num_frames(); ++f) {
      EXPECT_TRUE(SameFrame(*mesh, f, *mesh, 0)) << rig.body << " frame " << f;
    }
    for (int v = 0; v < mesh->num_vertices(); ++v) {
      ASSERT_EQ(mesh->frame(0).row(v), rig.bind_positions[v].cast<float>().transpose()) << v;
    }
  }
}

TEST(QuadrupedTest, HeadNodMovesOnlyNeckAndHead) {
  for (const QuadrupedRig& rig : StandardRigs()) {
    SCOPED_TRACE(rig.body);
    QuadrupedOptions options;
    options.frames = 16;
    const absl::StatusOr<DeformingMesh> mesh = AnimateQuadruped(rig, Motion::kHeadNod, options);
    ASSERT_THAT(mesh, IsOk());
    double head_motion = 0;
    for (int v = 0; v < mesh->num_vertices(); ++v) {
      const bool nods = rig.part[v] == BodyPart::kNeck || rig.part[v] == BodyPart::kHead;
      for (int f = 1; f < mesh->num_frames(); ++f) {
        const double moved = (Position(*mesh, f, v) - Position(*mesh, 0, v)).norm();
        if (nods) {
          head_motion = std::max(head_motion, moved);
        } else {
          ASSERT_EQ(moved, 0) << "vertex " << v << " frame " << f;
        }
      }
    }
    const double size = rig.joint_positions[static_cast<int>(Joint::kHead)].z();
    EXPECT_GT(head_motion, 0.05 * size);
  }
}

// The bones of every body turn exactly as PoseAt says, so the same motion gives the same
// rotations whatever the body.
TEST(QuadrupedTest, SameMotionTurnsEveryBodysBonesAlike) {
  const std::vector<QuadrupedRig> rigs = StandardRigs();
  for (Motion motion : {Motion::kGallop, Motion::kJump, Motion::kWalk}) {
    QuadrupedOptions options;
    options.frames = 9;
    options.cycles = 1;
    std::vector<std::vector<std::array<Eigen::Matrix3d, kNumJoints>>> measured(rigs.size());
    for (size_t r = 0; r < rigs.size(); ++r) {
      const absl::StatusOr<DeformingMesh> mesh = AnimateQuadruped(rigs[r], motion, options);
      ASSERT_THAT(mesh, IsOk());
      for (int f = 0; f < mesh->num_frames(); ++f) {
        const auto expected =
            WorldRotations(PoseAt(motion, FramePhase(motion, options, f), options.seed));
        std::array<Eigen::Matrix3d, kNumJoints> got;
        got[0] = expected[0];  // the root has no vertex of its own
        for (int j = 1; j < kNumJoints; ++j) {
          std::vector<Eigen::Vector3d> from, to;
          for (int v : RigidVertices(rigs[r], j)) {
            from.push_back(rigs[r].bind_positions[v]);
            to.push_back(Position(*mesh, f, v));
          }
          ASSERT_GE(from.size(), 3u) << rigs[r].body << " " << JointName(static_cast<Joint>(j));
          got[j] = FitRotation(from, to);
          EXPECT_LT(RotationAngleBetween(got[j], expected[j]), 1e-4)
              << rigs[r].body << " " << MotionName(motion) << " frame " << f << " "
              << JointName(static_cast<Joint>(j));
        }
        measured[r].push_back(got);
      }
    }
    for (size_t r = 1; r < rigs.size(); ++r) {
      for (size_t f = 0; f < measured[r].size(); ++f) {
        for (int j = 1; j < kNumJoints; ++j) {
          EXPECT_LT(RotationAngleBetween(measured[r][f][j], measured[0][f][j]), 2e-4)
              << rigs[r].body << " vs " << rigs[0].body << " " << MotionName(motion) << " frame "
              << f << " " << JointName(static_cast<Joint>(j));
        }
      }
    }
  }
}

TEST(QuadrupedTest, EveryMotionButStandMovesJoints) {
  for (Motion motion : AllMotions()) {
    SCOPED_TRACE(std::string(MotionName(motion)));
    std::array<double, kNumJoints> peak{};
    double root_peak = 0;
    for (int i = 0; i < 64; ++i) {
      const SkeletonPose pose = PoseAt(motion, i / 64.0);
      for (int j = 0; j < kNumJoints; ++j) peak[j] = std::max(peak[j], MaxAbsAngle(pose, j));
      root_peak = std::max(root_peak, pose.root_translation.norm());
    }
    const double moved = *std::max_element(peak.begin(), peak.end());
    if (motion == Motion::kStand) {
      EXPECT_EQ(moved, 0);
      EXPECT_EQ(root_peak, 0);
      continue;
    }
    EXPECT_GT(moved, 5 * std::numbers::pi / 180);
    if (motion == Motion::kHeadNod) {
      for (int j = 0; j < kNumJoints; ++j) {
        const bool nods =
            j == static_cast<int>(Joint::kNeck) || j == static_cast<int>(Joint::kHead);
        if (nods) {
          EXPECT_GT(peak[j], 5 * std::numbers::pi / 180) << JointName(static_cast<Joint>(j));
        } else {
          EXPECT_EQ(peak[j], 0) << JointName(static_cast<Joint>(j));
        }
      }
      EXPECT_EQ(root_peak, 0);
    } else {
      for (int j = static_cast<int>(Joint::kHipLeft); j < kNumJoints; ++j) {
        EXPECT_GT(peak[j], 10 * std::numbers::pi / 180) << JointName(static_cast<Joint>(j));
      }
    }
  }
}

// Seed 0 gives the canonical gaits: trot moves diagonal pairs together, walk puts the legs a
// quarter cycle apart (hind left, front left, hind right, front right), gallop keeps the hind
// pair and the front pair a tenth of a cycle apart. "b follows a by d" is b(p) = a(p - d).
TEST(QuadrupedTest, GaitsHaveTheirFootfallPatterns) {
  const int hl = static_cast<int>(Joint::kHipLeft), hr = static_cast<int>(Joint::kHipRight);
  const int fl = static_cast<int>(Joint::kShoulderLeft);
  const int fr = static_cast<int>(Joint::kShoulderRight);
  auto swing = [](Motion m, double phase, int joint) {
    return PoseAt(m, phase, /*seed=*/0).rotation[joint].y();
  };
  for (int i = 0; i < 32; ++i) {
    const double p = i / 32.0 + 1;
    EXPECT_NEAR(swing(Motion::kTrot, p, hl), swing(Motion::kTrot, p, fr), 1e-12);
    EXPECT_NEAR(swing(Motion::kTrot, p, hr), swing(Motion::kTrot, p, fl), 1e-12);
    EXPECT_NEAR(swing(Motion::kTrot, p, hr), swing(Motion::kTrot, p - 0.5, hl), 1e-12);
    EXPECT_NEAR(swing(Motion::kWalk, p, fl), swing(Motion::kWalk, p - 0.25, hl), 1e-12);
    EXPECT_NEAR(swing(Motion::kWalk, p, hr), swing(Motion::kWalk, p - 0.5, hl), 1e-12);
    EXPECT_NEAR(swing(Motion::kWalk, p, fr), swing(Motion::kWalk, p - 0.75, hl), 1e-12);
    EXPECT_NEAR(swing(Motion::kGallop, p, hr), swing(Motion::kGallop, p - 0.1, hl), 1e-12);
    EXPECT_NEAR(swing(Motion::kGallop, p, fr), swing(Motion::kGallop, p - 0.1, fl), 1e-12);
    EXPECT_NEAR(swing(Motion::kGallop, p, fl), swing(Motion::kGallop, p - 0.45, hr), 1e-12);
  }
}

TEST(QuadrupedTest, PoseIsPeriodicAndTheSeedOnlyPerturbsIt) {
  for (Motion motion : AllMotions()) {
    SCOPED_TRACE(std::string(MotionName(motion)));
    double largest = 0, difference = 0;
    for (int i = 0; i < 16; ++i) {
      const double p = i / 16.0 + 0.01;
      const SkeletonPose a = PoseAt(motion, p, 3), b = PoseAt(motion, p + 2, 3);
      const SkeletonPose canonical = PoseAt(motion, p, 0);
      for (int j = 0; j < kNumJoints; ++j) {
        EXPECT_NEAR((a.rotation[j] - b.rotation[j]).norm(), 0, 1e-9);
        largest = std::max(largest, canonical.rotation[j].norm());
        difference = std::max(difference, (a.rotation[j] - canonical.rotation[j]).norm());
      }
    }
    if (motion == Motion::kStand) {
      EXPECT_EQ(difference, 0);
    } else {
      EXPECT_GT(difference, 0);
      // +-5 % amplitude plus +-0.02 cycles of timing on curves whose slope is at most about
      // 2 pi (or 1/0.13 per cycle for the jump keys) times their amplitude.
      EXPECT_LT(difference, 0.35 * largest);
    }
  }
}

TEST(QuadrupedTest, StrainConcentratesAtTheJoints) {
  for (const QuadrupedRig& rig : StandardRigs()) {
    SCOPED_TRACE(rig.body);
    QuadrupedOptions options;
    options.frames = 12;
    const absl::StatusOr<DeformingMesh> mesh = AnimateQuadruped(rig, Motion::kGallop, options);
    ASSERT_THAT(mesh, IsOk());
    StrainOptions strain_options;
    strain_options.reference = ReferencePose::kPrevious;
    strain_options.normalization = StrainNormalization::kNone;
    const StrainField strain = ComputeStrain(*mesh, strain_options);
    double rigid_max = 0, joint_max = 0;
    for (int t = 0; t < mesh->num_triangles(); ++t) {
      // Rigid: all three corners belong to one joint alone.
      const SkinInfluences& first = rig.skin[mesh->triangles()(t, 0)];
      bool rigid = first.count == 1;
      for (int k = 1; k < 3; ++k) {
        const SkinInfluences& s = rig.skin[mesh->triangles()(t, k)];
        rigid = rigid && s.count == 1 && s.joint[0] == first.joint[0];
      }
      const double peak = strain.raw.col(t).maxCoeff();
      if (rigid) {
        rigid_max = std::max(rigid_max, peak);
      } else {
        joint_max = std::max(joint_max, peak);
      }
    }
    EXPECT_LT(rigid_max, 1e-4);
    EXPECT_GT(joint_max, 1e-2);
  }
}

TEST(QuadrupedTest, PhaseOptionShiftsTheClip) {
  const absl::StatusOr<QuadrupedRig> rig = BuildQuadrupedRig(*FindStandardBody("pony"));
  ASSERT_THAT(rig, IsOk());
  QuadrupedOptions options;  // 60 frames, 2 cycles: frame 15 is phase 0.5
  const absl::StatusOr<DeformingMesh> base = AnimateQuadruped(*rig, Motion::kTrot, options);
  options.phase = 0.5;
  const absl::StatusOr<DeformingMesh> shifted = AnimateQuadruped(*rig, Motion::kTrot, options);
  ASSERT_THAT(base, IsOk());
  ASSERT_THAT(shifted, IsOk());
  EXPECT_TRUE(SameFrame(*shifted, 0, *base, 15));
  EXPECT_FALSE(SameFrame(*shifted, 0, *base, 0));
}

TEST(QuadrupedTest, TravelTranslatesTheWholeBody) {
  const absl::StatusOr<QuadrupedRig> rig = BuildQuadrupedRig(*FindStandardBody("greyhound"));
  ASSERT_THAT(rig, IsOk());
  QuadrupedOptions options;
  options.frames = 8;
  const absl::StatusOr<DeformingMesh> still = AnimateQuadruped(*rig, Motion::kGallop, options);
  options.travel = 1.5;
  const absl::StatusOr<DeformingMesh> moving = AnimateQuadruped(*rig, Motion::kGallop, options);
  ASSERT_THAT(still, IsOk());
  ASSERT_THAT(moving, IsOk());
  for (int f = 0; f < options.frames; ++f) {
    const double dx = rig->leg_length * 1.5 * FramePhase(Motion::kGallop, options, f);
    for (int v = 0; v < still->num_vertices(); v += 7) {
      const Eigen::Vector3d d = Position(*moving, f, v) - Position(*still, f, v);
      ASSERT_NEAR(d.x(), dx, 1e-5);
      ASSERT_NEAR(d.y(), 0, 1e-6);
      ASSERT_NEAR(d.z(), 0, 1e-6);
    }
  }
}

TEST(QuadrupedTest, NaturalCadenceSetsTheCycleCount) {
  QuadrupedOptions options;
  options.frames = 60;
  options.frame_rate = 30;
  options.cycles = 0;
  EXPECT_DOUBLE_EQ(FramePhase(Motion::kGallop, options, 60), 2 * NaturalCadenceHz(Motion::kGallop));
  EXPECT_DOUBLE_EQ(FramePhase(Motion::kWalk, options, 30), NaturalCadenceHz(Motion::kWalk));
  options.cycles = 3;
  options.phase = 0.25;
  EXPECT_DOUBLE_EQ(FramePhase(Motion::kWalk, options, 20), 1.25);
}

TEST(QuadrupedTest, RejectsInvalidBodies) {
  struct Case {
    const char* field;
    void (*mutate)(BodyShape&);
  };
  const Case cases[] = {
      {"torso_length", [](BodyShape& b) { b.torso_length = 0; }},
      {"torso_radius", [](BodyShape& b) { b.torso_radius = -1; }},
      {"torso_width", [](BodyShape& b) { b.torso_width = 3; }},
      {"leg_length", [](BodyShape& b) { b.leg_length = std::nan(""); }},
      {"leg_radius", [](BodyShape& b) { b.leg_radius = 0; }},
      {"knee_fraction", [](BodyShape& b) { b.knee_fraction = 0.9; }},
      {"neck_length", [](BodyShape& b) { b.neck_length = 0; }},
      {"neck_radius", [](BodyShape& b) { b.neck_radius = 0; }},
      {"neck_elevation_deg", [](BodyShape& b) { b.neck_elevation_deg = 90; }},
      {"head_length", [](BodyShape& b) { b.head_length = 0; }},
      {"head_radius", [](BodyShape& b) { b.head_radius = 0; }},
      {"head_pitch_deg", [](BodyShape& b) { b.head_pitch_deg = 60; }},
      {"tail_length", [](BodyShape& b) { b.tail_length = 0; }},
      {"tail_radius", [](BodyShape& b) { b.tail_radius = 0; }},
      {"torso_segments", [](BodyShape& b) { b.torso_segments = 31; }},
      {"torso_rings", [](BodyShape& b) { b.torso_rings = 1; }},
      {"cap_rings", [](BodyShape& b) { b.cap_rings = 0; }},
      {"leg_rings", [](BodyShape& b) { b.leg_rings = 2; }},
      {"neck_rings", [](BodyShape& b) { b.neck_rings = 1; }},
      {"head_rings", [](BodyShape& b) { b.head_rings = 1; }},
      {"tail_rings", [](BodyShape& b) { b.tail_rings = 1; }},
      {"touch", [](BodyShape& b) { b.torso_length = 0.1; }},
      {"past the side", [](BodyShape& b) { b.leg_radius = 0.1; }},
  };
  for (const Case& c : cases) {
    BodyShape body;
    c.mutate(body);
    const absl::StatusOr<QuadrupedRig> rig = BuildQuadrupedRig(body);
    EXPECT_THAT(rig, StatusIs(absl::StatusCode::kInvalidArgument,
                              AllOf(HasSubstr(c.field), HasSubstr("horse"))))
        << c.field;
  }
}

TEST(QuadrupedTest, RejectsInvalidOptions) {
  const absl::StatusOr<QuadrupedRig> rig = BuildQuadrupedRig(BodyShape{});
  ASSERT_THAT(rig, IsOk());
  struct Case {
    const char* field;
    void (*mutate)(QuadrupedOptions&);
  };
  const Case cases[] = {
      {"frames", [](QuadrupedOptions& o) { o.frames = 1; }},
      {"frame_rate", [](QuadrupedOptions& o) { o.frame_rate = 0; }},
      {"cycles", [](QuadrupedOptions& o) { o.cycles = INFINITY; }},
      {"phase", [](QuadrupedOptions& o) { o.phase = std::nan(""); }},
      {"travel", [](QuadrupedOptions& o) { o.travel = -INFINITY; }},
  };
  for (const Case& c : cases) {
    QuadrupedOptions options;
    c.mutate(options);
    const absl::StatusOr<DeformingMesh> mesh = AnimateQuadruped(*rig, Motion::kWalk, options);
    EXPECT_THAT(mesh, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.field))) << c.field;
  }
}

}  // namespace
}  // namespace gallop::synthetic
