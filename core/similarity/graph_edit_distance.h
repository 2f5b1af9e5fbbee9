// Graph edit distance between key-frame graphs (docs/method.md#graph-edit-distance, thesis
// section 5.4.1), unit costs: node insertion/deletion 1, edge insertion/deletion 1, node
// substitution 0 (1 when kinds differ, if enabled). Exact depth-first branch and bound for small
// graphs, the beam search of Neuhaus, Riesen & Bunke (2006) for large ones, and the bipartite upper
// bound of Riesen & Bunke (2009) that seeds both. Results are symmetric: d(a, b) == d(b, a) in
// every mode.
#ifndef GALLOP_CORE_SIMILARITY_GRAPH_EDIT_DISTANCE_H_
#define GALLOP_CORE_SIMILARITY_GRAPH_EDIT_DISTANCE_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "absl/types/span.h"
#include "core/graph.h"

namespace gallop {

enum class GedMode {
  kAuto,       // exact when both graphs have <= exact_max_nodes nodes, else beam
  kExact,      // branch and bound, optimal; worst case exponential (keep it to small graphs)
  kBeam,       // beam search of width beam_width, an upper bound (never above kBipartite's)
  kBipartite,  // assignment-based upper bound only (Hungarian, then greedy swaps)
};

struct GedOptions {
  // Which algorithm. Default: auto (exact up to 10 nodes, beam w = 10 above, as the thesis).
  GedMode mode = GedMode::kAuto;
  // Largest graph (node count) that kAuto still solves exactly. Default 10.
  int exact_max_nodes = 10;
  // Beam width w of the beam search; values below 1 count as 1. Default 10.
  int beam_width = 10;
  // When true, substituting a node by one of the other kind costs 1 (an option). Default false.
  bool node_kind_cost = false;

  bool operator==(const GedOptions&) const = default;
};

struct GedResult {
  // The cost of an edit path from a to b (an integer): the optimum in kExact mode, an upper
  // bound otherwise.
  double distance = 0;
  // The algorithm that produced `distance` (never kAuto). Graphs of more than 512 nodes are
  // beyond the searches and always get kBipartite.
  GedMode mode = GedMode::kExact;
  // True when `distance` is proven optimal: always in kExact mode; in the other modes when the
  // upper bound met `lower_bound`.
  bool exact = true;
  // A proven lower bound on the optimum (node counts plus sorted degree sequences); equals
  // `distance` when `exact`.
  double lower_bound = 0;
  // Search tree nodes expanded (branch and bound, or beam in both directions); 0 in
  // kBipartite mode and when the bounds met before any search. For benchmarks.
  int64_t nodes_expanded = 0;
};

// Edit distance between a and b under `options`. Symmetric: the distance, mode, exactness and
// lower bound of (a, b) equal those of (b, a). Deterministic. Kinds are used only with
// options.node_kind_cost; sizes never. Graphs must satisfy the Graph invariants (edges u < v,
// sorted, unique; asserted nowhere, checked by whoever builds them). Equal labelled graphs get 0
// in every mode. Time, n <= m nodes of mean degree d: bipartite O(m^3) plus O(n m d) per swap
// pass; beam O(w n m d) per direction; exact a few microseconds up to 8 nodes, tens at 10
// (tests/bench/ged_bench.cc), exponential in the worst case. Thread-safe (no shared state).
GedResult GraphEditDistance(const Graph& a, const Graph& b, const GedOptions& options = {});

// A string equal for two graphs iff they are isomorphic (node kinds included when
// `with_kinds`), used as the key of the distance cache. Node sizes are ignored. See
// core/similarity/graph_canonical.h for the form and its one documented exception (search budget).
std::string CanonicalForm(const Graph& g, bool with_kinds);

// Memoises GraphEditDistance by the unordered pair of canonical forms of the two graphs
// (kinds part of the form iff options.node_kind_cost). Distances are computed on the canonical
// relabellings, so a cached value never depends on which member of an isomorphism class was
// asked first, even in the approximate modes. Thread-safe: any method may be called from several
// threads at once.
class GedCache {
 public:
  explicit GedCache(GedOptions options = {});
  ~GedCache();
  GedCache(const GedCache&) = delete;
  GedCache& operator=(const GedCache&) = delete;

  // The distance of the two classes: GraphEditDistance(options()) on their canonical
  // relabellings (the same as on a and b in kExact mode), from the cache when known. Each call
  // canonicalises both graphs (about 0.1 ms for 50-node graphs), hit or miss.
  double Distance(const Graph& a, const Graph& b);
  // |a| x |b| matrix of Distance(a[i], b[j]). Each graph is canonicalised once and each
  // distinct pair of classes computed once, the missing ones in parallel (OpenMP, dynamic
  // schedule); deterministic.
  Eigen::MatrixXd Matrix(absl::Span<const Graph> a, absl::Span<const Graph> b);

  const GedOptions& options() const { return options_; }
  // Requested distances served without computing (hits) and computed ones (misses); one per
  // Distance() call, |a| * |b| per Matrix() call in total.
  int64_t hits() const;
  int64_t misses() const;
  // Distinct unordered pairs of classes stored.
  int64_t size() const;

 private:
  struct State;
  GedOptions options_;
  State* state_;
};

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_GRAPH_EDIT_DISTANCE_H_
