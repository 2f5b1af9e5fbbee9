// Canonical labelling of small undirected graphs, the key of the graph edit distance cache
// (docs/method.md#graph-edit-distance). Individualisation-refinement in the manner of McKay's nauty
// (McKay & Piperno 2014): colour refinement to an equitable partition, then branching on the first
// non-singleton cell; the canonical labelling is the leaf of least adjacency code.
// Branches are pruned by twin classes (vertices with equal neighbourhoods) and by automorphisms
// found as equal leaves (with a jump back to the common ancestor). O(n^2 log n) per tree node;
// the 1-200 node key-frame graphs of the test animations need about 75 tree nodes, 0.1 ms.
#ifndef GALLOP_CORE_SIMILARITY_GRAPH_CANONICAL_H_
#define GALLOP_CORE_SIMILARITY_GRAPH_CANONICAL_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/types/span.h"
#include "core/graph.h"

namespace gallop {

struct CanonicalLabelling {
  // The string of CanonicalForm(). Canonical forms look like "<n>:<kinds>:<hex adjacency>";
  // the fallback form starts with 'L' (see `canonical`).
  std::string form;
  // order[p] = the node of the input placed at canonical position p (num_nodes() entries).
  std::vector<int32_t> order;
  // False only when the search tree exceeded its budget (graphs with huge automorphism groups
  // the pruning misses, never seen on key-frame graphs); `form` is then the encoding of the
  // input labelling prefixed by 'L': still never equal for non-isomorphic graphs, but two
  // relabellings of one such graph may get different forms (a cache only misses).
  bool canonical = true;
};

// Search tree nodes CanonicalizeGraph visits before it falls back to the labelled form.
inline constexpr int64_t kCanonicalSearchBudget = int64_t{1} << 14;

// Canonical labelling of `g`. With `with_kinds`, node kinds are part of the structure (only
// kind-preserving isomorphisms count); node sizes are always ignored. Deterministic.
// `max_tree_nodes` bounds the search (tests lower it to exercise the fallback).
CanonicalLabelling CanonicalizeGraph(const Graph& g, bool with_kinds,
                                     int64_t max_tree_nodes = kCanonicalSearchBudget);

// The graph whose node p is node order[p] of `g` (kinds and sizes follow the nodes), edges
// renumbered and sorted. `order` must be a permutation of 0..g.num_nodes()-1 (asserted).
Graph PermuteGraph(const Graph& g, absl::Span<const int32_t> order);

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_GRAPH_CANONICAL_H_
