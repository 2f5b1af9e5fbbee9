// Graph edit distance with unit costs. All three algorithms walk one search tree: the nodes of
// g1, in a fixed order, are mapped one per level to an unused node of g2 or deleted; after the
// last level the unused nodes of g2 are inserted. g (the cost so far) is exact and h is an
// admissible bound on the rest: |r1 - r2| node edits (kind-aware when kinds cost), half the L1
// distance of the sorted degree sequences inside the unmapped parts, and per mapped pair the
// difference of their degrees into the unmapped parts. Branch and bound (depth first, children
// by g + h) is exact; beam search (Neuhaus, Riesen & Bunke 2006) keeps the w best g + h per
// level; the bipartite bound (Riesen & Bunke 2009) solves one assignment, max(n, m)^2 in
// O(max(n, m)^3), and improves the induced mapping by greedy swaps (Riesen, Fischer & Bunke
// 2015), O(n m deg) per pass, which also polish the beam's paths.
#include "core/similarity/graph_edit_distance.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cassert>
#include <cstdlib>
#include <limits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/synchronization/mutex.h"
#include "core/similarity/graph_canonical.h"
#include "core/similarity/linear_assignment.h"

namespace gallop {
namespace {

// The searches keep node sets as fixed-width bitsets of up to this many nodes.
constexpr int kMaxSearchNodes = 512;

int SubstitutionCost(NodeKind a, NodeKind b, bool kind_cost) { return kind_cost && a != b ? 1 : 0; }

// What the bounds need of one graph, computed once per call.
struct GraphInfo {
  explicit GraphInfo(const Graph& graph)
      : g(graph), n(graph.num_nodes()), degree(n, 0), offsets(n + 1, 0) {
    for (const auto& [u, v] : g.edges) {
      ++degree[u];
      ++degree[v];
    }
    for (int v = 0; v < n; ++v) offsets[v + 1] = offsets[v] + degree[v];
    neighbors.resize(offsets[n]);
    std::vector<int32_t> fill(offsets.begin(), offsets.end() - 1);
    adjacent.assign(static_cast<size_t>(n) * n, 0);
    for (const auto& [u, v] : g.edges) {
      neighbors[fill[u]++] = v;
      neighbors[fill[v]++] = u;
      adjacent[static_cast<size_t>(u) * n + v] = adjacent[static_cast<size_t>(v) * n + u] = 1;
    }
    rigid = static_cast<int>(std::count(g.kinds.begin(), g.kinds.end(), NodeKind::kRigid));
  }
  bool Adjacent(int u, int v) const { return adjacent[static_cast<size_t>(u) * n + v] != 0; }

