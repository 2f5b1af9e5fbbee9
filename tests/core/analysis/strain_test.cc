#include "core/analysis/strain.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "core/synthetic/tube.h"
#include "core/synthetic/variants.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;

using Frames = std::vector<std::vector<Eigen::Vector3d>>;

DeformingMesh MakeMesh(const TriangleMatrix& triangles, const Frames& frames) {
  std::vector<float> positions;
  for (const auto& frame : frames) {
    for (const Eigen::Vector3d& v : frame) {
      for (int c = 0; c < 3; ++c) positions.push_back(static_cast<float>(v[c]));
    }
  }
  absl::StatusOr<DeformingMesh> mesh = DeformingMesh::Create(
      triangles, static_cast<int>(frames.front().size()), std::move(positions), "strain test");
  EXPECT_THAT(mesh, IsOk());
  return *std::move(mesh);
}

TriangleMatrix OneTriangle() {
  TriangleMatrix t(1, 3);
  t << 0, 1, 2;
  return t;
}

// A triangle with a random orientation in space, and an orthonormal basis (u, v) of its plane.
struct PlanarTriangle {
  std::vector<Eigen::Vector3d> vertices;
  Eigen::Vector3d origin, u, v;
};

PlanarTriangle RandomPlanarTriangle(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1, 1);
  PlanarTriangle t;
  const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
  t.u = q * Eigen::Vector3d::UnitX();
  t.v = q * Eigen::Vector3d::UnitY();
  t.origin = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  t.vertices = {t.origin, t.origin + 1.3 * t.u + 0.2 * t.v, t.origin - 0.4 * t.u + 0.9 * t.v};
  return t;
}

// Applies the in-plane map diag(a, b) in the (u, v) frame rotated by `angle` within the plane,
// then a rigid motion, to every vertex of `t`.
std::vector<Eigen::Vector3d> Stretch(const PlanarTriangle& t, double a, double b, double angle,
                                     const Eigen::Isometry3d& rigid) {
  const Eigen::Vector3d p = std::cos(angle) * t.u + std::sin(angle) * t.v;
  const Eigen::Vector3d q = -std::sin(angle) * t.u + std::cos(angle) * t.v;
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& x : t.vertices) {
    const Eigen::Vector3d d = x - t.origin;
    out.push_back(rigid * (t.origin + a * d.dot(p) * p + b * d.dot(q) * q));
  }
  return out;
}

Eigen::Isometry3d RandomRigid(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-5, 5);
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translate(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
  m.rotate(Eigen::Quaterniond::UnitRandom());
  return m;
}

