// Motion-keeping transformations of a deforming mesh. See variants.h.
#include "core/synthetic/variants.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"

namespace gallop::synthetic {
namespace {

absl::StatusOr<DeformingMesh> WithPositions(const DeformingMesh& like, TriangleMatrix triangles,
                                            int num_vertices, std::vector<float> positions,
                                            const std::string& tag) {
  return DeformingMesh::Create(std::move(triangles), num_vertices, std::move(positions),
                               like.source() + "+" + tag);
}

absl::StatusOr<DeformingMesh> WithPositions(const DeformingMesh& like, std::vector<float> positions,
                                            const std::string& tag) {
  return WithPositions(like, like.triangles(), like.num_vertices(), std::move(positions), tag);
}

size_t FrameStride(const DeformingMesh& mesh) {
  return static_cast<size_t>(mesh.num_vertices()) * 3;
}

}  // namespace

absl::StatusOr<DeformingMesh> RigidScale(const DeformingMesh& mesh, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
  axis.normalize();
  const double angle = 0.7 + std::uniform_real_distribution<double>(0, 2)(rng);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  const double scale = 3.7;
  const Eigen::Vector3d t(12.5, -4.0, 7.25);
  const std::vector<float>& in = mesh.positions();
  std::vector<float> out(in.size());
  for (size_t i = 0; i < in.size(); i += 3) {
    const Eigen::Vector3d y = scale * (r * Eigen::Vector3d(in[i], in[i + 1], in[i + 2])) + t;
    for (int k = 0; k < 3; ++k) out[i + k] = static_cast<float>(y[k]);
  }
  return WithPositions(mesh, std::move(out), "rigid");
}

absl::StatusOr<DeformingMesh> Resample(const DeformingMesh& mesh, double factor) {
  if (!(factor > 0 && factor <= 64)) {
    return absl::InvalidArgumentError(
        absl::StrCat("resample factor ", factor, " is not in (0, 64]"));
  }
  const int m = mesh.num_frames();
  const int out_frames = std::max(2, static_cast<int>(std::lround((m - 1) * factor)) + 1);
  const size_t stride = FrameStride(mesh);
  const std::vector<float>& in = mesh.positions();
  std::vector<float> out(stride * out_frames);
  for (int f = 0; f < out_frames; ++f) {
    const double t = static_cast<double>(f) * (m - 1) / (out_frames - 1);
    const int lo = std::min(static_cast<int>(std::floor(t)), m - 1);
    const int hi = std::min(lo + 1, m - 1);
    const double w = t - lo;
    for (size_t k = 0; k < stride; ++k) {
      out[f * stride + k] =
          static_cast<float>((1 - w) * in[lo * stride + k] + w * in[hi * stride + k]);
    }
  }
  return WithPositions(mesh, std::move(out), absl::StrCat("rate", factor));
}

absl::StatusOr<DeformingMesh> Subsample(const DeformingMesh& mesh, int step) {
  if (step < 1) return absl::InvalidArgumentError(absl::StrCat("subsample step ", step, " < 1"));
  const size_t stride = FrameStride(mesh);
  std::vector<int> kept;
  for (int f = 0; f < mesh.num_frames(); f += step) kept.push_back(f);
  if (kept.size() < 2) kept = {0, mesh.num_frames() - 1};
  std::vector<float> out;
  out.reserve(stride * kept.size());
  for (int f : kept) {
    const auto first = mesh.positions().begin() + static_cast<ptrdiff_t>(f * stride);
    out.insert(out.end(), first, first + static_cast<ptrdiff_t>(stride));
  }
  return WithPositions(mesh, std::move(out), absl::StrCat("every", step));
}

absl::StatusOr<DeformingMesh> Frames(const DeformingMesh& mesh, int first, int count) {
  first = std::clamp(first, 0, mesh.num_frames() - 2);
  count = std::clamp(count, 2, mesh.num_frames() - first);
  const size_t stride = FrameStride(mesh);
  std::vector<float> out(
      mesh.positions().begin() + static_cast<ptrdiff_t>(first * stride),
      mesh.positions().begin() + static_cast<ptrdiff_t>((first + count) * stride));
  return WithPositions(mesh, std::move(out), absl::StrCat("frames", first, "-", first + count - 1));
}

absl::StatusOr<DeformingMesh> CropMiddle(const DeformingMesh& mesh, double fraction) {
  if (!(fraction > 0 && fraction <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("crop fraction ", fraction, " is not in (0, 1]"));
  }
  const int m = mesh.num_frames();
  return Frames(mesh, static_cast<int>(std::lround(0.5 * (1 - fraction) * m)),
                static_cast<int>(std::lround(fraction * m)));
}

absl::StatusOr<DeformingMesh> LateStart(const DeformingMesh& mesh, double fraction) {
  if (!(fraction >= 0 && fraction < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("late-start fraction ", fraction, " is not in [0, 1)"));
  }
  const int m = mesh.num_frames();
  const int first = static_cast<int>(std::lround(fraction * m));
  return Frames(mesh, first, m - first);
}

double BoundingBoxDiagonal(const DeformingMesh& mesh) {
  const std::vector<float>& in = mesh.positions();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(HUGE_VAL), hi = -lo;
  for (size_t i = 0; i < in.size(); i += 3) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double{in[i + k]});
      hi[k] = std::max(hi[k], double{in[i + k]});
    }
  }
  return (hi - lo).norm();
}