  const Graph& g;
  const int n;
  std::vector<int> degree;
  // CSR: neighbours of v are neighbors[offsets[v] .. offsets[v + 1]).
  std::vector<int32_t> offsets, neighbors;
  std::vector<uint8_t> adjacent;  // n x n
  int rigid = 0;
};

// Least node edit cost between node multisets of sizes r1, r2 with the given rigid counts:
// min(r1, r2) substitutions, kind mismatches among them at 1 each, the surplus at 1 each.
int NodeBound(int r1, int rigid1, int r2, int rigid2, bool kind_cost) {
  if (!kind_cost) return std::abs(r1 - r2);
  const int same = std::min(rigid1, rigid2) + std::min(r1 - rigid1, r2 - rigid2);
  return std::max(r1, r2) - same;
}

// Node bound plus half the L1 distance between the degree sequences sorted alike (the shorter
// padded with 0), the latter through the counting functions: sum over t >= 1 of
// |#{d1 >= t} - #{d2 >= t}|.
int RootLowerBound(const GraphInfo& a, const GraphInfo& b, bool kind_cost) {
  const int top = std::max(a.n, b.n) + 1;
  std::vector<int> at_least(top + 1, 0);
  for (int d : a.degree) ++at_least[d];
  for (int d : b.degree) --at_least[d];
  int sum = 0, cumulative = 0;
  for (int t = top; t >= 1; --t) {
    cumulative += at_least[t];
    sum += std::abs(cumulative);
  }
  return NodeBound(a.n, a.rigid, b.n, b.rigid, kind_cost) + (sum + 1) / 2;
}

// The true cost of the edit path that maps node i of a to mapping[i] of b (-1: delete it) and
// inserts every node of b not in the image.
int EditPathCost(const GraphInfo& a, const GraphInfo& b, const std::vector<int32_t>& mapping,
                 bool kind_cost) {
  int cost = 0, substituted = 0;
  for (int i = 0; i < a.n; ++i) {
    if (mapping[i] < 0) {
      ++cost;
    } else {
      ++substituted;
      cost += SubstitutionCost(a.g.kinds[i], b.g.kinds[mapping[i]], kind_cost);
    }
  }
  cost += b.n - substituted;
  int kept = 0;
  for (const auto& [u, v] : a.g.edges) {
    const int x = mapping[u], y = mapping[v];
    if (x >= 0 && y >= 0 && b.Adjacent(x, y)) ++kept;
  }
  return cost + (a.g.num_edges() - kept) + (b.g.num_edges() - kept);
}

// Greedy swap refinement of a node mapping (Riesen, Fischer & Bunke 2015, "BP-Greedy-Swap"):
// retarget one node of a (to an unused node of b, to deletion, or to the target of another node
// of a, swapping the two) whenever that lowers the edit path cost; first improvement, in a fixed
// order, until none is left. Returns the lowered cost. A move changes only the terms of the two
// nodes involved: cost = n + m + |E_a| + |E_b| + substitutions - 2 (mapped nodes + kept edges).
int ImproveBySwaps(const GraphInfo& a, const GraphInfo& b, bool kind_cost,
                   std::vector<int32_t>& mapping, int cost) {
  std::vector<int32_t> owner(b.n, -1);
  for (int i = 0; i < a.n; ++i) {
    if (mapping[i] >= 0) owner[mapping[i]] = i;
  }
  // The saving node x carries alone: 2 if mapped, minus its substitution cost, plus 2 per kept
  // edge at x. The saving of a pair counts an edge kept between them once.
  auto own_saving = [&](int x) {
    if (mapping[x] < 0) return 0;
    int s = 2 - SubstitutionCost(a.g.kinds[x], b.g.kinds[mapping[x]], kind_cost);
    for (int k = a.offsets[x]; k < a.offsets[x + 1]; ++k) {
      const int w = a.neighbors[k];
      if (mapping[w] >= 0 && b.Adjacent(mapping[x], mapping[w])) s += 2;
    }
    return s;
  };
  auto kept_between = [&](int i, int j) {
    return j >= 0 && mapping[i] >= 0 && mapping[j] >= 0 && a.Adjacent(i, j) &&
                   b.Adjacent(mapping[i], mapping[j])
               ? 2
               : 0;
  };
  // What node x mapped to y could carry at most: kept edges <= both degrees.
  auto best_saving = [&](int x, int y) {
    if (y < 0) return 0;
    return 2 - SubstitutionCost(a.g.kinds[x], b.g.kinds[y], kind_cost) +
           2 * std::min(a.degree[x], b.degree[y]);
  };
  std::vector<int> own(a.n);
  for (int x = 0; x < a.n; ++x) own[x] = own_saving(x);
  bool improved = true;
  while (improved) {
    improved = false;
    for (int i = 0; i < a.n; ++i) {
      for (int y = -1; y < b.n; ++y) {
        const int old_target = mapping[i];
        if (y == old_target) continue;
        const int j = y >= 0 ? owner[y] : -1;
        const int before = own[i] + (j >= 0 ? own[j] : 0) - kept_between(i, j);
        if (best_saving(i, y) + (j >= 0 ? best_saving(j, old_target) : 0) <= before) continue;
        mapping[i] = y;
        if (j >= 0) mapping[j] = old_target;
        const int after = own_saving(i) + (j >= 0 ? own_saving(j) : 0) - kept_between(i, j);
        if (after > before) {
          cost -= after - before;
          if (old_target >= 0) owner[old_target] = j;
          if (y >= 0) owner[y] = i;
          improved = true;
          for (int x : {i, j}) {
            if (x < 0) continue;
            own[x] = own_saving(x);
            for (int k = a.offsets[x]; k < a.offsets[x + 1]; ++k) {
              own[a.neighbors[k]] = own_saving(a.neighbors[k]);
            }
          }
        } else {
          mapping[i] = old_target;
          if (j >= 0) mapping[j] = y;
        }
      }
    }
  }
  return cost;
}

// Riesen & Bunke (2009): substituting i by j costs the node cost plus |deg i - deg j| (the
// optimal assignment of their unlabelled incident edges); deleting i costs 1 + deg i, inserting
// j 1 + deg j. Instead of their (n + m)^2 matrix this solves the equivalent max(n, m)^2 one of
// Serratosa (2014, "Fast computation of bipartite graph matching"): substitution costs minus
// the deletion and insertion they replace, floored at 0 (a pairing that does not pay is a
// deletion plus an insertion), and 0 against padding. The assignment's value is only a
// heuristic, so the induced edit path is re-costed exactly, then refined by greedy swaps.
int BipartiteUpperBound(const GraphInfo& a, const GraphInfo& b, bool kind_cost) {
  const int n = a.n, m = b.n, size = std::max(n, m);
  // Every entry is shifted up by `offset`, which leaves the optimal assignment unchanged and
  // the solver's input non-negative.
  std::vector<int64_t> relative(static_cast<size_t>(n) * m);
  int64_t offset = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const int64_t substitute = SubstitutionCost(a.g.kinds[i], b.g.kinds[j], kind_cost) +
                                 std::abs(a.degree[i] - b.degree[j]);
      const int64_t r = std::min<int64_t>(0, substitute - (1 + a.degree[i]) - (1 + b.degree[j]));
      relative[static_cast<size_t>(i) * m + j] = r;
      offset = std::max(offset, -r);
    }
  }
  std::vector<int64_t> cost(static_cast<size_t>(size) * size, offset);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      cost[static_cast<size_t>(i) * size + j] = relative[static_cast<size_t>(i) * m + j] + offset;
    }
  }
  const Assignment assignment = SolveLinearAssignment(cost, size);
  std::vector<int32_t> mapping(n, -1);
  for (int i = 0; i < n; ++i) {
    const int j = assignment.column_of_row[i];
    if (j < m && relative[static_cast<size_t>(i) * m + j] < 0) mapping[i] = j;
  }
  return ImproveBySwaps(a, b, kind_cost, mapping, EditPathCost(a, b, mapping, kind_cost));
}