// `count` frames of `mesh`'s frame 0, each under its own random rigid motion.
Frames RigidlyMoved(const DeformingMesh& mesh, int count, std::mt19937& rng) {
  Frames frames;
  const auto rest = mesh.frame(0);
  for (int f = 0; f < count; ++f) {
    const Eigen::Isometry3d m = RandomRigid(rng);
    std::vector<Eigen::Vector3d> frame;
    for (int v = 0; v < mesh.num_vertices(); ++v) {
      frame.push_back(m * rest.row(v).transpose().cast<double>());
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

StrainOptions Previous() {
  StrainOptions o;
  o.reference = ReferencePose::kPrevious;
  return o;
}

// ComputeStrain under `threads` OpenMP threads; the count is restored afterwards.
StrainField ComputeStrainWithThreads(const DeformingMesh& mesh, const StrainOptions& options,
                                     int threads) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  StrainField field = ComputeStrain(mesh, options);
  omp_set_num_threads(before);
  return field;
}

TEST(StrainTest, RigidMotionGivesZeroStrainAgainstRestAndPreviousPose) {
  std::srand(7);  // Eigen's UnitRandom draws from std::rand
  std::mt19937 rng(7);
  const DeformingMesh tube = synthetic::Figure520Tube();
  const Frames frames = RigidlyMoved(tube, 6, rng);
  const DeformingMesh mesh = MakeMesh(tube.triangles(), frames);
  for (const StrainOptions& options : {StrainOptions{}, Previous()}) {
    const StrainField field = ComputeStrain(mesh, options);
    // Float coordinates of magnitude ~10 carry ~1e-6 rounding against edges of ~0.2, i.e. a
    // relative edge error of ~5e-6; the tube's real deformations read 1e-2 and more.
    EXPECT_LT(field.raw.maxCoeff(), 1e-4);
    EXPECT_GE(field.raw.minCoeff(), 0.0f);
    EXPECT_EQ(field.degenerate_voxels, 0);
  }
}

TEST(StrainTest, StretchAlongOneInPlaneAxisGivesKSquaredMinusOne) {
  std::srand(11);
  std::mt19937 rng(11);
  for (double k : {1.1, 1.5, 2.0, 3.0}) {
    const PlanarTriangle t = RandomPlanarTriangle(rng);
    const DeformingMesh mesh =
        MakeMesh(OneTriangle(), {t.vertices, Stretch(t, k, 1, 0.7, RandomRigid(rng))});
    const StrainField field = ComputeStrain(mesh, {.normalization = StrainNormalization::kNone});
    EXPECT_NEAR(field.raw(1, 0), k * k + 1 - 2, 1e-5 * k * k) << "k = " << k;
    EXPECT_EQ(field.raw(0, 0), 0.0f);
  }
}

TEST(StrainTest, GeneralInPlaneStretchGivesASquaredPlusOneOverBSquaredMinusTwo) {
  std::srand(13);
  std::mt19937 rng(13);
  // (a, b) with a >= b: lambda_max = a^2, lambda_min = b^2 whatever the in-plane angle.
  const std::vector<std::pair<double, double>> stretches = {{1.5, 0.8}, {2.0, 1.2}, {0.9, 0.5},
                                                            {1.0, 0.7}, {1.3, 1.3}, {0.6, 0.6}};
  for (const auto& [a, b] : stretches) {
    for (double angle : {0.0, 0.4, 1.9}) {
      const PlanarTriangle t = RandomPlanarTriangle(rng);
      const DeformingMesh mesh =
          MakeMesh(OneTriangle(), {t.vertices, Stretch(t, a, b, angle, RandomRigid(rng))});
      const double expected = a * a + 1 / (b * b) - 2;
      const StrainField field = ComputeStrain(mesh);
      EXPECT_NEAR(field.raw(1, 0), expected, 1e-5 * (1 + expected))
          << "a = " << a << " b = " << b << " angle = " << angle;
      // Swapping the axes is the same stretch: the order of (a, b) must not matter.
      const DeformingMesh swapped =
          MakeMesh(OneTriangle(), {t.vertices, Stretch(t, b, a, angle, RandomRigid(rng))});
      EXPECT_NEAR(ComputeStrain(swapped).raw(1, 0), expected, 1e-5 * (1 + expected));
    }
  }
}

TEST(StrainTest, RigidMotionAndUniformScaleOfTheWholeAnimationChangeNoStrain) {
  std::srand(17);
  std::mt19937 rng(17);
  const DeformingMesh tube = synthetic::Figure522Tube();
  const StrainField base_rest = ComputeStrain(tube);
  const StrainField base_prev = ComputeStrain(tube, Previous());
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Isometry3d m = RandomRigid(rng);
    const double scale = std::uniform_real_distribution<double>(0.1, 10)(rng);
    Frames frames;
    for (int f = 0; f < tube.num_frames(); ++f) {
      std::vector<Eigen::Vector3d> frame;
      for (int v = 0; v < tube.num_vertices(); ++v) {
        frame.push_back(m * (scale * tube.frame(f).row(v).transpose().cast<double>()));
      }
      frames.push_back(std::move(frame));
    }
    const DeformingMesh moved = MakeMesh(tube.triangles(), frames);
    for (const auto& [options, base] :
         {std::pair(StrainOptions{}, &base_rest), std::pair(Previous(), &base_prev)}) {
      const StrainField field = ComputeStrain(moved, options);
      const Eigen::ArrayXXf diff = (field.raw - base->raw).array().abs();
      const Eigen::ArrayXXf bound = 1e-4f * (1 + base->raw.array());
      EXPECT_TRUE((diff <= bound).all()) << "max difference " << diff.maxCoeff();
      EXPECT_NEAR(field.sigma, base->sigma, 1e-4 * base->sigma);
      EXPECT_LT((field.normalized - base->normalized).cwiseAbs().maxCoeff(), 1e-3);
    }
  }
}

TEST(StrainTest, PreviousPoseStrainIsZeroWhileTheMeshHoldsStill) {
  // Figure 5-20 tube: still over frames 0-10, bent and held over 25-35.
  const DeformingMesh tube = synthetic::Figure520Tube();
  const StrainField prev = ComputeStrain(tube, Previous());
  for (int p = 0; p <= 10; ++p) EXPECT_EQ(prev.raw.row(p).maxCoeff(), 0.0f) << "frame " << p;
  for (int p = 26; p <= 35; ++p) EXPECT_EQ(prev.raw.row(p).maxCoeff(), 0.0f) << "frame " << p;
  EXPECT_GT(prev.raw.row(18).maxCoeff(), 0.05f);  // bending
  // Against the rest pose the held bend stays deformed (thesis Figure 3-11).
  const StrainField rest = ComputeStrain(tube);
  EXPECT_GT(rest.raw.row(30).maxCoeff(), 0.5f);
  EXPECT_EQ(rest.raw.row(0).maxCoeff(), 0.0f);
}

TEST(StrainTest, RestFrameOptionMeasuresAgainstThatFrame) {
  const DeformingMesh tube = synthetic::Figure520Tube();
  StrainOptions options;
  options.rest_frame = 30;
  const StrainField field = ComputeStrain(tube, options);
  EXPECT_EQ(field.raw.row(30).maxCoeff(), 0.0f);
  EXPECT_EQ(field.raw.row(27).maxCoeff(), 0.0f);  // same held pose
  EXPECT_GT(field.raw.row(0).maxCoeff(), 0.5f);
}

TEST(StrainTest, DegenerateTrianglesGiveZeroAndAreCounted) {
  TriangleMatrix triangles(3, 3);
  triangles << 0, 1, 2, 3, 4, 5, 6, 7, 8;
  const std::vector<Eigen::Vector3d> good = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  auto at = [](std::vector<Eigen::Vector3d> tri, double dx) {
    for (auto& v : tri) v.x() += dx;
    return tri;
  };
  auto frame = [&](bool collapse_first) {
    std::vector<Eigen::Vector3d> f;
    for (const auto& v : collapse_first ? at(line, 0) : at(good, 0)) f.push_back(v);
    for (const auto& v : at(line, 5)) f.push_back(v);  // degenerate in every pose
    for (const auto& v : at(good, 10)) f.push_back(v);
    return f;
  };
  // Triangle 0 collapses to a segment at frame 1 and recovers at frame 2.
  const DeformingMesh mesh = MakeMesh(triangles, {frame(false), frame(true), frame(false)});
  const StrainField rest = ComputeStrain(mesh);
  EXPECT_TRUE(rest.raw.allFinite());
  EXPECT_TRUE(rest.normalized.allFinite());
  EXPECT_EQ(rest.raw(1, 0), 0.0f);
  EXPECT_EQ(rest.raw.col(1).maxCoeff(), 0.0f);
  EXPECT_EQ(rest.degenerate_voxels, 1 + 3);  // (1, 0) and triangle 1 at every frame
  EXPECT_EQ(rest.degenerate_triangles, 2);
  // Against the previous pose, frame 2 compares with the collapsed frame 1 too; frame 0 has no
  // reference and is not counted.
  const StrainField prev = ComputeStrain(mesh, Previous());
  EXPECT_TRUE(prev.raw.allFinite());
  EXPECT_EQ(prev.degenerate_voxels, 2 + 2);
  EXPECT_EQ(prev.degenerate_triangles, 2);
}

TEST(StrainTest, GaussianNormalizationIsMonotoneInUnitRangeAndHalfAtItsWidth) {
  const DeformingMesh tube = synthetic::Figure520Tube();
  StrainField field = ComputeStrain(tube, Previous());
  const double mean = field.raw.cast<double>().mean();
  EXPECT_NEAR(field.sigma, 2 * mean, 1e-9 * mean);
  EXPECT_GE(field.normalized.minCoeff(), 0.0f);
  EXPECT_LT(field.normalized.maxCoeff(), 1.0f + 1e-7f);
  for (Eigen::Index k = 0; k < field.raw.size(); ++k) {
    const double s = field.raw.data()[k];
    const double expected = 1 - std::exp(-s * s / (2 * field.sigma * field.sigma));
    ASSERT_NEAR(field.normalized.data()[k], expected, 2e-7 + 1e-6 * expected);
    if (s == 0) {
      ASSERT_EQ(field.normalized.data()[k], 0.0f);
    }
  }
  // s = sigma sqrt(2 ln 2) is the 'deformed' threshold tau_s = 0.5.
  StrainField probe;
  probe.raw.resize(1, 3);
  probe.raw << 0, 1, 2;  // sigma = 2
  NormalizeStrain(StrainNormalization::kGaussian, &probe);
  EXPECT_DOUBLE_EQ(probe.sigma, 2.0);
  EXPECT_EQ(probe.normalized(0, 0), 0.0f);
  EXPECT_LT(probe.normalized(0, 1), probe.normalized(0, 2));
  probe.raw(0, 1) = static_cast<float>(2 * std::sqrt(2 * std::log(2.0)));
  probe.raw(0, 2) = 3 - probe.raw(0, 1);  // keeps sigma = 2
  NormalizeStrain(StrainNormalization::kGaussian, &probe);
  EXPECT_NEAR(probe.normalized(0, 1), 0.5f, 1e-6);
}

TEST(StrainTest, ThesisPrintedNormalizationMapsRigidToOne) {
  StrainField probe;
  probe.raw.resize(1, 4);
  probe.raw << 0, 0.5f, 1, 2.5f;  // sigma = 2
  NormalizeStrain(StrainNormalization::kThesisPrinted, &probe);
  EXPECT_EQ(probe.options.normalization, StrainNormalization::kThesisPrinted);
  EXPECT_EQ(probe.normalized(0, 0), 1.0f);
  EXPECT_NEAR(probe.normalized(0, 3), std::exp(-2.5 / 8), 1e-7);
  EXPECT_GT(probe.normalized(0, 1), probe.normalized(0, 2));
  NormalizeStrain(StrainNormalization::kNone, &probe);
  EXPECT_EQ(probe.normalized, probe.raw);
}

TEST(StrainTest, AllZeroStrainNormalizesToZeroForEveryForm) {
  const DeformingMesh tube = synthetic::Figure520Tube();
  StrainOptions options = Previous();
  for (StrainNormalization form :
       {StrainNormalization::kGaussian, StrainNormalization::kThesisPrinted,
        StrainNormalization::kNone}) {
    StrainField field;
    field.raw = Eigen::MatrixXf::Zero(5, 7);
    NormalizeStrain(form, &field);
    EXPECT_EQ(field.sigma, 0);
    EXPECT_TRUE(field.normalized.isZero());
  }
  // A still animation: frames 0..10 of the tube are identical.
  options.normalization = StrainNormalization::kThesisPrinted;
  Frames still(2);
  for (int v = 0; v < tube.num_vertices(); ++v) {
    still[0].push_back(tube.frame(0).row(v).transpose().cast<double>());
  }
  still[1] = still[0];
  const StrainField field = ComputeStrain(MakeMesh(tube.triangles(), still), options);
  EXPECT_EQ(field.sigma, 0);
  EXPECT_TRUE(field.normalized.isZero());
}

// Frame k of a unit right triangle stretched by stretches[k] along its first edge, in a random
// placement per frame.
DeformingMesh StretchedFrames(const std::vector<double>& stretches, std::mt19937& rng) {
  const PlanarTriangle t = RandomPlanarTriangle(rng);
  Frames frames;
  for (double k : stretches) frames.push_back(Stretch(t, k, 1, 0, RandomRigid(rng)));
  return MakeMesh(OneTriangle(), frames);
}

TEST(StrainTest, MeanMetricRestPoseComparesEveryFrameWithTheAverageMetric) {
  std::srand(19);
  std::mt19937 rng(19);
  // Squared stretches 1 and 4 along the stretched axis average to 2.5: the frames are at
  // squared stretch 1 / 2.5 and 4 / 2.5 of the mean, i.e. s = 1 + 2.5 - 2 and 1.6 + 1 - 2.
  const DeformingMesh mesh = StretchedFrames({1, 2}, rng);
  StrainOptions options;
  options.rest_pose = RestPose::kMeanMetric;
  options.normalization = StrainNormalization::kNone;
  const StrainField field = ComputeStrain(mesh, options);
  EXPECT_NEAR(field.raw(0, 0), 1.5, 1e-5);
  EXPECT_NEAR(field.raw(1, 0), 0.6, 1e-5);
  EXPECT_EQ(field.rest_frame, -1);
  // rest_frame is ignored, and the field of a clip does not depend on where it starts.
  options.rest_frame = 1;
  EXPECT_EQ(ComputeStrain(mesh, options).raw, field.raw);
}

TEST(StrainTest, ClosestToMeanRestPoseTakesTheFrameNearestTheAverageMetric) {
  std::srand(23);
  std::mt19937 rng(23);
  // Mean squared stretch (1 + 4 + 4) / 3 = 3: frames 1 and 2 (4 / 3, s = 1/3) are nearer the
  // mean than frame 0 (1 / 3, s = 2); the first of the tie is the rest pose.
  const DeformingMesh mesh = StretchedFrames({1, 2, 2}, rng);
  StrainOptions options;
  options.rest_pose = RestPose::kClosestToMean;
  options.normalization = StrainNormalization::kNone;
  const StrainField field = ComputeStrain(mesh, options);
  EXPECT_EQ(field.rest_frame, 1);
  EXPECT_NEAR(field.raw(0, 0), 1 + 4 - 2, 1e-5);  // squared stretch 1/4 against frame 1
  EXPECT_LT(field.raw(1, 0), 1e-6);
  EXPECT_LT(field.raw(2, 0), 1e-6);
  // Under kFrame the same clip is measured against frame 0, and says so.
  options.rest_pose = RestPose::kFrame;
  const StrainField frame0 = ComputeStrain(mesh, options);
  EXPECT_EQ(frame0.rest_frame, 0);
  EXPECT_NEAR(frame0.raw(1, 0), 4 + 1 - 2, 1e-5);
}

TEST(StrainTest, MeanAndClosestRestPosesKeepRigidMotionAndScaleInvarianceAndThreadIndependence) {
  std::srand(29);
  std::mt19937 rng(29);
  const DeformingMesh tube = synthetic::Figure522Tube();
  for (RestPose pose : {RestPose::kMeanMetric, RestPose::kClosestToMean}) {
    StrainOptions options;
    options.rest_pose = pose;
    const StrainField base = ComputeStrain(tube, options);
    EXPECT_GT(base.raw.maxCoeff(), 0.05f);
    const Eigen::Isometry3d m = RandomRigid(rng);
    Frames frames;
    for (int f = 0; f < tube.num_frames(); ++f) {
      std::vector<Eigen::Vector3d> frame;
      for (int v = 0; v < tube.num_vertices(); ++v) {
        frame.push_back(m * (3.7 * tube.frame(f).row(v).transpose().cast<double>()));
      }
      frames.push_back(std::move(frame));
    }
    const StrainField moved = ComputeStrain(MakeMesh(tube.triangles(), frames), options);
    const Eigen::ArrayXXf diff = (moved.raw - base.raw).array().abs();
    EXPECT_TRUE((diff <= 1e-4f * (1 + base.raw.array())).all()) << diff.maxCoeff();
    EXPECT_EQ(moved.rest_frame, base.rest_frame);

    const StrainField one = ComputeStrainWithThreads(tube, options, 1);
    const StrainField three = ComputeStrainWithThreads(tube, options, 3);
    EXPECT_EQ(one.raw, three.raw);
    EXPECT_EQ(one.raw, base.raw);
  }
}

TEST(StrainTest, ResultDoesNotDependOnTheThreadCount) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  const StrainField a = ComputeStrainWithThreads(tube, Previous(), 1);
  const StrainField b = ComputeStrainWithThreads(tube, Previous(), 3);
  EXPECT_EQ(a.raw, b.raw);
  EXPECT_EQ(a.normalized, b.normalized);
  EXPECT_EQ(a.sigma, b.sigma);
}

