// The small undirected graph of one key frame: nodes are spatial segments, edges join segments
// holding adjacent triangles. Shared by the evolving graph, the graph edit distance and the
// cluster model, so it depends on nothing else.
#ifndef GALLOP_CORE_GRAPH_H_
#define GALLOP_CORE_GRAPH_H_

#include <cstdint>
#include <utility>
#include <vector>

namespace gallop {

enum class NodeKind : uint8_t { kRigid = 0, kDeformed = 1 };

struct Graph {
  // Per node: its kind and its triangle count. Both have num_nodes() entries.
  std::vector<NodeKind> kinds;
  std::vector<int32_t> sizes;
  // Undirected edges (u, v) with u < v, sorted, no duplicates, no self loops.
  std::vector<std::pair<int32_t, int32_t>> edges;

  int num_nodes() const { return static_cast<int>(kinds.size()); }
  int num_edges() const { return static_cast<int>(edges.size()); }
  bool operator==(const Graph&) const = default;
};

}  // namespace gallop

#endif  // GALLOP_CORE_GRAPH_H_
