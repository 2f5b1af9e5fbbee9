// Every stage on animations whose coordinates are finite but extreme (denormals, values near
// FLT_MAX, collapsed frames): the analysis must finish with finite strains in [0, 1] and
// histogram rows that are distributions, whatever the numbers, since uploads are untrusted.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/analysis/strain.h"
#include "core/analysis/strain_histograms.h"
#include "core/analysis_pipeline.h"
#include "core/method.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;

// A 4 x 4 grid (18 triangles) over `frames` frames, each coordinate drawn by `mode`.
DeformingMesh ExtremeGrid(int frames, int mode, std::mt19937& rng) {
  constexpr int kSide = 4;
  const TriangleMatrix triangles = gallop::testing::GridTriangles(kSide);
  constexpr float kTiny[] = {3.6e-43f, 1.4e-45f, -1e-40f, 1.17e-38f};
  constexpr float kHuge = 3e38f;
  std::uniform_real_distribution<float> unit(-1, 1);
  std::uniform_int_distribution<int> pick(0, 3);
  const int vertices = kSide * kSide;
  std::vector<float> positions;
  for (int p = 0; p < frames; ++p) {
    for (int v = 0; v < vertices; ++v) {
      float xyz[3] = {static_cast<float>(v % kSide), static_cast<float>(v / kSide), 0};
      for (float& x : xyz) {
        switch (mode) {
          case 0:  // ordinary but for one denormal per frame
            x += 0.1f * unit(rng);
            break;
          case 1:  // everything denormal or zero
            x = pick(rng) == 0 ? 0.0f : kTiny[pick(rng)];
            break;
          case 2:  // near the largest float
            x = kHuge * unit(rng);
            break;
          case 3:  // frames alternate between collapsed and ordinary
            x = p % 2 == 0 ? kTiny[pick(rng)] * (pick(rng) - 1) : x + 0.1f * unit(rng);
            break;
          default:  // a mixture of every scale
            x = pick(rng) == 0 ? kHuge * unit(rng) : kTiny[pick(rng)] * unit(rng);
        }
      }
      positions.insert(positions.end(), std::begin(xyz), std::end(xyz));
    }
    if (mode == 0) positions[(p * vertices + 5) * 3 + p % 3] = kTiny[p % 4];
  }
  return *DeformingMesh::Create(triangles, vertices, std::move(positions), "extreme");
}

TEST(ExtremeCoordinatesTest, EveryStageGivesFiniteStrainsAndDistributions) {
  std::mt19937 rng(20261218);
  const MethodOptions method = DefaultMethod();
  for (int round = 0; round < 60; ++round) {
    const int mode = round % 5;
    const DeformingMesh mesh = ExtremeGrid(6 + round % 4, mode, rng);
    SCOPED_TRACE(::testing::Message() << "round " << round << ", mode " << mode);
    for (const StrainOptions& strain : {method.analysis.strain, [&] {
                                          StrainOptions previous = method.analysis.strain;
                                          previous.reference = ReferencePose::kPrevious;
                                          return previous;
                                        }()}) {
      const StrainField field = ComputeStrain(mesh, strain);
      ASSERT_TRUE(std::isfinite(field.sigma));
      for (Eigen::Index k = 0; k < field.normalized.size(); ++k) {
        const float s = field.normalized.data()[k];
        ASSERT_TRUE(s >= 0 && s <= 1) << "voxel " << k << " = " << s;
        ASSERT_TRUE(std::isfinite(field.raw.data()[k])) << "voxel " << k;
      }
    }
    const absl::StatusOr<Eigen::MatrixXd> h =
        ComputeStrainHistograms(mesh, 30, method.analysis.histograms);
    ASSERT_THAT(h, IsOk());
    for (Eigen::Index r = 0; r < h->rows(); ++r) {
      ASSERT_NEAR(h->row(r).sum(), 1, 1e-9) << "row " << r;
      ASSERT_GE(h->row(r).minCoeff(), 0) << "row " << r;
    }
    const Analysis analysis = AnalyzeMesh(mesh, method.analysis);
    EXPECT_FALSE(analysis.graph.key_frames.empty());
  }
}

}  // namespace
}  // namespace gallop