TEST(StrainTest, LaggedPreviousPoseComparesEachFrameWithTheFrameThatManyBefore) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  StrainOptions lagged = Previous();
  lagged.previous_lag = 3;
  const StrainField field = ComputeStrain(tube, lagged);
  ASSERT_GT(tube.num_frames(), 6);
  for (int p = 0; p < tube.num_frames(); ++p) {
    // Before the lag is reached the reference is frame 0, which reads 0 against itself.
    StrainOptions rest;
    rest.rest_frame = std::max(0, p - 3);
    const StrainField oracle = ComputeStrain(tube, rest);
    EXPECT_EQ(field.raw.row(p), oracle.raw.row(p)) << "frame " << p;
  }
  EXPECT_GT(field.raw.maxCoeff(), 0.0f);
}

TEST(StrainTest, LaggedStrainsOfACutClipEqualTheLongClipsAfterTheLag) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  const int first = 4;
  const size_t stride = static_cast<size_t>(tube.num_vertices()) * 3;
  std::vector<float> cut(tube.positions().begin() + first * stride, tube.positions().end());
  absl::StatusOr<DeformingMesh> clip =
      DeformingMesh::Create(tube.triangles(), tube.num_vertices(), std::move(cut), "cut");
  ASSERT_THAT(clip, IsOk());
  StrainOptions lagged = Previous();
  lagged.previous_lag = 2;
  const StrainField whole = ComputeStrain(tube, lagged);
  const StrainField part = ComputeStrain(*clip, lagged);
  for (int p = 2; p < clip->num_frames(); ++p) {
    EXPECT_EQ(part.raw.row(p), whole.raw.row(p + first)) << "clip frame " << p;
  }
}

