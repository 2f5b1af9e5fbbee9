// Small-graph helpers of the canonical-form and edit-distance tests: numbered labelled graphs,
// random relabellings and an isomorphism class key by exhaustion (n! relabellings: graphs of
// up to about 8 nodes).
#ifndef GALLOP_TESTS_CORE_GRAPH_ORACLES_H_
#define GALLOP_TESTS_CORE_GRAPH_ORACLES_H_

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "core/graph.h"
#include "core/similarity/graph_canonical.h"
#include "tests/test_support.h"

namespace gallop::testing {

// Labelled graph number `mask` on n nodes (one bit per pair u < v, in the order (0, 1), (0, 2),
// ..., (1, 2), ...), node i deformed when bit i of `kind_mask` is set.
inline Graph LabelledGraph(int n, uint32_t mask, uint32_t kind_mask) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  int k = 0;
  for (int u = 0; u < n; ++u) {
    for (int v = u + 1; v < n; ++v, ++k) {
      if (mask >> k & 1) edges.emplace_back(u, v);
    }
  }
  std::string kinds;
  for (int i = 0; i < n; ++i) kinds += (kind_mask >> i & 1) ? 'd' : 'r';
  return MakeGraph(n, edges, kinds);
}

// `g` with its nodes relabelled by a permutation drawn from `rng`.
inline Graph RandomRelabelling(std::mt19937& rng, const Graph& g) {
  std::vector<int32_t> order(g.num_nodes());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  return PermuteGraph(g, order);
}

// Isomorphism class key by exhaustion: the least "kinds/edge list" text over all relabellings
// (kinds read all rigid unless `with_kinds`; their length is the node count either way).
inline std::string BruteCanonical(const Graph& g, bool with_kinds) {
  std::vector<int32_t> order(g.num_nodes());
  std::iota(order.begin(), order.end(), 0);
  std::string best;
  bool first = true;
  do {
    const Graph p = PermuteGraph(g, order);
    std::string code;
    for (NodeKind kind : p.kinds) code += with_kinds && kind == NodeKind::kDeformed ? 'd' : 'r';
    code += '/';
    for (const auto& [u, v] : p.edges) code += std::to_string(u) + "-" + std::to_string(v) + ",";
    if (first || code < best) best = code;
    first = false;
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_CORE_GRAPH_ORACLES_H_
