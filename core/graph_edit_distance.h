// Graph edit distance between key-frame graphs (SPEC.md section 4, thesis section 5.4.1), unit
// costs: node insertion/deletion 1, edge insertion/deletion 1, node substitution 0 (1 when kinds
// differ, if enabled). Exact depth-first branch and bound for small graphs, the beam search of
// Neuhaus, Riesen & Bunke (2006) for large ones, and the bipartite upper bound of Riesen & Bunke
// (2009) that seeds both. Results are symmetric: d(a, b) == d(b, a) in every mode.
#ifndef GALLOP_CORE_GRAPH_EDIT_DISTANCE_H_
#define GALLOP_CORE_GRAPH_EDIT_DISTANCE_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "absl/types/span.h"
#include "core/graph.h"

namespace gallop {

enum class GedMode {
  kAuto,       // exact when both graphs have <= exact_max_nodes nodes, else beam
  kExact,      // branch and bound, optimal
  kBeam,       // beam search of width beam_width, an upper bound
  kBipartite,  // assignment-based upper bound only
};

struct GedOptions {
  // Which algorithm. Default: auto (SPEC: exact up to 10 nodes, beam w = 10 above).
  GedMode mode = GedMode::kAuto;
  // Largest graph (node count) that kAuto still solves exactly. Default 10.
  int exact_max_nodes = 10;
  // Beam width w of the beam search. Default 10.
  int beam_width = 10;
  // When true, substituting a node by one of the other kind costs 1 (SPEC 4 option). Default false.
  bool node_kind_cost = false;
};

struct GedResult {
  double distance = 0;
  // The algorithm that produced `distance` (never kAuto).
  GedMode mode = GedMode::kExact;
  // True when `distance` is proven optimal.
  bool exact = true;
};

GedResult GraphEditDistance(const Graph& a, const Graph& b, const GedOptions& options = {});

// A string equal for two graphs iff they are isomorphic (node kinds included when
// `with_kinds`), used as the key of the distance cache. Node sizes are ignored.
std::string CanonicalForm(const Graph& g, bool with_kinds);

// Memoises GraphEditDistance by the canonical forms of the two graphs. Thread-safe.
class GedCache {
 public:
  explicit GedCache(GedOptions options = {});
  ~GedCache();
  GedCache(const GedCache&) = delete;
  GedCache& operator=(const GedCache&) = delete;

  double Distance(const Graph& a, const Graph& b);
  // |a| x |b| distances, rows computed in parallel.
  Eigen::MatrixXd Matrix(absl::Span<const Graph> a, absl::Span<const Graph> b);

  const GedOptions& options() const { return options_; }
  int64_t hits() const;
  int64_t misses() const;

 private:
  struct State;
  GedOptions options_;
  State* state_;
};

}  // namespace gallop

#endif  // GALLOP_CORE_GRAPH_EDIT_DISTANCE_H_