TEST(StrainTest, FractionalLagInterpolatesMetricsAndKeepsRigidMotionRigid) {
  std::srand(5);
  std::mt19937 rng(5);
  const DeformingMesh tube = synthetic::Figure520Tube();
  const Frames frames = RigidlyMoved(tube, 6, rng);
  StrainOptions lagged = Previous();
  lagged.previous_lag = 1.5;
  EXPECT_LT(ComputeStrain(MakeMesh(tube.triangles(), frames), lagged).raw.maxCoeff(), 1e-4);

  // One triangle stretched along x by 1, 2, 3, 4 (metric a = k^2): at lag 1.5 frame 3 sees the
  // metric halfway between frames 1 and 2, a = (4 + 9) / 2 against a = 16, i.e. C has the
  // eigenvalues 16 / 6.5 (along x) and 1, and s = lambda_max + 1 / lambda_min - 2.
  Frames stretch;
  for (double k : {1.0, 2.0, 3.0, 4.0}) {
    stretch.push_back({{0, 0, 0}, {k, 0, 0}, {0, 1, 0}});
  }
  const StrainField field = ComputeStrain(MakeMesh(OneTriangle(), stretch), lagged);
  const double lambda = 16 / 6.5;
  EXPECT_NEAR(field.raw(3, 0), lambda + 1 - 2, 1e-5);
  EXPECT_EQ(field.raw(0, 0), 0.0f);
}

