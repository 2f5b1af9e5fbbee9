#include "core/analysis/mesh_coarsening.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_set.h"

namespace gallop {
namespace {

// Each vertex's edge neighbours as CSR: vertex v's are neighbors[offsets[v] .. offsets[v + 1]),
// with repeats (an edge of two triangles appears twice; the clustering does not mind).
struct VertexNeighbors {
  std::vector<int32_t> offsets;
  std::vector<int32_t> neighbors;
};

VertexNeighbors BuildVertexNeighbors(const TriangleMatrix& triangles, int num_vertices) {
  VertexNeighbors result;
  result.offsets.assign(static_cast<size_t>(num_vertices) + 1, 0);
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) result.offsets[triangles(t, k) + 1] += 2;
  }
  for (int v = 0; v < num_vertices; ++v) result.offsets[v + 1] += result.offsets[v];
  result.neighbors.resize(result.offsets.back());
  std::vector<int32_t> fill(result.offsets.begin(), result.offsets.end() - 1);
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int32_t v = triangles(t, k);
      result.neighbors[fill[v]++] = triangles(t, (k + 1) % 3);
      result.neighbors[fill[v]++] = triangles(t, (k + 2) % 3);
    }
  }
  return result;
}

// The diagonal of the box holding the frame's vertices in the frame of their principal axes: a
// body size that, unlike the axis-aligned box's diagonal, does not change when the body turns.
double PrincipalBoxDiagonal(const Eigen::Map<const PositionMatrix>& x) {
  const Eigen::MatrixX3d points = x.cast<double>();
  const Eigen::RowVector3d centre = points.colwise().mean();
  const Eigen::MatrixX3d centred = points.rowwise() - centre;
  const Eigen::Matrix3d covariance = centred.transpose() * centred;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(covariance);
  const Eigen::MatrixX3d projected = centred * axes.eigenvectors();
  return (projected.colwise().maxCoeff() - projected.colwise().minCoeff()).norm();
}

// The mean length of the triangles' edges in frame 0.
double MeanEdge(const DeformingMesh& mesh) {
  const Eigen::Map<const PositionMatrix> x = mesh.frame(0);
  const TriangleMatrix& t = mesh.triangles();
  double sum = 0;
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      sum += (x.row(t(i, k)) - x.row(t(i, (k + 1) % 3))).cast<double>().norm();
    }
  }
  return sum / (3.0 * static_cast<double>(t.rows()));
}

// Cluster of every vertex (-1 for a vertex of no triangle) and the number of clusters, grown
// breadth first from seeds in ascending vertex order within `radius` of the seed in frame 0.
std::pair<std::vector<int32_t>, int> ClusterVertices(const DeformingMesh& mesh, double radius) {
  const int num_vertices = mesh.num_vertices();
  const VertexNeighbors graph = BuildVertexNeighbors(mesh.triangles(), num_vertices);
  const Eigen::Map<const PositionMatrix> x = mesh.frame(0);
  const double radius_squared = radius * radius;
  std::vector<int32_t> cluster(static_cast<size_t>(num_vertices), -1);
  std::vector<int32_t> queue;
  queue.reserve(static_cast<size_t>(num_vertices));
  int clusters = 0;
  for (int seed = 0; seed < num_vertices; ++seed) {
    if (cluster[seed] >= 0 || graph.offsets[seed] == graph.offsets[seed + 1]) continue;
    const int id = clusters++;
    cluster[seed] = id;
    queue.clear();
    queue.push_back(seed);
    for (size_t head = 0; head < queue.size(); ++head) {
      const int32_t u = queue[head];
      for (int32_t i = graph.offsets[u]; i < graph.offsets[u + 1]; ++i) {
        const int32_t w = graph.neighbors[i];
        if (cluster[w] >= 0) continue;
        if ((x.row(w) - x.row(seed)).cast<double>().squaredNorm() > radius_squared) continue;
        cluster[w] = id;
        queue.push_back(w);
      }
    }
  }
  return {std::move(cluster), clusters};
}

