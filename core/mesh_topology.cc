#include "core/mesh_topology.h"

#include <algorithm>
#include <utility>

namespace gallop {

TriangleAdjacency BuildTriangleAdjacency(const TriangleMatrix& triangles) {
  const int n = static_cast<int>(triangles.rows());
  // (edge key, triangle); the edge key packs the two vertex ids, smaller first.
  std::vector<std::pair<uint64_t, int32_t>> edges;
  edges.reserve(static_cast<size_t>(n) * 3);
  for (int t = 0; t < n; ++t) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = static_cast<uint32_t>(triangles(t, k));
      uint32_t b = static_cast<uint32_t>(triangles(t, (k + 1) % 3));
      if (a > b) std::swap(a, b);
      edges.emplace_back((static_cast<uint64_t>(a) << 32) | b, t);
    }
  }
  std::sort(edges.begin(), edges.end());

  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(edges.size() * 2);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    for (size_t x = i; x < j; ++x) {
      for (size_t y = x + 1; y < j; ++y) {
        if (edges[x].second == edges[y].second) continue;
        pairs.emplace_back(edges[x].second, edges[y].second);
        pairs.emplace_back(edges[y].second, edges[x].second);
      }
    }
    i = j;
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());

  TriangleAdjacency adjacency;
  adjacency.offsets.assign(static_cast<size_t>(n) + 1, 0);
  adjacency.neighbors.reserve(pairs.size());
  for (const auto& [from, to] : pairs) {
    ++adjacency.offsets[from + 1];
    adjacency.neighbors.push_back(to);
  }
  for (int t = 0; t < n; ++t) adjacency.offsets[t + 1] += adjacency.offsets[t];
  return adjacency;
}

}  // namespace gallop