// Taubin smoothing, frame by frame and vertex by vertex as Taubin (1995) states it: the oracle
// for the blocked filter inside ComputeStrain.
std::vector<float> TaubinReference(const DeformingMesh& mesh, int iterations) {
  const int v = mesh.num_vertices();
  std::vector<std::vector<int>> adjacent(v);
  const TriangleMatrix& t = mesh.triangles();
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      adjacent[t(i, k)].push_back(t(i, (k + 1) % 3));
      adjacent[t(i, (k + 1) % 3)].push_back(t(i, k));
    }
  }
  for (auto& a : adjacent) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  std::vector<float> out = mesh.positions();
  for (int p = 0; p < mesh.num_frames(); ++p) {
    std::vector<Eigen::Vector3d> x(v);
    for (int i = 0; i < v; ++i) {
      for (int k = 0; k < 3; ++k) x[i][k] = out[(static_cast<size_t>(p) * v + i) * 3 + k];
    }
    for (int it = 0; it < 2 * iterations; ++it) {
      const double step = it % 2 == 0 ? 0.5 : -0.53;
      std::vector<Eigen::Vector3d> y = x;
      for (int i = 0; i < v; ++i) {
        if (adjacent[i].empty()) continue;
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (int j : adjacent[i]) mean += x[j];
        y[i] = x[i] + step * (mean / static_cast<double>(adjacent[i].size()) - x[i]);
      }
      x = std::move(y);
    }
    for (int i = 0; i < v; ++i) {
      for (int k = 0; k < 3; ++k) {
        out[(static_cast<size_t>(p) * v + i) * 3 + k] = static_cast<float>(x[i][k]);
      }
    }
  }
  return out;
}