template <int W>
struct Bits {
  std::array<uint64_t, W> words{};

  void Set(int i) { words[i >> 6] |= uint64_t{1} << (i & 63); }
  void Clear(int i) { words[i >> 6] &= ~(uint64_t{1} << (i & 63)); }
  bool Test(int i) const { return (words[i >> 6] >> (i & 63)) & 1; }
  int Count() const {
    int c = 0;
    for (uint64_t w : words) c += std::popcount(w);
    return c;
  }
  Bits operator&(const Bits& o) const {
    Bits r;
    for (int k = 0; k < W; ++k) r.words[k] = words[k] & o.words[k];
    return r;
  }
  Bits operator^(const Bits& o) const {
    Bits r;
    for (int k = 0; k < W; ++k) r.words[k] = words[k] ^ o.words[k];
    return r;
  }
  Bits AndNot(const Bits& o) const {
    Bits r;
    for (int k = 0; k < W; ++k) r.words[k] = words[k] & ~o.words[k];
    return r;
  }
  static int CountAnd(const Bits& a, const Bits& b) {
    int c = 0;
    for (int k = 0; k < W; ++k) c += std::popcount(a.words[k] & b.words[k]);
    return c;
  }
  // Calls f(i) for each set bit i, ascending.
  template <typename F>
  void ForEach(F&& f) const {
    for (int k = 0; k < W; ++k) {
      for (uint64_t w = words[k]; w != 0; w &= w - 1) f(k * 64 + std::countr_zero(w));
    }
  }
};

// The shared search tree over mappings of g1 (levels) into g2. Holds the current partial
// mapping; Apply/Undo move it along a tree edge in O(deg).
template <int W>
class EditSearch {
 public:
  EditSearch(const Graph& g1, const Graph& g2, bool kind_cost)
      : n1_(g1.num_nodes()), n2_(g2.num_nodes()), kind_cost_(kind_cost) {
    assert(n1_ <= 64 * W && n2_ <= 64 * W);
    order_ = ProcessingOrder(g1);
    std::vector<int32_t> position(n1_);
    for (int p = 0; p < n1_; ++p) position[order_[p]] = p;
    a1_.resize(n1_);
    kind1_.resize(n1_);
    for (int p = 0; p < n1_; ++p) kind1_[p] = g1.kinds[order_[p]];
    for (const auto& [u, v] : g1.edges) {
      a1_[position[u]].Set(position[v]);
      a1_[position[v]].Set(position[u]);
    }
    a2_.resize(n2_);
    kind2_ = g2.kinds;
    for (const auto& [u, v] : g2.edges) {
      a2_[u].Set(v);
      a2_[v].Set(u);
    }
    for (int v = 0; v < n2_; ++v) all2_.Set(v);
    top_degree_ = std::max(n1_, n2_);

    // Per level L: positions >= L are unmapped. Their kind counts, the counting function of
    // their degrees among themselves, and the degree of each mapped position into them.
    prefix_.resize(n1_ + 1);
    rigid1_.assign(n1_ + 1, 0);
    at_least1_.assign(static_cast<size_t>(n1_ + 1) * (top_degree_ + 1), 0);
    cross1_.assign(static_cast<size_t>(n1_ + 1) * std::max(n1_, 1), 0);
    for (int level = 0; level <= n1_; ++level) {
      Bits<W> rest;
      for (int p = 0; p < n1_; ++p) (p < level ? prefix_[level] : rest).Set(p);
      int* at_least = &at_least1_[static_cast<size_t>(level) * (top_degree_ + 1)];
      for (int p = level; p < n1_; ++p) {
        if (kind1_[p] == NodeKind::kRigid) ++rigid1_[level];
        ++at_least[Bits<W>::CountAnd(a1_[p], rest)];
      }
      for (int t = top_degree_ - 1; t >= 0; --t) at_least[t] += at_least[t + 1];
      for (int j = 0; j < level; ++j) {
        cross1_[static_cast<size_t>(level) * n1_ + j] = Bits<W>::CountAnd(a1_[j], rest);
      }
    }
    b_.resize(n2_);
    map_.assign(n1_, -1);
    rigid2_ = static_cast<int>(std::count(kind2_.begin(), kind2_.end(), NodeKind::kRigid));
    degree2_.resize(n2_);
    cross2_.resize(n1_);
    at_least2_.resize(top_degree_ + 1);
    drop_.assign(top_degree_ + 1, 0);
    touched_.reserve(top_degree_ + 1);
  }