// Every frame's cluster positions: the mean of the cluster's vertices, frame-major as
// DeformingMesh stores them.
std::vector<float> ClusterPositions(const DeformingMesh& mesh, const std::vector<int32_t>& cluster,
                                    int clusters) {
  std::vector<int> members(static_cast<size_t>(clusters), 0);
  for (const int32_t c : cluster) {
    if (c >= 0) ++members[c];
  }
  std::vector<float> positions(static_cast<size_t>(mesh.num_frames()) * clusters * 3);
  std::vector<double> sum(static_cast<size_t>(clusters) * 3);
  for (int p = 0; p < mesh.num_frames(); ++p) {
    std::fill(sum.begin(), sum.end(), 0.0);
    const float* in = mesh.positions().data() + static_cast<size_t>(p) * mesh.num_vertices() * 3;
    for (int v = 0; v < mesh.num_vertices(); ++v) {
      if (cluster[v] < 0) continue;
      for (int k = 0; k < 3; ++k) sum[cluster[v] * 3 + k] += in[v * 3 + k];
    }
    float* out = positions.data() + static_cast<size_t>(p) * clusters * 3;
    for (int c = 0; c < clusters; ++c) {
      for (int k = 0; k < 3; ++k) out[c * 3 + k] = static_cast<float>(sum[c * 3 + k] / members[c]);
    }
  }
  return positions;
}

// The coarse triangles (each cluster triple once, in order of its first fine triangle), less
// slivers by frame-0 area.
TriangleMatrix CoarseTriangles(const TriangleMatrix& fine, const std::vector<int32_t>& cluster,
                               const float* frame0) {
  std::vector<std::array<int32_t, 3>> kept;
  absl::flat_hash_set<std::array<int32_t, 3>> seen;
  for (Eigen::Index t = 0; t < fine.rows(); ++t) {
    const std::array<int32_t, 3> mapped = {cluster[fine(t, 0)], cluster[fine(t, 1)],
                                           cluster[fine(t, 2)]};
    if (mapped[0] == mapped[1] || mapped[1] == mapped[2] || mapped[0] == mapped[2]) continue;
    std::array<int32_t, 3> key = mapped;
    std::sort(key.begin(), key.end());
    if (seen.insert(key).second) kept.push_back(mapped);
  }
  std::vector<double> areas(kept.size());
  double total = 0;
  for (size_t t = 0; t < kept.size(); ++t) {
    const Eigen::Vector3d a =
        Eigen::Map<const Eigen::Vector3f>(frame0 + kept[t][0] * 3).cast<double>();
    const Eigen::Vector3d b =
        Eigen::Map<const Eigen::Vector3f>(frame0 + kept[t][1] * 3).cast<double>();
    const Eigen::Vector3d c =
        Eigen::Map<const Eigen::Vector3f>(frame0 + kept[t][2] * 3).cast<double>();
    const Eigen::Vector3d ab = b - a;
    const Eigen::Vector3d ac = c - a;
    areas[t] = 0.5 * ab.cross(ac).norm();
    total += areas[t];
  }
  const double least = kCoarseSliverAreaRatio * total / std::max<size_t>(1, kept.size());
  TriangleMatrix result(static_cast<Eigen::Index>(kept.size()), 3);
  Eigen::Index rows = 0;
  for (size_t t = 0; t < kept.size(); ++t) {
    if (!(areas[t] >= least)) continue;
    result.row(rows++) << kept[t][0], kept[t][1], kept[t][2];
  }
  result.conservativeResize(rows, 3);
  return result;
}

}  // namespace

std::optional<DeformingMesh> CoarsenedMesh(const DeformingMesh& mesh, double cell_edge) {
  if (!(cell_edge > 0)) return std::nullopt;
  const double size = PrincipalBoxDiagonal(mesh.frame(0));
  if (!(size > 0) || MeanEdge(mesh) >= cell_edge / 2 * size) return std::nullopt;
  const double radius = kClusterRadiusPerCellEdge * cell_edge * size;
  auto [cluster, clusters] = ClusterVertices(mesh, radius);
  std::vector<float> positions = ClusterPositions(mesh, cluster, clusters);
  TriangleMatrix triangles = CoarseTriangles(mesh.triangles(), cluster, positions.data());
  if (triangles.rows() == 0) return std::nullopt;
  absl::StatusOr<DeformingMesh> coarse = DeformingMesh::Create(
      std::move(triangles), clusters, std::move(positions), mesh.source() + "+coarsened");
  // Means of finite coordinates are finite and every coarse triangle has three clusters: Create
  // cannot fail; should it, the caller keeps the fine mesh.
  if (!coarse.ok()) return std::nullopt;
  return *std::move(coarse);
}

}  // namespace gallop