// A tube whose joint bends to `bend` degrees, with seeded Gaussian vertex noise of `noise`
// (tube radius 1).
DeformingMesh NoisyTube(double noise, int frames, double bend = 50) {
  synthetic::TubeOptions options;
  options.num_frames = frames;
  synthetic::TubeJoint joint;
  joint.schedule = {{0, 0}, {frames - 1, bend}};
  options.joints = {joint};
  absl::StatusOr<DeformingMesh> tube = synthetic::MakeTube(options);
  EXPECT_THAT(tube, IsOk());
  std::vector<float> positions = tube->positions();
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0, noise);
  for (float& x : positions) x = static_cast<float>(x + normal(rng));
  absl::StatusOr<DeformingMesh> noisy = DeformingMesh::Create(
      tube->triangles(), tube->num_vertices(), std::move(positions), "noisy tube");
  EXPECT_THAT(noisy, IsOk());
  return *std::move(noisy);
}

TEST(StrainTest, SurfaceSmoothingIsTaubinsFilterOnEveryFrame) {
  // 7 iterations run as the Taubin loop, 120 as a degree-~35 Chebyshev expansion of the same
  // filter; the loop in doubles is the reference. 19 frames: more than two blocks of the
  // blocked filter, the last one partial.
  const DeformingMesh mesh = NoisyTube(0.02, 19);
  for (int iterations : {7, 120}) {
    StrainOptions smoothed;
    smoothed.surface_smoothing_iterations = iterations;
    absl::StatusOr<DeformingMesh> reference = DeformingMesh::Create(
        mesh.triangles(), mesh.num_vertices(), TaubinReference(mesh, iterations), "reference");
    ASSERT_THAT(reference, IsOk());
    const StrainField got = ComputeStrain(mesh, smoothed);
    const StrainField want = ComputeStrain(*reference, StrainOptions{});
    ASSERT_EQ(got.raw.rows(), want.raw.rows());
    // The filter runs in floats, the reference in doubles: strains of this noisy tube's small
    // triangles agree to 3-5 parts in 10^5 of the largest one, far below what one step of
    // Draco's position quantisation changes.
    const double largest = want.raw.maxCoeff();
    EXPECT_LT((got.raw - want.raw).cwiseAbs().maxCoeff(), 2e-4 * largest) << iterations;
    EXPECT_NEAR(got.sigma, want.sigma, 1e-5 * want.sigma) << iterations;
  }
}

