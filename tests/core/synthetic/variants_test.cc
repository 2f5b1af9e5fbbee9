#include "core/synthetic/variants.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "core/analysis/strain.h"
#include "core/synthetic/quadruped.h"
#include "tests/test_support.h"

namespace gallop::synthetic {
namespace {

using ::gallop::testing::IsOk;

// The horse walking, 12 frames: a closed, outward-oriented mesh.
const DeformingMesh& Horse() {
  static const DeformingMesh* mesh = [] {
    QuadrupedOptions options;
    options.frames = 12;
    return new DeformingMesh(*GenerateQuadruped(BodyShape{}, Motion::kWalk, options));
  }();
  return *mesh;
}

// The volume enclosed by frame f (divergence theorem over the oriented triangles).
double Volume(const DeformingMesh& mesh, int f) {
  const auto x = mesh.frame(f);
  double volume = 0;
  for (Eigen::Index t = 0; t < mesh.triangles().rows(); ++t) {
    const Eigen::Vector3d a = x.row(mesh.triangles()(t, 0)).cast<double>().transpose();
    const Eigen::Vector3d b = x.row(mesh.triangles()(t, 1)).cast<double>().transpose();
    const Eigen::Vector3d c = x.row(mesh.triangles()(t, 2)).cast<double>().transpose();
    volume += a.dot(b.cross(c)) / 6;
  }
  return volume;
}

TEST(VariantsTest, NormalOffsetMovesEveryVertexByTheFractionOfTheDiagonalOutward) {
  const DeformingMesh& horse = Horse();
  const double diagonal = BoundingBoxDiagonal(horse);
  const absl::StatusOr<DeformingMesh> thick = NormalOffset(horse, 0.02);
  ASSERT_THAT(thick, IsOk());
  ASSERT_EQ(thick->num_vertices(), horse.num_vertices());
  for (int f : {0, 11}) {
    for (int v = 0; v < horse.num_vertices(); v += 97) {
      const double moved = (thick->frame(f).row(v) - horse.frame(f).row(v)).cast<double>().norm();
      EXPECT_NEAR(moved, 0.02 * diagonal, 1e-4 * diagonal) << "frame " << f << " vertex " << v;
    }
    EXPECT_GT(Volume(*thick, f), Volume(horse, f) * 1.05) << "frame " << f;
  }
  const absl::StatusOr<DeformingMesh> thin = NormalOffset(horse, -0.005);
  ASSERT_THAT(thin, IsOk());
  EXPECT_LT(Volume(*thin, 0), Volume(horse, 0));
}

TEST(VariantsTest, AxisStretchScalesOneCoordinateAboutTheFirstFramesCentre) {
  const DeformingMesh& horse = Horse();
  const absl::StatusOr<DeformingMesh> long_horse = AxisStretch(horse, 0, 1.6);
  ASSERT_THAT(long_horse, IsOk());
  const auto before = horse.frame(0);
  const auto after = long_horse->frame(0);
  EXPECT_NEAR(after.col(0).maxCoeff() - after.col(0).minCoeff(),
              1.6 * (before.col(0).maxCoeff() - before.col(0).minCoeff()), 1e-4);
  EXPECT_NEAR(after.col(0).maxCoeff() + after.col(0).minCoeff(),
              before.col(0).maxCoeff() + before.col(0).minCoeff(), 1e-4);
  EXPECT_EQ(after.col(1), before.col(1));
  EXPECT_EQ(after.col(2), before.col(2));
  EXPECT_FALSE(AxisStretch(horse, 3, 1.2).ok());
  EXPECT_FALSE(AxisStretch(horse, 0, 0).ok());
}

TEST(VariantsTest, SubdivisionQuadruplesTrianglesAndKeepsTheSurfaceAndItsStrains) {
  const DeformingMesh& horse = Horse();
  const absl::StatusOr<DeformingMesh> fine = SubdivideUntil(horse, 4 * horse.num_triangles());
  ASSERT_THAT(fine, IsOk());
  EXPECT_EQ(fine->num_triangles(), 4 * horse.num_triangles());
  EXPECT_EQ(fine->num_frames(), horse.num_frames());
  // A closed mesh: V - E + F = 2, so each level adds E = 3F / 2 vertices.
  EXPECT_EQ(fine->num_vertices(), horse.num_vertices() + 3 * horse.num_triangles() / 2);
  EXPECT_NEAR(Volume(*fine, 5), Volume(horse, 5), 1e-6 * std::abs(Volume(horse, 5)));
  // Each child triangle is its parent shrunk by one half and deforms as it does.
  StrainOptions options;
  options.reference = ReferencePose::kPrevious;
  const StrainField coarse_strain = ComputeStrain(horse, options);
  const StrainField fine_strain = ComputeStrain(*fine, options);
  for (int t = 0; t < horse.num_triangles(); t += 53) {
    for (int child = 0; child < 4; ++child) {
      EXPECT_NEAR(fine_strain.raw(6, 4 * t + child), coarse_strain.raw(6, t), 1e-3)
          << "triangle " << t << " child " << child;
    }
  }
  const absl::StatusOr<DeformingMesh> same = SubdivideUntil(horse, horse.num_triangles());
  ASSERT_THAT(same, IsOk());
  EXPECT_EQ(same->num_triangles(), horse.num_triangles());
}

TEST(VariantsTest, RateAndCropVariantsKeepTheFramesTheyName) {
  const DeformingMesh& horse = Horse();
  const size_t stride = static_cast<size_t>(horse.num_vertices()) * 3;
  const absl::StatusOr<DeformingMesh> every2 = Subsample(horse, 2);
  ASSERT_THAT(every2, IsOk());
  ASSERT_EQ(every2->num_frames(), 6);
  EXPECT_EQ(every2->frame(3), horse.frame(6));
  const absl::StatusOr<DeformingMesh> faster = Resample(horse, 1.5);
  ASSERT_THAT(faster, IsOk());
  EXPECT_EQ(faster->num_frames(), 18);  // round(11 x 1.5) + 1
  EXPECT_EQ(faster->frame(0), horse.frame(0));
  EXPECT_EQ(faster->frame(17), horse.frame(11));
  const absl::StatusOr<DeformingMesh> middle = CropMiddle(horse, 0.4);
  ASSERT_THAT(middle, IsOk());
  ASSERT_EQ(middle->num_frames(), 5);  // round(0.4 x 12) frames from round(0.3 x 12) = 4 on
  EXPECT_EQ(middle->frame(0), horse.frame(4));
  EXPECT_EQ(middle->positions().size(), 5 * stride);
  EXPECT_FALSE(Resample(horse, 0).ok());
  EXPECT_FALSE(Subsample(horse, 0).ok());
  EXPECT_FALSE(CropMiddle(horse, 1.5).ok());
}

TEST(VariantsTest, NoiseAndRigidMotionAreDeterministicPerSeed) {
  const DeformingMesh& horse = Horse();
  const absl::StatusOr<DeformingMesh> a = Noise(horse, 0.001, 7);
  const absl::StatusOr<DeformingMesh> b = Noise(horse, 0.001, 7);
  const absl::StatusOr<DeformingMesh> c = Noise(horse, 0.001, 8);
  ASSERT_THAT(a, IsOk());
  ASSERT_THAT(b, IsOk());
  ASSERT_THAT(c, IsOk());
  EXPECT_EQ(a->positions(), b->positions());
  EXPECT_NE(a->positions(), c->positions());
  const absl::StatusOr<DeformingMesh> moved = RigidScale(horse, 3);
  ASSERT_THAT(moved, IsOk());
  EXPECT_NEAR(BoundingBoxDiagonal(*moved) / BoundingBoxDiagonal(horse), 3.7, 0.6);
}

}  // namespace
}  // namespace gallop::synthetic