  int64_t expanded() const { return expanded_; }

  // The optimum if it is below `upper_bound` (the cost of a known edit path), else
  // upper_bound. Stops as soon as `lower_bound` is reached.
  int BranchAndBound(int upper_bound, int lower_bound) {
    best_ = upper_bound;
    target_ = lower_bound;
    done_ = best_ <= target_;
    if (n1_ == 0) return std::min(best_, n2_ + CountEdges2());
    children_.resize(n1_);
    for (auto& c : children_) c.reserve(n2_ + 1);
    if (!done_) Dfs(0, 0);
    return best_;
  }

  // Beam search of width `width` >= 1: the cost of the best complete mapping it reaches, or
  // `bound` (the cost of a known edit path) when that is lower. States with g + h >= bound
  // cannot lead below it and do not take a place in the beam. When a path below `bound` is
  // found, `mapping` receives it (the g2 node of each g1 node, -1: deleted), else it is empty.
  int Beam(int width, int bound, std::vector<int32_t>& mapping) {
    mapping.clear();
    if (n1_ == 0) return std::min(bound, n2_ + CountEdges2());
    std::vector<Saved> beam(1), next;
    Save(beam[0], 0);
    std::vector<Candidate> candidates;
    for (int i = 0; i < n1_; ++i) {
      candidates.clear();
      for (int s = 0; s < static_cast<int>(beam.size()); ++s) {
        Load(beam[s]);
        ++expanded_;
        Expand(i, beam[s].g, bound, s, candidates);
      }
      if (candidates.empty()) return bound;
      if (i + 1 == n1_) {
        const Candidate* best = nullptr;
        for (const Candidate& c : candidates) {
          if (best == nullptr || c.f < best->f) best = &c;
        }
        Load(beam[best->parent]);
        mapping.assign(n1_, -1);
        for (int p = 0; p < i; ++p) mapping[order_[p]] = map_[p];
        mapping[order_[i]] = best->target;
        return best->f;
      }
      // Candidates are generated in a fixed order, so (f, index) is a deterministic ranking.
      const size_t keep = std::min(candidates.size(), static_cast<size_t>(width));
      for (size_t k = 0; k < candidates.size(); ++k) candidates[k].rank = static_cast<int>(k);
      std::partial_sort(candidates.begin(), candidates.begin() + keep, candidates.end(),
                        [](const Candidate& x, const Candidate& y) {
                          return x.f != y.f ? x.f < y.f : x.rank < y.rank;
                        });
      next.resize(keep);
      for (size_t k = 0; k < keep; ++k) {
        const Candidate& c = candidates[k];
        Load(beam[c.parent]);
        Apply(i, c.target);
        Save(next[k], c.g);
      }
      beam.swap(next);
    }
    return bound;
  }

 private:
  struct Candidate {
    int f;       // g + h
    int g;       // cost of the mapping so far
    int target;  // node of g2, or -1 for deletion
    int parent;  // beam slot expanded (beam search only)
    int rank = 0;
  };

  struct Saved {
    std::vector<int32_t> map;
    std::vector<Bits<W>> b;
    Bits<W> used2, mapped1, deleted1;
    int rigid2 = 0;
    int g = 0;
  };

  // Breadth-first from a node of largest degree, always taking the unprocessed node with the
  // most processed neighbours (then larger degree, then smaller index): edges are then costed
  // as early as possible, which tightens g.
  static std::vector<int32_t> ProcessingOrder(const Graph& g) {
    const int n = g.num_nodes();
    std::vector<int> degree(n, 0);
    for (const auto& [u, v] : g.edges) {
      ++degree[u];
      ++degree[v];
    }
    std::vector<std::vector<int32_t>> neighbors(n);
    for (const auto& [u, v] : g.edges) {
      neighbors[u].push_back(v);
      neighbors[v].push_back(u);
    }
    std::vector<int32_t> order;
    std::vector<int> links(n, 0);
    std::vector<char> done(n, 0);
    for (int step = 0; step < n; ++step) {
      int pick = -1;
      for (int v = 0; v < n; ++v) {
        if (done[v]) continue;
        if (pick < 0 || links[v] > links[pick] ||
            (links[v] == links[pick] && degree[v] > degree[pick])) {
          pick = v;
        }
      }
      done[pick] = 1;
      order.push_back(pick);
      for (int w : neighbors[pick]) ++links[w];
    }
    return order;
  }

  int CountEdges2() const {
    int twice = 0;
    for (const auto& row : a2_) twice += row.Count();
    return twice / 2;
  }