TEST(StrainTest, SurfaceSmoothingRemovesVertexNoiseAndKeepsInvariance) {
  const DeformingMesh noisy = NoisyTube(0.02, 12);
  StrainOptions smoothed;
  smoothed.surface_smoothing_iterations = 30;
  const double raw_mean = ComputeStrain(noisy, StrainOptions{}).raw.mean();
  const double smoothed_mean = ComputeStrain(noisy, smoothed).raw.mean();
  // The bend alone, without noise.
  const double clean_mean = ComputeStrain(NoisyTube(0, 12), smoothed).raw.mean();
  EXPECT_LT(std::abs(smoothed_mean - clean_mean), 0.25 * std::abs(raw_mean - clean_mean));

  // Rigid motion and one uniform scale of the whole animation change nothing.
  std::mt19937 rng(3);
  const Eigen::Isometry3d rigid = RandomRigid(rng);
  std::vector<float> moved = noisy.positions();
  for (size_t i = 0; i < moved.size(); i += 3) {
    const Eigen::Vector3d x(moved[i], moved[i + 1], moved[i + 2]);
    const Eigen::Vector3d y = rigid * (2.5 * x);
    for (int k = 0; k < 3; ++k) moved[i + k] = static_cast<float>(y[k]);
  }
  absl::StatusOr<DeformingMesh> moved_mesh =
      DeformingMesh::Create(noisy.triangles(), noisy.num_vertices(), std::move(moved), "moved");
  ASSERT_THAT(moved_mesh, IsOk());
  const StrainField a = ComputeStrain(noisy, smoothed);
  const StrainField b = ComputeStrain(*moved_mesh, smoothed);
  EXPECT_LT((a.normalized - b.normalized).cwiseAbs().maxCoeff(), 1e-3);
}

// Share of the voxels of frames 1.. whose normalised strain reaches tau_s = 0.5.
double ShareAboveHalf(const StrainField& f) {
  const auto moving = f.normalized.bottomRows(f.normalized.rows() - 1);
  return (moving.array() >= 0.5f).cast<double>().mean();
}

TEST(StrainTest, NoiseSigmaFactorKeepsAStillMeshUnderNoiseRigidAndLeavesCleanMotionAlone) {
  StrainOptions plain;
  plain.surface_smoothing_iterations = 30;
  StrainOptions floored = plain;
  floored.noise_sigma_factor = 2.25;

  // Clean motion: no noise is estimated, nothing changes.
  const DeformingMesh clean = NoisyTube(0, 12);
  const StrainField clean_plain = ComputeStrain(clean, plain);
  const StrainField clean_floored = ComputeStrain(clean, floored);
  EXPECT_EQ(clean_floored.sigma_floor, 0);
  EXPECT_EQ(clean_floored.sigma, clean_plain.sigma);
  EXPECT_EQ(clean_floored.normalized, clean_plain.normalized);

  // A still tube under noise: relative to its own strains, the noise's tail reads 'deformed'
  // (3 % of the voxels); with the floor, sigma is set by the noise and almost none does.
  const DeformingMesh still = NoisyTube(0.02, 12, 0);
  const StrainField still_plain = ComputeStrain(still, plain);
  const StrainField still_floored = ComputeStrain(still, floored);
  EXPECT_GT(still_floored.sigma_floor, still_plain.sigma);
  EXPECT_EQ(still_floored.sigma, still_floored.sigma_floor);
  EXPECT_EQ(still_floored.raw, still_plain.raw);
  EXPECT_GT(ShareAboveHalf(still_plain), 0.02);
  EXPECT_LT(ShareAboveHalf(still_floored), 0.002);

  // The estimate's threads each roll through their own run of frames: same floor under 1 and
  // 3 threads.
  const StrainField one = ComputeStrainWithThreads(still, floored, 1);
  const StrainField three = ComputeStrainWithThreads(still, floored, 3);
  EXPECT_EQ(one.sigma_floor, three.sigma_floor);
  EXPECT_EQ(one.normalized, three.normalized);

  // The same tube bending under the same noise keeps its joint: its sigma is the motion's.
  const DeformingMesh bending = NoisyTube(0.02, 12, 90);
  const StrainField bending_floored = ComputeStrain(bending, floored);
  EXPECT_GT(bending_floored.sigma, bending_floored.sigma_floor);
  EXPECT_GT(ShareAboveHalf(bending_floored), 0.02);
}

