#include "core/analysis/mesh_coarsening.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "core/analysis/strain.h"
#include "core/analysis/strain_histograms.h"
#include "core/synthetic/quadruped.h"
#include "core/synthetic/variants.h"

namespace gallop {
namespace {

// The tuning part's median relative mean edge, the resolution the default method coarsens to.
constexpr double kCell = 0.0135;

DeformingMesh Body(const char* name, synthetic::Motion motion = synthetic::Motion::kWalk) {
  synthetic::QuadrupedOptions options;
  options.frames = 24;
  return *synthetic::GenerateQuadruped(*synthetic::FindStandardBody(name), motion, options);
}

// `mesh` subdivided until its relative mean edge is below a third of kCell.
DeformingMesh Fine(const DeformingMesh& mesh) {
  DeformingMesh fine = mesh;
  while (RelativeMeanEdge(fine) >= kCell / 3) {
    fine = *synthetic::SubdivideUntil(fine, 4 * fine.num_triangles());
  }
  return fine;
}

// `mesh` twice, the second copy shifted by `shift` along x in every frame: two components.
DeformingMesh Twice(const DeformingMesh& mesh, float shift) {
  const int v = mesh.num_vertices();
  TriangleMatrix triangles(mesh.num_triangles() * 2, 3);
  triangles.topRows(mesh.num_triangles()) = mesh.triangles();
  triangles.bottomRows(mesh.num_triangles()) = mesh.triangles().array() + v;
  std::vector<float> positions;
  for (int p = 0; p < mesh.num_frames(); ++p) {
    const float* frame = mesh.positions().data() + static_cast<size_t>(p) * v * 3;
    positions.insert(positions.end(), frame, frame + static_cast<size_t>(v) * 3);
    for (int i = 0; i < v; ++i) {
      for (int k = 0; k < 3; ++k) positions.push_back(frame[i * 3 + k] + (k == 0 ? shift : 0.0f));
    }
  }
  return *DeformingMesh::Create(std::move(triangles), 2 * v, std::move(positions));
}

TEST(MeshCoarseningTest, LeavesAMeshThatIsNotTwiceAsFineAlone) {
  const DeformingMesh body = Body("pony");
  ASSERT_GT(RelativeMeanEdge(body), kCell / 2);
  EXPECT_FALSE(CoarsenedMesh(body, kCell).has_value());
  EXPECT_FALSE(CoarsenedMesh(body, 0).has_value());
  EXPECT_FALSE(CoarsenedMesh(body, -1).has_value());
}

TEST(MeshCoarseningTest, BringsASubdividedBodyBackToAboutTheCellEdge) {
  for (const char* name : {"pony", "greyhound", "giraffe"}) {
    SCOPED_TRACE(name);
    const DeformingMesh source = Body(name);
    const DeformingMesh fine = Fine(source);
    const std::optional<DeformingMesh> coarse = CoarsenedMesh(fine, kCell);
    ASSERT_TRUE(coarse.has_value());
    EXPECT_EQ(coarse->num_frames(), fine.num_frames());
    EXPECT_LT(coarse->num_vertices(), fine.num_vertices() / 4);
    const double edge = RelativeMeanEdge(*coarse);
    EXPECT_GT(edge, 0.8 * kCell);
    EXPECT_LT(edge, 1.25 * kCell);
  }
}

TEST(MeshCoarseningTest, IsInvariantToRigidMotionAndUniformScale) {
  // Up to rounding: a vertex at a cluster's rim may fall on the other side of it once moved.
  const DeformingMesh fine = Fine(Body("greyhound"));
  const std::optional<DeformingMesh> coarse = CoarsenedMesh(fine, kCell);
  const std::optional<DeformingMesh> moved = CoarsenedMesh(*synthetic::RigidScale(fine, 11), kCell);
  ASSERT_TRUE(coarse.has_value());
  ASSERT_TRUE(moved.has_value());
  EXPECT_NEAR(moved->num_vertices(), coarse->num_vertices(), 0.01 * coarse->num_vertices());
  EXPECT_NEAR(moved->num_triangles(), coarse->num_triangles(), 0.01 * coarse->num_triangles());
}

TEST(MeshCoarseningTest, NeverJoinsVerticesOfTwoComponentsHoweverClose) {
  const DeformingMesh fine = Fine(Body("greyhound"));
  const std::optional<DeformingMesh> one = CoarsenedMesh(fine, kCell);
  // The copy lies 1e-4 of a unit away, far inside a cell: only the edges keep them apart.
  const std::optional<DeformingMesh> two = CoarsenedMesh(Twice(fine, 1e-4f), kCell);
  ASSERT_TRUE(one.has_value());
  ASSERT_TRUE(two.has_value());
  EXPECT_EQ(two->num_vertices(), 2 * one->num_vertices());
  EXPECT_EQ(two->num_triangles(), 2 * one->num_triangles());
}

TEST(MeshCoarseningTest, TakesMostOfTheNoiseOutOfAFineMeshsHistograms) {
  // What the coarsening is for: 0.1 % vertex noise (of the body's size) on a fine mesh turns into
  // strains the surface filter does not remove; on the coarsened mesh the histograms stay close
  // to the noise-free mesh's. (Without the noise floor, which widens the normalisation by an
  // estimate of the noise and so moves both sides by amounts of its own.)
  for (const char* name : {"pony", "greyhound", "giraffe"}) {
    SCOPED_TRACE(name);
    const DeformingMesh clean = Fine(Body(name, synthetic::Motion::kGallop));
    const DeformingMesh noisy = *synthetic::Noise(clean, 0.001, 7);
    StrainHistogramOptions options;
    options.surface_smoothing_iterations = 120;
    options.lag_seconds = 0.3;
    options.sigma = 1.5;
    const double as_is = HistogramAffinity(*ComputeStrainHistograms(noisy, 30, options),
                                           *ComputeStrainHistograms(clean, 30, options));
    options.coarsen_edge = kCell;
    const double coarsened = HistogramAffinity(*ComputeStrainHistograms(noisy, 30, options),
                                               *ComputeStrainHistograms(clean, 30, options));
    EXPECT_GT(coarsened, 0.97);
    EXPECT_GT(coarsened, as_is + 0.05);
  }
}

TEST(MeshCoarseningTest, StrainHistogramsOfACoarseMeshDoNotChange) {
  const DeformingMesh body = Body("giraffe", synthetic::Motion::kGallop);
  StrainHistogramOptions options;
  options.surface_smoothing_iterations = 120;
  const Eigen::MatrixXd as_is = *ComputeStrainHistograms(body, 30, options);
  options.coarsen_edge = kCell;
  EXPECT_EQ(*ComputeStrainHistograms(body, 30, options), as_is);
}

}  // namespace
}  // namespace gallop