  // Cost of mapping position i (all positions < i processed) to g2 node v, or deleting it.
  int StepCost(int i, int v) const {
    if (v < 0) return 1 + Bits<W>::CountAnd(a1_[i], prefix_[i]);
    const Bits<W> to_mapped = a1_[i] & mapped1_;
    return SubstitutionCost(kind1_[i], kind2_[v], kind_cost_) + (to_mapped ^ b_[v]).Count() +
           Bits<W>::CountAnd(a1_[i], deleted1_);
  }

  // Appends the children of the current state at level i whose f = g + h is below `bound`, in
  // the fixed order: g2 nodes ascending, then deletion. h is the node bound, plus half the L1
  // distance of the sorted degree sequences inside the unmapped parts (as the sum over t >= 1
  // of |A1(t) - A2(t)|, A(t) = #{unmapped nodes of degree >= t among unmapped}), plus per
  // processed position |its degree into g1's unmapped part - its image's into g2's|. Both sums
  // are formed once per expansion; a child that uses v changes only the terms that v's unused
  // neighbours and v's own degree touch, so a child costs O(deg v), not O(n).
  void Expand(int i, int g, int bound, int parent, std::vector<Candidate>& out) {
    const Bits<W> rest2 = all2_.AndNot(used2_);
    const int r2 = rest2.Count();
    std::fill(at_least2_.begin(), at_least2_.end(), 0);
    rest2.ForEach([&](int x) {
      degree2_[x] = Bits<W>::CountAnd(a2_[x], rest2);
      ++at_least2_[degree2_[x]];
    });
    for (int t = top_degree_ - 1; t >= 0; --t) at_least2_[t] += at_least2_[t + 1];
    const int level = i + 1, r1 = n1_ - level;
    const int* at_least1 = &at_least1_[static_cast<size_t>(level) * (top_degree_ + 1)];
    const int* cross1 = &cross1_[static_cast<size_t>(level) * n1_];
    int within = 0, cross = 0;
    for (int t = 1; t <= top_degree_; ++t) within += std::abs(at_least1[t] - at_least2_[t]);
    for (int j = 0; j < i; ++j) {
      cross2_[j] = map_[j] >= 0 ? Bits<W>::CountAnd(a2_[map_[j]], rest2) : 0;
      cross += std::abs(cross1[j] - cross2_[j]);
    }
    // Change of one within term when A2(t) drops by `drop`.
    auto within_change = [&](int t, int drop) {
      return std::abs(at_least1[t] - at_least2_[t] + drop) - std::abs(at_least1[t] - at_least2_[t]);
    };
    rest2.ForEach([&](int v) {
      const int gc = g + StepCost(i, v);
      const int rigid2 = rigid2_ - (kind2_[v] == NodeKind::kRigid ? 1 : 0);
      int f = gc + NodeBound(r1, rigid1_[level], r2 - 1, rigid2, kind_cost_);
      if (f >= bound) return;
      // b_[v] holds the processed positions whose image is adjacent to v: exactly those whose
      // image loses an unused neighbour.
      int child_cross = cross + std::abs(cross1[i] - degree2_[v]);
      b_[v].ForEach([&](int j) {
        child_cross += std::abs(cross1[j] - cross2_[j] + 1) - std::abs(cross1[j] - cross2_[j]);
      });
      f += child_cross;
      if (f >= bound) return;
      // Without v, A2(t) drops by one for t <= deg(v), and by one more at t = deg(x) for each
      // unused neighbour x (whose degree falls from deg(x) to deg(x) - 1).
      const int dv = degree2_[v];
      touched_.clear();
      (a2_[v] & rest2).ForEach([&](int x) {
        if (drop_[degree2_[x]]++ == 0 && degree2_[x] > dv) touched_.push_back(degree2_[x]);
      });
      int child_within = within;
      for (int t = 1; t <= dv; ++t) {
        child_within += within_change(t, drop_[t] + 1);
        drop_[t] = 0;
      }
      for (int t : touched_) {
        child_within += within_change(t, drop_[t]);
        drop_[t] = 0;
      }
      f += (child_within + 1) / 2;
      if (f < bound) out.push_back({f, gc, v, parent});
    });
    const int gc = g + StepCost(i, -1);
    const int f = gc + NodeBound(r1, rigid1_[level], r2, rigid2_, kind_cost_) + cross + cross1[i] +
                  (within + 1) / 2;
    if (f < bound) out.push_back({f, gc, -1, parent});
  }

  void Apply(int i, int v) {
    map_[i] = v;
    if (v < 0) {
      deleted1_.Set(i);
      return;
    }
    mapped1_.Set(i);
    used2_.Set(v);
    if (kind2_[v] == NodeKind::kRigid) --rigid2_;
    a2_[v].ForEach([&](int x) { b_[x].Set(i); });
  }