absl::StatusOr<DeformingMesh> Noise(const DeformingMesh& mesh, double fraction, uint64_t seed) {
  if (!(fraction >= 0 && fraction < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("noise fraction ", fraction, " is not in [0, 1)"));
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, fraction * BoundingBoxDiagonal(mesh));
  const std::vector<float>& in = mesh.positions();
  std::vector<float> out(in.size());
  for (size_t i = 0; i < in.size(); ++i) out[i] = static_cast<float>(in[i] + normal(rng));
  return WithPositions(mesh, std::move(out), absl::StrCat("noise", fraction));
}

absl::StatusOr<DeformingMesh> SubdivideUntil(const DeformingMesh& mesh, int min_triangles) {
  if (min_triangles > (1 << 26)) {
    return absl::InvalidArgumentError(
        absl::StrCat("subdivision target ", min_triangles, " triangles exceeds 2^26"));
  }
  TriangleMatrix triangles = mesh.triangles();
  int num_vertices = mesh.num_vertices();
  std::vector<float> positions = mesh.positions();
  const int frames = mesh.num_frames();
  while (triangles.rows() < min_triangles) {
    // One new vertex per edge, numbered after the old ones in order of first appearance.
    std::unordered_map<uint64_t, int32_t> midpoint;
    std::vector<std::pair<int32_t, int32_t>> edges;
    auto mid = [&](int32_t a, int32_t b) {
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, inserted] =
          midpoint.try_emplace(key, num_vertices + static_cast<int>(edges.size()));
      if (inserted) edges.emplace_back(a, b);
      return it->second;
    };
    TriangleMatrix finer(triangles.rows() * 4, 3);
    for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
      const int32_t a = triangles(t, 0), b = triangles(t, 1), c = triangles(t, 2);
      const int32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      finer.row(4 * t) << a, ab, ca;
      finer.row(4 * t + 1) << ab, b, bc;
      finer.row(4 * t + 2) << ca, bc, c;
      finer.row(4 * t + 3) << ab, bc, ca;
    }
    const int finer_vertices = num_vertices + static_cast<int>(edges.size());
    std::vector<float> finer_positions(static_cast<size_t>(frames) * finer_vertices * 3);
    for (int f = 0; f < frames; ++f) {
      const float* in = positions.data() + static_cast<size_t>(f) * num_vertices * 3;
      float* out = finer_positions.data() + static_cast<size_t>(f) * finer_vertices * 3;
      std::copy(in, in + static_cast<size_t>(num_vertices) * 3, out);
      for (size_t e = 0; e < edges.size(); ++e) {
        for (int k = 0; k < 3; ++k) {
          out[(num_vertices + e) * 3 + k] =
              0.5f * (in[edges[e].first * 3 + k] + in[edges[e].second * 3 + k]);
        }
      }
    }
    triangles = std::move(finer);
    num_vertices = finer_vertices;
    positions = std::move(finer_positions);
  }
  const std::string tag = absl::StrCat("subdivided", triangles.rows());
  return WithPositions(mesh, std::move(triangles), num_vertices, std::move(positions), tag);
}

absl::StatusOr<DeformingMesh> NormalOffset(const DeformingMesh& mesh, double fraction) {
  if (!(std::abs(fraction) < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("normal offset fraction ", fraction, " is not in (-1, 1)"));
  }
  const double offset = fraction * BoundingBoxDiagonal(mesh);
  const TriangleMatrix& tri = mesh.triangles();
  const int v = mesh.num_vertices();
  std::vector<float> out(mesh.positions().size());
  std::vector<Eigen::Vector3d> normals(v);
  for (int f = 0; f < mesh.num_frames(); ++f) {
    const auto x = mesh.frame(f);
    std::fill(normals.begin(), normals.end(), Eigen::Vector3d::Zero());
    for (Eigen::Index t = 0; t < tri.rows(); ++t) {
      const Eigen::Vector3d a = x.row(tri(t, 0)).cast<double>().transpose();
      const Eigen::Vector3d b = x.row(tri(t, 1)).cast<double>().transpose();
      const Eigen::Vector3d c = x.row(tri(t, 2)).cast<double>().transpose();
      const Eigen::Vector3d n = (b - a).cross(c - a);  // twice the area, along the normal
      for (int k = 0; k < 3; ++k) normals[tri(t, k)] += n;
    }
    float* frame_out = out.data() + static_cast<size_t>(f) * v * 3;
    for (int i = 0; i < v; ++i) {
      const double norm = normals[i].norm();
      const Eigen::Vector3d shift =
          norm > 0 ? Eigen::Vector3d(normals[i] * (offset / norm)) : Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) frame_out[i * 3 + k] = static_cast<float>(x(i, k) + shift[k]);
    }
  }
  return WithPositions(mesh, std::move(out), absl::StrCat("offset", fraction));
}

absl::StatusOr<DeformingMesh> AxisStretch(const DeformingMesh& mesh, int axis, double factor) {
  if (axis < 0 || axis > 2) {
    return absl::InvalidArgumentError(absl::StrCat("stretch axis ", axis, " is not 0, 1 or 2"));
  }
  if (!(factor > 0 && factor <= 1e3)) {
    return absl::InvalidArgumentError(
        absl::StrCat("stretch factor ", factor, " is not in (0, 1000]"));
  }
  const auto first = mesh.frame(0);
  const double centre =
      0.5 * (double{first.col(axis).minCoeff()} + double{first.col(axis).maxCoeff()});
  std::vector<float> out = mesh.positions();
  for (size_t i = axis; i < out.size(); i += 3) {
    out[i] = static_cast<float>(centre + factor * (out[i] - centre));
  }
  return WithPositions(mesh, std::move(out),
                       absl::StrCat("stretch", std::string(1, "xyz"[axis]), factor));
}

}  // namespace gallop::synthetic
