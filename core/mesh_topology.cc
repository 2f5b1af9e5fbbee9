// Triangle edge adjacency. Each triangle edge is bucketed by its smaller vertex (a counting sort
// over vertices), so the triangles sharing an edge meet inside one small bucket; each
// triangle's few neighbours are then sorted and deduplicated in place. O(N + V) time and memory,
// with no global sort.
#include "core/mesh_topology.h"

#include <algorithm>
#include <utility>

namespace gallop {

TriangleAdjacency BuildTriangleAdjacency(const TriangleMatrix& triangles) {
  const int n = static_cast<int>(triangles.rows());
  int32_t num_vertices = 0;
  for (Eigen::Index k = 0; k < triangles.size(); ++k) {
    num_vertices = std::max(num_vertices, triangles.data()[k] + 1);
  }

  // Edges bucketed by smaller vertex: bucket[v] holds (larger vertex, triangle).
  std::vector<int32_t> bucket_offsets(static_cast<size_t>(num_vertices) + 1, 0);
  for (int t = 0; t < n; ++t) {
    for (int k = 0; k < 3; ++k) {
      ++bucket_offsets[std::min(triangles(t, k), triangles(t, (k + 1) % 3)) + 1];
    }
  }
  for (int32_t v = 0; v < num_vertices; ++v) bucket_offsets[v + 1] += bucket_offsets[v];
  std::vector<std::pair<int32_t, int32_t>> bucket(static_cast<size_t>(n) * 3);
  {
    std::vector<int32_t> fill(bucket_offsets.begin(), bucket_offsets.end() - 1);
    for (int t = 0; t < n; ++t) {
      for (int k = 0; k < 3; ++k) {
        const int32_t a = triangles(t, k), b = triangles(t, (k + 1) % 3);
        bucket[fill[std::min(a, b)]++] = {std::max(a, b), t};
      }
    }
  }

  // Two passes over the buckets: count each triangle's shared-edge partners, then write them.
  TriangleAdjacency adjacency;
  adjacency.offsets.assign(static_cast<size_t>(n) + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int32_t> fill;
    if (pass == 1) {
      for (int t = 0; t < n; ++t) adjacency.offsets[t + 1] += adjacency.offsets[t];
      adjacency.neighbors.resize(static_cast<size_t>(adjacency.offsets[n]));
      fill.assign(adjacency.offsets.begin(), adjacency.offsets.end() - 1);
    }
    for (int32_t v = 0; v < num_vertices; ++v) {
      const auto first = bucket.begin() + bucket_offsets[v];
      const auto last = bucket.begin() + bucket_offsets[v + 1];
      if (pass == 0) std::sort(first, last);  // buckets hold a vertex's valence: a handful
      for (auto i = first; i != last;) {
        auto j = i;
        while (j != last && j->first == i->first) ++j;
        for (auto x = i; x != j; ++x) {
          for (auto y = x + 1; y != j; ++y) {
            if (x->second == y->second) continue;
            if (pass == 0) {
              ++adjacency.offsets[x->second + 1];
              ++adjacency.offsets[y->second + 1];
            } else {
              adjacency.neighbors[fill[x->second]++] = y->second;
              adjacency.neighbors[fill[y->second]++] = x->second;
            }
          }
        }
        i = j;
      }
    }
  }

  // Sort each list and drop repeats (two triangles sharing two or three edges), compacting.
  int32_t out = 0;
  int32_t begin = 0;
  for (int t = 0; t < n; ++t) {
    const int32_t end = adjacency.offsets[t + 1];
    const auto first = adjacency.neighbors.begin() + begin;
    std::sort(first, adjacency.neighbors.begin() + end);
    const auto unique_end = std::unique(first, adjacency.neighbors.begin() + end);
    const int32_t count = static_cast<int32_t>(unique_end - first);
    if (out != begin) std::copy(first, unique_end, adjacency.neighbors.begin() + out);
    adjacency.offsets[t] = out;
    out += count;
    begin = end;
  }
  adjacency.offsets[n] = out;
  adjacency.neighbors.resize(static_cast<size_t>(out));
  return adjacency;
}

}  // namespace gallop