  void Undo(int i, int v) {
    map_[i] = -1;
    if (v < 0) {
      deleted1_.Clear(i);
      return;
    }
    mapped1_.Clear(i);
    used2_.Clear(v);
    if (kind2_[v] == NodeKind::kRigid) ++rigid2_;
    a2_[v].ForEach([&](int x) { b_[x].Clear(i); });
  }

  void Dfs(int i, int g) {
    ++expanded_;
    std::vector<Candidate>& kids = children_[i];
    kids.clear();
    Expand(i, g, best_, 0, kids);
    // Insertion sort: stable, allocation-free, and the lists are short (<= n2 + 1).
    for (size_t k = 1; k < kids.size(); ++k) {
      const Candidate kid = kids[k];
      size_t slot = k;
      for (; slot > 0 && kids[slot - 1].f > kid.f; --slot) kids[slot] = kids[slot - 1];
      kids[slot] = kid;
    }
    for (const Candidate& kid : kids) {
      if (kid.f >= best_) break;
      if (i + 1 == n1_) {
        // h is exact at a leaf (it is the insertion cost of the rest of g2), and kids are
        // sorted, so this is the best leaf here.
        best_ = kid.f;
        done_ = best_ <= target_;
        break;
      }
      Apply(i, kid.target);
      Dfs(i + 1, kid.g);
      Undo(i, kid.target);
      if (done_) return;
    }
  }

  void Save(Saved& s, int g) const {
    s.map = map_;
    s.b = b_;
    s.used2 = used2_;
    s.mapped1 = mapped1_;
    s.deleted1 = deleted1_;
    s.rigid2 = rigid2_;
    s.g = g;
  }

  void Load(const Saved& s) {
    map_ = s.map;
    b_ = s.b;
    used2_ = s.used2;
    mapped1_ = s.mapped1;
    deleted1_ = s.deleted1;
    rigid2_ = s.rigid2;
  }

  const int n1_, n2_;
  const bool kind_cost_;
  // order_[p] = the node of g1 at position (level) p.
  std::vector<int32_t> order_;
  int top_degree_ = 0;
  // g1 relabelled by processing position; g2 as given.
  std::vector<Bits<W>> a1_, a2_;
  std::vector<NodeKind> kind1_, kind2_;
  Bits<W> all2_;
  std::vector<Bits<W>> prefix_;
  std::vector<int> rigid1_, at_least1_, cross1_;
  // Current partial mapping: image of each processed position (-1 deleted), used g2 nodes,
  // mapped and deleted positions, and per g2 node x the mapped positions whose image is
  // adjacent to x (so edge agreement is one xor and popcount).
  std::vector<int32_t> map_;
  Bits<W> used2_, mapped1_, deleted1_;
  std::vector<Bits<W>> b_;
  int rigid2_ = 0;
  // Scratch of Expand: degrees inside g2's unused part, each processed image's degree into it,
  // the counting function A2 of the former, and one child's drops of A2 (all zero between
  // children) with the degrees above deg(v) at which it has some.
  std::vector<int> degree2_, cross2_, at_least2_, drop_, touched_;
  std::vector<std::vector<Candidate>> children_;
  int best_ = 0, target_ = 0;
  bool done_ = false;
  int64_t expanded_ = 0;
};

struct SearchOutcome {
  int distance;
  int64_t expanded;
};

template <int W>
SearchOutcome RunSearch(const GraphInfo& ia, const GraphInfo& ib, const GedOptions& options,
                        GedMode mode, int upper_bound, int lower_bound) {
  const Graph& a = ia.g;
  const Graph& b = ib.g;
  if (mode == GedMode::kExact) {
    // The optimum is symmetric, so one direction suffices. Mapping the smaller graph's nodes
    // (fewer levels, deletions rarely worth exploring) measured 2-3x faster on 8-12 nodes.
    const bool a_first = a.num_nodes() <= b.num_nodes();
    EditSearch<W> search(a_first ? a : b, a_first ? b : a, options.node_kind_cost);
    const int d = search.BranchAndBound(upper_bound, lower_bound);
    return {d, search.expanded()};
  }
  const int width = std::max(1, options.beam_width);
  EditSearch<W> ab(a, b, options.node_kind_cost);
  EditSearch<W> ba(b, a, options.node_kind_cost);
  // Both directions get the same bound (itself symmetric), so that d(a, b) == d(b, a). Each
  // beam's path is then refined by the greedy swaps of the bipartite bound.
  std::vector<int32_t> mapping;
  int d = upper_bound;
  if (const int ab_cost = ab.Beam(width, upper_bound, mapping); !mapping.empty()) {
    d = std::min(d, ImproveBySwaps(ia, ib, options.node_kind_cost, mapping, ab_cost));
  }
  if (const int ba_cost = ba.Beam(width, upper_bound, mapping); !mapping.empty()) {
    d = std::min(d, ImproveBySwaps(ib, ia, options.node_kind_cost, mapping, ba_cost));
  }
  return {d, ab.expanded() + ba.expanded()};
}

}  // namespace

