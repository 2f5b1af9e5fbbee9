// Individualisation-refinement canonical labelling. Every choice the search makes (refinement
// ranks, target cell, the least leaf code) depends only on the coloured graph, never on node
// numbers, so isomorphic inputs explore isomorphic trees and pick leaves with equal codes; a
// code lists the whole adjacency matrix, so non-isomorphic inputs cannot share one. Pruning
// skips only children that an automorphism fixing the current prefix maps onto an explored
// child, whose subtrees hold the same codes.
#include "core/similarity/graph_canonical.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <numeric>

namespace gallop {
namespace {

// Automorphisms kept for orbit pruning; more only slow the orbit computation down.
constexpr size_t kMaxAutomorphisms = 64;

int Find(std::vector<int32_t>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

void Unite(std::vector<int32_t>& parent, int a, int b) {
  a = Find(parent, a);
  b = Find(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

class CanonicalSearch {
 public:
  CanonicalSearch(const Graph& g, bool with_kinds, int64_t max_tree_nodes)
      : g_(g),
        n_(g.num_nodes()),
        with_kinds_(with_kinds),
        words_((n_ + 63) / 64),
        max_tree_nodes_(max_tree_nodes) {
    offsets_.assign(n_ + 1, 0);
    for (const auto& [u, v] : g.edges) {
      ++offsets_[u + 1];
      ++offsets_[v + 1];
    }
    std::partial_sum(offsets_.begin(), offsets_.end(), offsets_.begin());
    neighbors_.resize(offsets_[n_]);
    std::vector<int32_t> fill(offsets_.begin(), offsets_.end() - 1);
    adjacency_.assign(static_cast<size_t>(n_) * words_, 0);
    for (const auto& [u, v] : g.edges) {
      neighbors_[fill[u]++] = v;
      neighbors_[fill[v]++] = u;
      adjacency_[static_cast<size_t>(u) * words_ + v / 64] |= uint64_t{1} << (v % 64);
      adjacency_[static_cast<size_t>(v) * words_ + u / 64] |= uint64_t{1} << (u % 64);
    }
    neighbor_colors_.resize(neighbors_.size());
    vertex_order_.resize(n_);
    ComputeTwins();
  }

  CanonicalLabelling Run() {
    std::vector<int32_t> colors(n_);
    int num_colors = InitialColors(colors);
    num_colors = Refine(colors, num_colors);
    Visit(colors, num_colors);
    CanonicalLabelling result;
    if (exhausted_) {
      result.canonical = false;
      result.order.resize(n_);
      std::iota(result.order.begin(), result.order.end(), 0);
      LeafCode(result.order, code_);
      result.form = Encode(result.order, code_, /*labelled=*/true);
    } else {
      result.order = best_order_;
      result.form = Encode(best_order_, best_code_, /*labelled=*/false);
    }
    return result;
  }

 private:
  bool Adjacent(int u, int v) const {
    return (adjacency_[static_cast<size_t>(u) * words_ + v / 64] >> (v % 64)) & 1;
  }

  int Degree(int v) const { return offsets_[v + 1] - offsets_[v]; }

  int Kind(int v) const { return with_kinds_ ? static_cast<int>(g_.kinds[v]) : 0; }

  // Twins (equal neighbourhoods once each other is removed, and equal kinds) are swapped by an
  // automorphism that moves nothing else, so only one twin per cell needs exploring. Open and
  // closed twin relations cannot chain into each other, so their union is an equivalence.
  void ComputeTwins() {
    twin_class_.resize(n_);
    std::iota(twin_class_.begin(), twin_class_.end(), 0);
    for (int u = 0; u < n_; ++u) {
      for (int v = u + 1; v < n_; ++v) {
        if (Degree(u) != Degree(v) || Kind(u) != Kind(v)) continue;
        bool twins = true;
        for (int w = 0; w < words_ && twins; ++w) {
          uint64_t ru = adjacency_[static_cast<size_t>(u) * words_ + w];
          uint64_t rv = adjacency_[static_cast<size_t>(v) * words_ + w];
          if (w == v / 64) ru &= ~(uint64_t{1} << (v % 64));
          if (w == u / 64) rv &= ~(uint64_t{1} << (u % 64));
          twins = ru == rv;
        }
        if (twins) Unite(twin_class_, u, v);
      }
    }
    for (int v = 0; v < n_; ++v) twin_class_[v] = Find(twin_class_, v);
  }

  // Dense ranks of (kind, degree).
  int InitialColors(std::vector<int32_t>& colors) {
    std::iota(vertex_order_.begin(), vertex_order_.end(), 0);
    auto key = [&](int v) { return std::pair(Kind(v), Degree(v)); };
    std::stable_sort(vertex_order_.begin(), vertex_order_.end(),
                     [&](int a, int b) { return key(a) < key(b); });
    int rank = -1;
    for (int i = 0; i < n_; ++i) {
      const int v = vertex_order_[i];
      if (i == 0 || key(vertex_order_[i - 1]) != key(v)) ++rank;
      colors[v] = rank;
    }
    return rank + 1;
  }

  // Colour refinement (1-dimensional Weisfeiler-Leman) to the coarsest equitable partition
  // finer than `colors`. New ranks sort by (old colour, sorted neighbour colours), so cells only
  // split and keep their relative order; singleton cells are never re-sorted. Returns the
  // number of colours.
  int Refine(std::vector<int32_t>& colors, int num_colors) {
    cell_start_.resize(n_ + 1);
    scratch_colors_.resize(n_);
    while (num_colors < n_) {
      // Vertices grouped by colour (counting sort, ascending vertex within a cell).
      std::fill(cell_start_.begin(), cell_start_.begin() + num_colors + 1, 0);
      for (int v = 0; v < n_; ++v) ++cell_start_[colors[v] + 1];
      for (int c = 0; c < num_colors; ++c) cell_start_[c + 1] += cell_start_[c];
      for (int v = 0; v < n_; ++v) vertex_order_[cell_start_[colors[v]]++] = v;
      for (int c = num_colors; c > 0; --c) cell_start_[c] = cell_start_[c - 1];
      cell_start_[0] = 0;
      auto less = [&](int a, int b) {
        return std::lexicographical_compare(
            neighbor_colors_.begin() + offsets_[a], neighbor_colors_.begin() + offsets_[a + 1],
            neighbor_colors_.begin() + offsets_[b], neighbor_colors_.begin() + offsets_[b + 1]);
      };
      int rank = -1;
      for (int c = 0; c < num_colors; ++c) {
        const auto first = vertex_order_.begin() + cell_start_[c];
        const auto last = vertex_order_.begin() + cell_start_[c + 1];
        if (last - first > 1) {
          for (auto it = first; it != last; ++it) {
            const int v = *it;
            for (int k = offsets_[v]; k < offsets_[v + 1]; ++k) {
              neighbor_colors_[k] = colors[neighbors_[k]];
            }
            std::sort(neighbor_colors_.begin() + offsets_[v],
                      neighbor_colors_.begin() + offsets_[v + 1]);
          }
          std::sort(first, last, less);
        }
        for (auto it = first; it != last; ++it) {
          if (it == first || less(*(it - 1), *it)) ++rank;
          scratch_colors_[*it] = rank;
        }
      }
      if (rank + 1 == num_colors) break;
      colors.swap(scratch_colors_);
      num_colors = rank + 1;
    }
    return num_colors;
  }

  // Bit b of the upper triangle (row-major over positions p < q) goes to word b / 64, most
  // significant bit first, so comparing words compares the bit strings.
  void LeafCode(const std::vector<int32_t>& order, std::vector<uint64_t>& code) const {
    const size_t bits = static_cast<size_t>(n_) * (n_ - 1) / 2;
    code.assign((bits + 63) / 64, 0);
    size_t b = 0;
    for (int p = 0; p < n_; ++p) {
      for (int q = p + 1; q < n_; ++q, ++b) {
        if (Adjacent(order[p], order[q])) code[b / 64] |= uint64_t{1} << (63 - b % 64);
      }
    }
  }

  std::string Encode(const std::vector<int32_t>& order, const std::vector<uint64_t>& code,
                     bool labelled) const {
    std::string s;
    if (labelled) s.push_back('L');
    s.append(std::to_string(n_));
    s.push_back(':');
    if (with_kinds_) {
      for (int p = 0; p < n_; ++p) s += g_.kinds[order[p]] == NodeKind::kRigid ? 'r' : 'd';
    }
    s += ':';
    const size_t bits = static_cast<size_t>(n_) * (n_ - 1) / 2;
    static constexpr char kHex[] = "0123456789abcdef";
    for (size_t nibble = 0; nibble * 4 < bits; ++nibble) {
      const uint64_t word = code[nibble / 16];
      s += kHex[(word >> (60 - 4 * (nibble % 16))) & 15];
    }
    return s;
  }

  void Leaf(const std::vector<int32_t>& colors) {
    leaf_order_.resize(n_);
    for (int v = 0; v < n_; ++v) leaf_order_[colors[v]] = v;
    LeafCode(leaf_order_, code_);
    if (!have_best_ || code_ < best_code_) {
      have_best_ = true;
      best_code_ = code_;
      best_order_ = leaf_order_;
      best_path_ = prefix_;
    } else if (code_ == best_code_) {
      // Equal codes: position p of one leaf maps onto position p of the other. This gamma fixes
      // the common prefix of the two paths and maps the best leaf's branch below it onto this
      // one, which was explored in full before this branch began, so this branch holds no new
      // code: jump back to the common ancestor (McKay's first-leaf pruning, from the best leaf).
      if (automorphisms_.size() < kMaxAutomorphisms) {
        std::vector<int32_t> gamma(n_);
        for (int p = 0; p < n_; ++p) gamma[best_order_[p]] = leaf_order_[p];
        automorphisms_.push_back(std::move(gamma));
      }
      size_t common = 0;
      while (common < prefix_.size() && common < best_path_.size() &&
             prefix_[common] == best_path_[common]) {
        ++common;
      }
      jump_to_depth_ = static_cast<int>(common);
    }
  }

  // Orbits of the group generated by the stored automorphisms that fix the prefix pointwise.
  void ComputeOrbits(std::vector<int32_t>& parent) const {
    parent.resize(n_);
    std::iota(parent.begin(), parent.end(), 0);
    for (const auto& gamma : automorphisms_) {
      bool fixes_prefix = true;
      for (int x : prefix_) fixes_prefix = fixes_prefix && gamma[x] == x;
      if (!fixes_prefix) continue;
      for (int v = 0; v < n_; ++v) Unite(parent, v, gamma[v]);
    }
  }

  void Visit(const std::vector<int32_t>& colors, int num_colors) {
    if (++visited_ > max_tree_nodes_) {
      exhausted_ = true;
      return;
    }
    if (num_colors == n_) {
      Leaf(colors);
      return;
    }
    std::vector<int32_t> cell_size(num_colors, 0);
    for (int v = 0; v < n_; ++v) ++cell_size[colors[v]];
    int target = -1;
    for (int c = 0; c < num_colors; ++c) {
      if (cell_size[c] >= 2) {
        target = c;
        break;
      }
    }
    std::vector<int32_t> explored;
    std::vector<int32_t> orbit_parent;
    size_t orbits_from = static_cast<size_t>(-1);
    std::vector<int32_t> child(n_);
    for (int y = 0; y < n_ && !exhausted_; ++y) {
      if (colors[y] != target) continue;
      bool pruned = false;
      for (int e : explored) pruned = pruned || twin_class_[e] == twin_class_[y];
      if (!pruned && !explored.empty() && !automorphisms_.empty()) {
        if (orbits_from != automorphisms_.size()) {
          ComputeOrbits(orbit_parent);
          orbits_from = automorphisms_.size();
        }
        for (int e : explored) pruned = pruned || Find(orbit_parent, e) == Find(orbit_parent, y);
      }
      if (pruned) continue;
      explored.push_back(y);
      // Individualise y: it keeps the cell's colour, the rest of its cell and every later cell
      // move up by one.
      for (int v = 0; v < n_; ++v) {
        child[v] = colors[v] + (colors[v] > target || (colors[v] == target && v != y) ? 1 : 0);
      }
      const int child_colors = Refine(child, num_colors + 1);
      prefix_.push_back(y);
      Visit(child, child_colors);
      prefix_.pop_back();
      if (jump_to_depth_ >= 0) {
        if (static_cast<int>(prefix_.size()) > jump_to_depth_) return;
        jump_to_depth_ = -1;
      }
    }
  }

  const Graph& g_;
  const int n_;
  const bool with_kinds_;
  const int words_;
  const int64_t max_tree_nodes_;
  std::vector<int32_t> offsets_, neighbors_;
  std::vector<uint64_t> adjacency_;
  std::vector<int32_t> twin_class_;
  std::vector<int32_t> neighbor_colors_, vertex_order_, scratch_colors_, leaf_order_, cell_start_;
  std::vector<uint64_t> code_;
  bool have_best_ = false;
  std::vector<uint64_t> best_code_;
  std::vector<int32_t> best_order_;
  // Individualised vertices on the path to the best leaf.
  std::vector<int32_t> best_path_;
  // Depth to return to after an equal leaf, or -1.
  int jump_to_depth_ = -1;
  std::vector<std::vector<int32_t>> automorphisms_;
  std::vector<int32_t> prefix_;
  int64_t visited_ = 0;
  bool exhausted_ = false;
};

}  // namespace

CanonicalLabelling CanonicalizeGraph(const Graph& g, bool with_kinds, int64_t max_tree_nodes) {
  return CanonicalSearch(g, with_kinds, max_tree_nodes).Run();
}

Graph PermuteGraph(const Graph& g, absl::Span<const int32_t> order) {
  const int n = g.num_nodes();
  assert(static_cast<int>(order.size()) == n);
  std::vector<int32_t> position(n, -1);
  Graph out;
  out.kinds.resize(n);
  const bool has_sizes = static_cast<int>(g.sizes.size()) == n;
  if (has_sizes) out.sizes.resize(n);
  for (int p = 0; p < n; ++p) {
    assert(order[p] >= 0 && order[p] < n && position[order[p]] < 0);
    position[order[p]] = p;
    out.kinds[p] = g.kinds[order[p]];
    if (has_sizes) out.sizes[p] = g.sizes[order[p]];
  }
  out.edges.reserve(g.edges.size());
  for (const auto& [u, v] : g.edges) {
    out.edges.emplace_back(std::min(position[u], position[v]), std::max(position[u], position[v]));
  }
  std::sort(out.edges.begin(), out.edges.end());
  return out;
}

}  // namespace gallop