TEST(StrainTest, AFixedSigmaReplacesTheClipsOwnMeanButNotTheNoiseFloor) {
  StrainOptions own;
  own.surface_smoothing_iterations = 30;
  own.noise_sigma_factor = 2.25;
  StrainOptions fixed = own;
  fixed.fixed_sigma = 0.6;
  // Clean motion: sigma is the given width and s_hat its Gaussian form of the same raw strains.
  const DeformingMesh clean = NoisyTube(0, 12);
  const StrainField clean_own = ComputeStrain(clean, own);
  const StrainField clean_fixed = ComputeStrain(clean, fixed);
  EXPECT_NE(clean_own.sigma, 0.6);
  EXPECT_EQ(clean_fixed.sigma, 0.6);
  EXPECT_EQ(clean_fixed.raw, clean_own.raw);
  const int p = clean.num_frames() - 1;
  Eigen::Index i = 0;
  const double s = clean_fixed.raw.row(p).maxCoeff(&i);
  ASSERT_GT(s, 0);
  EXPECT_NEAR(clean_fixed.normalized(p, i), 1 - std::exp(-s * s / (2 * 0.6 * 0.6)), 1e-6);
  // A still mesh under noise: the noise floor still wins over a smaller width.
  fixed.fixed_sigma = 1e-6;
  const StrainField still = ComputeStrain(NoisyTube(0.02, 12, 0), fixed);
  EXPECT_GT(still.sigma_floor, 1e-6);
  EXPECT_EQ(still.sigma, still.sigma_floor);
  // A mesh that does not deform stays at sigma 0, all rigid.
  const StrainField rigid = ComputeStrain(NoisyTube(0, 12, 0), fixed);
  EXPECT_EQ(rigid.sigma, 0);
  EXPECT_EQ(rigid.normalized.maxCoeff(), 0);
}

TEST(StrainTest, FinerMeshesGetMoreSmoothingIterationsToReachAsFarOverTheSurface) {
  const DeformingMesh tube = synthetic::Figure520Tube();
  const absl::StatusOr<DeformingMesh> fine =
      synthetic::SubdivideUntil(tube, 4 * tube.num_triangles());
  ASSERT_THAT(fine, IsOk());
  const double edge = RelativeMeanEdge(tube);
  ASSERT_GT(edge, 0);
  // Midpoint subdivision halves every edge.
  EXPECT_NEAR(RelativeMeanEdge(*fine), edge / 2, 1e-6);
  StrainOptions options;
  options.surface_smoothing_iterations = 100;
  EXPECT_EQ(SurfaceSmoothingIterations(*fine, options), 100);  // off by default
  options.surface_smoothing_edge = edge;
  EXPECT_EQ(SurfaceSmoothingIterations(tube, options), 100);
  EXPECT_NEAR(SurfaceSmoothingIterations(*fine, options), 400, 1);
  options.surface_smoothing_edge = edge / 4;  // both are coarser: they keep the iterations
  EXPECT_EQ(SurfaceSmoothingIterations(*fine, options), 100);
  options.surface_smoothing_edge = 1;  // capped
  EXPECT_EQ(SurfaceSmoothingIterations(*fine, options), kMaxSurfaceSmoothingIterations);
  options.surface_smoothing_iterations = 0;  // no filter stays no filter
  EXPECT_EQ(SurfaceSmoothingIterations(*fine, options), 0);
}

}  // namespace
}  // namespace gallop