GedResult GraphEditDistance(const Graph& a, const Graph& b, const GedOptions& options) {
  const int largest = std::max(a.num_nodes(), b.num_nodes());
  GedMode mode = options.mode;
  if (mode == GedMode::kAuto) {
    mode = largest <= options.exact_max_nodes ? GedMode::kExact : GedMode::kBeam;
  }
  if (largest > kMaxSearchNodes) mode = GedMode::kBipartite;
  GedResult result;
  result.mode = mode;
  // Equal labelled graphs (isomorphic ones, once the cache has relabelled them canonically)
  // are at distance 0 in every mode, which the approximations alone need not find.
  if (a.edges == b.edges && a.num_nodes() == b.num_nodes() &&
      (!options.node_kind_cost || a.kinds == b.kinds)) {
    return result;
  }
  const GraphInfo ia(a), ib(b);
  const int lower_bound = RootLowerBound(ia, ib, options.node_kind_cost);
  // Branch and bound starts without an incumbent: its first depth-first descent (children by
  // g + h) is itself a greedy edit path, and on 3-12 node graphs seeding it with the bipartite
  // bound cost more time than the pruning saved (tests/bench/ged_bench.cc). The beam takes the
  // bipartite cost as its bound (pruning about half its states) and the best of the three
  // swap-refined paths: on the key-frame graphs that beats quadrupling the width alone.
  int upper_bound = std::numeric_limits<int>::max();
  if (mode != GedMode::kExact) {
    upper_bound = std::min(BipartiteUpperBound(ia, ib, options.node_kind_cost),
                           BipartiteUpperBound(ib, ia, options.node_kind_cost));
  }
  if (upper_bound > lower_bound && mode != GedMode::kBipartite) {
    SearchOutcome outcome;
    if (largest <= 64) {
      outcome = RunSearch<1>(ia, ib, options, mode, upper_bound, lower_bound);
    } else if (largest <= 128) {
      outcome = RunSearch<2>(ia, ib, options, mode, upper_bound, lower_bound);
    } else if (largest <= 256) {
      outcome = RunSearch<4>(ia, ib, options, mode, upper_bound, lower_bound);
    } else {
      outcome = RunSearch<8>(ia, ib, options, mode, upper_bound, lower_bound);
    }
    upper_bound = outcome.distance;
    result.nodes_expanded = outcome.expanded;
  }
  const bool proven = mode == GedMode::kExact || upper_bound == lower_bound;
  result.distance = upper_bound;
  result.exact = proven;
  result.lower_bound = proven ? upper_bound : lower_bound;
  return result;
}

std::string CanonicalForm(const Graph& g, bool with_kinds) {
  return CanonicalizeGraph(g, with_kinds).form;
}

struct GedCache::State {
  // Each canonical form is stored once and named by its index; a distance is keyed by the two
  // indices, smaller first. Keying pairs by the joined forms instead cost 900 MB for the 407 000
  // pairs of the thesis analysis' key-frame graphs (ged_bench --matrix).
  absl::Mutex mu;
  absl::flat_hash_map<std::string, uint32_t> class_ids ABSL_GUARDED_BY(mu);
  absl::flat_hash_map<uint64_t, double> distances ABSL_GUARDED_BY(mu);
  std::atomic<int64_t> hits{0};
  std::atomic<int64_t> misses{0};

  static constexpr uint32_t kUnknown = std::numeric_limits<uint32_t>::max();

  uint32_t FindClass(const std::string& form) const ABSL_SHARED_LOCKS_REQUIRED(mu) {
    auto it = class_ids.find(form);
    return it == class_ids.end() ? kUnknown : it->second;
  }
  uint32_t InternClass(const std::string& form) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu) {
    return class_ids.try_emplace(form, static_cast<uint32_t>(class_ids.size())).first->second;
  }
};

namespace {

uint64_t PairKey(uint32_t x, uint32_t y) {
  if (x > y) std::swap(x, y);
  return (uint64_t{x} << 32) | y;
}

// The distance between the canonical relabellings, arguments ordered by form, so that the value
// depends on the two classes only.
double ClassDistance(const Graph& a, const CanonicalLabelling& ca, const Graph& b,
                     const CanonicalLabelling& cb, const GedOptions& options) {
  const Graph pa = PermuteGraph(a, ca.order);
  const Graph pb = PermuteGraph(b, cb.order);
  return ca.form <= cb.form ? GraphEditDistance(pa, pb, options).distance
                            : GraphEditDistance(pb, pa, options).distance;
}

}  // namespace

GedCache::GedCache(GedOptions options) : options_(options), state_(new State) {}

GedCache::~GedCache() { delete state_; }

int64_t GedCache::hits() const { return state_->hits.load(); }

int64_t GedCache::misses() const { return state_->misses.load(); }

int64_t GedCache::size() const {
  absl::ReaderMutexLock lock(&state_->mu);
  return static_cast<int64_t>(state_->distances.size());
}

double GedCache::Distance(const Graph& a, const Graph& b) {
  const CanonicalLabelling ca = CanonicalizeGraph(a, options_.node_kind_cost);
  const CanonicalLabelling cb = CanonicalizeGraph(b, options_.node_kind_cost);
  {
    absl::ReaderMutexLock lock(&state_->mu);
    const uint32_t x = state_->FindClass(ca.form), y = state_->FindClass(cb.form);
    if (x != State::kUnknown && y != State::kUnknown) {
      auto it = state_->distances.find(PairKey(x, y));
      if (it != state_->distances.end()) {
        ++state_->hits;
        return it->second;
      }
    }
  }
  const double d = ClassDistance(a, ca, b, cb, options_);
  ++state_->misses;
  absl::MutexLock lock(&state_->mu);
  const uint64_t key = PairKey(state_->InternClass(ca.form), state_->InternClass(cb.form));
  return state_->distances.try_emplace(key, d).first->second;
}

Eigen::MatrixXd GedCache::Matrix(absl::Span<const Graph> a, absl::Span<const Graph> b) {
  const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
  const bool kinds = options_.node_kind_cost;
  std::vector<CanonicalLabelling> ca(na), cb(nb);
#pragma omp parallel for schedule(dynamic, 4)
  for (int i = 0; i < na + nb; ++i) {
    if (i < na) {
      ca[i] = CanonicalizeGraph(a[i], kinds);
    } else {
      cb[i - na] = CanonicalizeGraph(b[i - na], kinds);
    }
  }
  // Distinct classes per side (first occurrence represents), then distinct unordered pairs.
  auto distinct = [](const std::vector<CanonicalLabelling>& c, std::vector<int>& class_of,
                     std::vector<int>& representative) {
    std::unordered_map<std::string, int> index;
    class_of.resize(c.size());
    for (size_t i = 0; i < c.size(); ++i) {
      auto [it, inserted] = index.try_emplace(c[i].form, static_cast<int>(representative.size()));
      if (inserted) representative.push_back(static_cast<int>(i));
      class_of[i] = it->second;
    }
  };
  std::vector<int> class_a, rep_a, class_b, rep_b;
  distinct(ca, class_a, rep_a);
  distinct(cb, class_b, rep_b);
  const int ka = static_cast<int>(rep_a.size()), kb = static_cast<int>(rep_b.size());
  std::vector<double> class_distance(static_cast<size_t>(ka) * kb, -1);
  // Every class of this call gets its id now, so that its pairs are keyed by ids throughout.
  std::vector<uint32_t> id_a(ka), id_b(kb);
  {
    absl::MutexLock lock(&state_->mu);
    for (int x = 0; x < ka; ++x) id_a[x] = state_->InternClass(ca[rep_a[x]].form);
    for (int y = 0; y < kb; ++y) id_b[y] = state_->InternClass(cb[rep_b[y]].form);
  }
  struct Job {
    int x, y;  // class indices
    uint64_t key;
  };
  std::vector<Job> jobs;
  {
    absl::flat_hash_map<uint64_t, int> first_job;
    absl::ReaderMutexLock lock(&state_->mu);
    for (int x = 0; x < ka; ++x) {
      for (int y = 0; y < kb; ++y) {
        const uint64_t key = PairKey(id_a[x], id_b[y]);
        auto it = state_->distances.find(key);
        if (it != state_->distances.end()) {
          class_distance[static_cast<size_t>(x) * kb + y] = it->second;
        } else if (first_job.try_emplace(key, static_cast<int>(jobs.size())).second) {
          jobs.push_back({x, y, key});
        }
      }
    }
  }
  std::vector<double> computed(jobs.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < static_cast<int>(jobs.size()); ++k) {
    const int i = rep_a[jobs[k].x], j = rep_b[jobs[k].y];
    computed[k] = ClassDistance(a[i], ca[i], b[j], cb[j], options_);
  }
  {
    absl::MutexLock lock(&state_->mu);
    for (size_t k = 0; k < jobs.size(); ++k)
      state_->distances.try_emplace(jobs[k].key, computed[k]);
    // Pairs repeated in swapped order inside this call were deduplicated into one job.
    for (int x = 0; x < ka; ++x) {
      for (int y = 0; y < kb; ++y) {
        double& d = class_distance[static_cast<size_t>(x) * kb + y];
        if (d < 0) d = state_->distances.at(PairKey(id_a[x], id_b[y]));
      }
    }
  }
  state_->misses += static_cast<int64_t>(jobs.size());
  state_->hits += static_cast<int64_t>(na) * nb - static_cast<int64_t>(jobs.size());
  Eigen::MatrixXd out(na, nb);
  for (int i = 0; i < na; ++i) {
    for (int j = 0; j < nb; ++j) {
      out(i, j) = class_distance[static_cast<size_t>(class_a[i]) * kb + class_b[j]];
    }
  }
  return out;
}

}  // namespace gallop
