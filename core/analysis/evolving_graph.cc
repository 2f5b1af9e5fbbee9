// Key frames and the evolving graph, docs/method.md#evolving-graph (thesis section 5.3.2, Figure
// 5-6(d)). The active set only changes where a segment starts (t0) or has just ended (t1 + 1), so
// the key frames are those event frames plus frame 0. Every key frame's graph is built on 'atoms':
// connected sets of triangles lying in exactly the same segment footprints. An atom is wholly
// inside a deformed node or wholly rigid at every frame, so each key frame needs only a
// union-find over the atom graph plus one O(N) pass to write node_of_triangle, instead of a
// flood fill and an edge scan over the whole mesh. Atoms cost O(N + E + F) once (E adjacency
// entries, F footprint entries); key frames run in parallel.
#include "core/analysis/evolving_graph.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "core/similarity/graph_canonical.h"

namespace gallop {
namespace {

// The triangles of the mesh grouped by footprint membership.
struct Atoms {
  std::vector<int32_t> atom_of_triangle;  // N entries
  std::vector<int32_t> size;              // triangles per atom
  // Segments whose footprint holds the atom: segments[seg_offsets[a] .. seg_offsets[a+1]).
  std::vector<int32_t> seg_offsets;
  std::vector<int32_t> segments;
  // Atom pairs (a < b) holding adjacent triangles, sorted, unique.
  std::vector<std::pair<int32_t, int32_t>> edges;
  int num_atoms() const { return static_cast<int>(size.size()); }
};

Atoms BuildAtoms(const SpatioTemporalSegmentation& segmentation,
                 const TriangleAdjacency& adjacency) {
  const int n = segmentation.num_triangles;
  const int num_segments = static_cast<int>(segmentation.segments.size());
  // Per triangle, the segments holding it, ascending (CSR).
  std::vector<int32_t> offsets(static_cast<size_t>(n) + 1, 0);
  for (const SpatioTemporalSegment& seg : segmentation.segments) {
    for (int32_t t : seg.triangles) ++offsets[t + 1];
  }
  for (int t = 0; t < n; ++t) offsets[t + 1] += offsets[t];
  std::vector<int32_t> members(static_cast<size_t>(offsets[n]));
  {
    std::vector<int32_t> fill(offsets.begin(), offsets.end() - 1);
    for (int32_t s = 0; s < num_segments; ++s) {
      for (int32_t t : segmentation.segments[s].triangles) members[fill[t]++] = s;
    }
  }
  auto same_membership = [&](int32_t t, int32_t u) {
    return std::equal(members.begin() + offsets[t], members.begin() + offsets[t + 1],
                      members.begin() + offsets[u], members.begin() + offsets[u + 1]);
  };

  Atoms atoms;
  atoms.atom_of_triangle.assign(static_cast<size_t>(n), -1);
  atoms.seg_offsets.push_back(0);
  std::vector<int32_t> stack;
  for (int seed = 0; seed < n; ++seed) {
    if (atoms.atom_of_triangle[seed] >= 0) continue;
    const int32_t id = atoms.num_atoms();
    int32_t size = 0;
    atoms.atom_of_triangle[seed] = id;
    stack.push_back(seed);
    while (!stack.empty()) {
      const int32_t t = stack.back();
      stack.pop_back();
      ++size;
      for (int32_t u : adjacency.of(t)) {
        if (atoms.atom_of_triangle[u] < 0 && same_membership(seed, u)) {
          atoms.atom_of_triangle[u] = id;
          stack.push_back(u);
        }
      }
    }
    atoms.size.push_back(size);
    atoms.segments.insert(atoms.segments.end(), members.begin() + offsets[seed],
                          members.begin() + offsets[seed + 1]);
    atoms.seg_offsets.push_back(static_cast<int32_t>(atoms.segments.size()));
  }
  for (int t = 0; t < n; ++t) {
    const int32_t a = atoms.atom_of_triangle[t];
    for (int32_t u : adjacency.of(t)) {
      const int32_t b = atoms.atom_of_triangle[u];
      if (u > t && a != b) atoms.edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(atoms.edges.begin(), atoms.edges.end());
  atoms.edges.erase(std::unique(atoms.edges.begin(), atoms.edges.end()), atoms.edges.end());
  return atoms;
}

int32_t Find(std::vector<int32_t>& parent, int32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

void BuildKeyFrameGraph(const SpatioTemporalSegmentation& segmentation, const Atoms& atoms,
                        KeyFrame* key) {
  const int num_atoms = atoms.num_atoms();
  Graph& g = key->graph;
  std::vector<int32_t> deformed_node(segmentation.segments.size(), -1);
  for (int32_t s : key->active_segments) {
    deformed_node[s] = g.num_nodes();
    g.kinds.push_back(NodeKind::kDeformed);
    g.sizes.push_back(static_cast<int32_t>(segmentation.segments[s].triangles.size()));
  }

  // node_of_atom: a deformed node, or (for now) -1 for rigid.
  std::vector<int32_t> node_of_atom(static_cast<size_t>(num_atoms), -1);
  for (int a = 0; a < num_atoms; ++a) {
    for (int32_t x = atoms.seg_offsets[a]; x < atoms.seg_offsets[a + 1]; ++x) {
      const int32_t node = deformed_node[atoms.segments[x]];
      if (node < 0) continue;
      // Two segments active at the same frame whose footprints met would share a voxel, and
      // overlapping rectangles were merged, so active footprints are disjoint.
      assert(node_of_atom[a] < 0 && "footprints of simultaneously active segments overlap");
      node_of_atom[a] = node;
    }
  }
  // Rigid nodes: components of the rigid atoms, ordered by smallest triangle. Atoms are numbered
  // by their smallest triangle, so a component's smallest atom holds its smallest triangle.
  std::vector<int32_t> parent(static_cast<size_t>(num_atoms));
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& [a, b] : atoms.edges) {
    if (node_of_atom[a] >= 0 || node_of_atom[b] >= 0) continue;
    const int32_t ra = Find(parent, a), rb = Find(parent, b);
    if (ra < rb) {
      parent[rb] = ra;
    } else if (rb < ra) {
      parent[ra] = rb;
    }
  }
  for (int a = 0; a < num_atoms; ++a) {
    if (node_of_atom[a] >= 0) continue;
    const int32_t root = Find(parent, a);
    if (root == a) {
      node_of_atom[a] = g.num_nodes();
      g.kinds.push_back(NodeKind::kRigid);
      g.sizes.push_back(0);
    } else {
      node_of_atom[a] = node_of_atom[root];  // root < a was labelled already
    }
    g.sizes[node_of_atom[a]] += atoms.size[a];
  }
  for (const auto& [a, b] : atoms.edges) {
    const int32_t u = node_of_atom[a], v = node_of_atom[b];
    if (u != v) g.edges.emplace_back(std::min(u, v), std::max(u, v));
  }
  std::sort(g.edges.begin(), g.edges.end());
  g.edges.erase(std::unique(g.edges.begin(), g.edges.end()), g.edges.end());

  const int n = segmentation.num_triangles;
  key->node_of_triangle.resize(static_cast<size_t>(n));
  for (int t = 0; t < n; ++t) key->node_of_triangle[t] = node_of_atom[atoms.atom_of_triangle[t]];
}

// The graph of one key frame under local_footprints from `group` (N entries: the deformed node
// group of each triangle, or -1 for rigid): one deformed node per group, ordered by smallest
// triangle, then the connected rigid regions, ordered by smallest triangle. Rigid regions of at
// most max_hole triangles touching a deformed node join the first such node (by triangle order)
// they touch. `parent` is scratch of N entries.
void BuildGroupGraph(std::vector<int32_t>& group, const TriangleAdjacency& adjacency, int max_hole,
                     KeyFrame* key, std::vector<int32_t>& parent) {
  const int n = adjacency.num_triangles();
  parent.resize(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int t = 0; t < n; ++t) {
    if (group[t] >= 0) continue;
    for (int32_t u : adjacency.of(t)) {
      if (u > t && group[u] < 0) {
        const int32_t a = Find(parent, t), b = Find(parent, u);
        if (a < b) {
          parent[b] = a;
        } else if (b < a) {
          parent[a] = b;
        }
      }
    }
  }
  if (max_hole > 0) {
    // Rigid region sizes and, per small region, the group it joins.
    std::vector<int32_t> size(static_cast<size_t>(n), 0);
    for (int t = 0; t < n; ++t) {
      if (group[t] < 0) ++size[Find(parent, t)];
    }
    std::vector<int32_t> joins(static_cast<size_t>(n), -1);
    for (int t = 0; t < n; ++t) {
      if (group[t] < 0) continue;
      for (int32_t u : adjacency.of(t)) {
        if (group[u] >= 0) continue;
        const int32_t r = Find(parent, u);
        if (size[r] <= max_hole && joins[r] < 0) joins[r] = group[t];
      }
    }
    for (int t = 0; t < n; ++t) {
      if (group[t] < 0 && joins[Find(parent, t)] >= 0) group[t] = joins[Find(parent, t)];
    }
  }
  // Node numbering: deformed groups by smallest triangle, then rigid roots by smallest triangle.
  Graph& g = key->graph;
  std::vector<int32_t> node_of_group;
  std::vector<int32_t> node_of_root(static_cast<size_t>(n), -1);
  for (int t = 0; t < n; ++t) {
    const int32_t x = group[t];
    if (x < 0) continue;
    if (static_cast<size_t>(x) >= node_of_group.size()) node_of_group.resize(x + 1, -1);
    if (node_of_group[x] < 0) {
      node_of_group[x] = g.num_nodes();
      g.kinds.push_back(NodeKind::kDeformed);
      g.sizes.push_back(0);
    }
  }
  for (int t = 0; t < n; ++t) {
    if (group[t] >= 0 || Find(parent, t) != t) continue;
    node_of_root[t] = g.num_nodes();
    g.kinds.push_back(NodeKind::kRigid);
    g.sizes.push_back(0);
  }
  key->node_of_triangle.resize(static_cast<size_t>(n));
  for (int t = 0; t < n; ++t) {
    const int32_t v = group[t] >= 0 ? node_of_group[group[t]] : node_of_root[Find(parent, t)];
    key->node_of_triangle[t] = v;
    ++g.sizes[v];
  }
  for (int t = 0; t < n; ++t) {
    const int32_t a = key->node_of_triangle[t];
    for (int32_t u : adjacency.of(t)) {
      const int32_t b = key->node_of_triangle[u];
      if (u > t && a != b) g.edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(g.edges.begin(), g.edges.end());
  g.edges.erase(std::unique(g.edges.begin(), g.edges.end()), g.edges.end());
}

// Key frame starts of `events` (frame 0 and every start / end + 1 of a span), after absorbing
// key frames shorter than min_key_frame_fraction * M. `shown` receives the frame whose state each
// key frame shows (its first frame, or for a first key frame absorbed into the second, the
// second's first frame).
std::vector<int> KeyFrameStarts(int m, const std::vector<std::pair<int, int>>& spans,
                                double min_key_frame_fraction, std::vector<int>* shown) {
  std::vector<int> starts = {0};
  for (const auto& [first, last] : spans) {
    starts.push_back(first);
    if (last + 1 < m) starts.push_back(last + 1);
  }
  std::sort(starts.begin(), starts.end());
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
  *shown = starts;
  const double min_length = min_key_frame_fraction * m;
  if (min_length <= 1) return starts;
  // Absorb the shortest short key frame until none is left (O(K^2) for K key frames, which are
  // at most M). Removing start k merges key frame k into k - 1; key frame 0 merges into key
  // frame 1 by dropping start 1 and showing frame starts[1], so starts[0] stays 0.
  while (starts.size() > 1) {
    size_t shortest = 0;
    int shortest_length = m + 1;
    for (size_t k = 0; k < starts.size(); ++k) {
      const int end = k + 1 < starts.size() ? starts[k + 1] : m;
      if (end - starts[k] < shortest_length) {
        shortest_length = end - starts[k];
        shortest = k;
      }
    }
    if (shortest_length >= min_length) break;
    if (shortest == 0) {
      (*shown)[0] = (*shown)[1];
      shortest = 1;
    }
    starts.erase(starts.begin() + static_cast<std::ptrdiff_t>(shortest));
    shown->erase(shown->begin() + static_cast<std::ptrdiff_t>(shortest));
  }
  return starts;
}

EvolvingGraph BuildLocalEvolvingGraph(const SpatioTemporalSegmentation& segmentation,
                                      const TriangleAdjacency& adjacency,
                                      const EvolvingGraphOptions& options) {
  const int m = segmentation.num_frames;
  const int n = segmentation.num_triangles;
  assert(segmentation.voxel_component.size() == static_cast<size_t>(m) * n &&
         "local footprints need the voxel components");
  const std::vector<std::pair<int, int>>& spans = segmentation.component_spans;
  std::vector<int> shown;
  const std::vector<int> starts = KeyFrameStarts(m, spans, options.min_key_frame_fraction, &shown);
  const int max_hole = static_cast<int>(std::floor(options.hole_fraction * n));
  EvolvingGraph result;
  result.key_frames.resize(starts.size());
  const int num_keys = static_cast<int>(starts.size());
#pragma omp parallel
  {
    std::vector<int32_t> group(static_cast<size_t>(n)), parent, merged;
#pragma omp for schedule(dynamic, 1)
    for (int k = 0; k < num_keys; ++k) {
      KeyFrame& key = result.key_frames[k];
      key.first_frame = starts[k];
      key.last_frame = k + 1 < num_keys ? starts[k + 1] - 1 : m - 1;
      // The components active at the shown frame, and each one's triangles over the key
      // frame's frames. A triangle two of them hold joins them into one group.
      const int f = shown[k];
      merged.assign(spans.size(), -1);
      for (size_t c = 0; c < spans.size(); ++c) {
        if (spans[c].first <= f && f <= spans[c].second) merged[c] = static_cast<int32_t>(c);
      }
      auto root = [&merged](int32_t c) {
        while (merged[c] != c) c = merged[c] = merged[merged[c]];
        return c;
      };
      std::fill(group.begin(), group.end(), -1);
      const int lo = std::min(f, key.first_frame), hi = std::max(f, key.last_frame);
      for (int p = lo; p <= hi; ++p) {
        const int32_t* row = segmentation.voxel_component.data() + static_cast<size_t>(p) * n;
        for (int t = 0; t < n; ++t) {
          const int32_t c = row[t];
          if (c < 0 || merged[c] < 0) continue;
          if (group[t] < 0) {
            group[t] = c;
          } else {
            const int32_t a = root(group[t]), b = root(c);
            if (a != b) merged[std::max(a, b)] = std::min(a, b);
          }
        }
      }
      for (int t = 0; t < n; ++t) {
        if (group[t] >= 0) group[t] = root(group[t]);
      }
      for (size_t c = 0; c < spans.size(); ++c) {
        if (spans[c].first <= f && f <= spans[c].second) {
          key.active_segments.push_back(static_cast<int32_t>(c));
        }
      }
      BuildGroupGraph(group, adjacency, max_hole, &key, parent);
    }
  }
  return result;
}

// Merges runs of consecutive key frames with isomorphic graphs into their first key frame.
void MergeIsomorphicKeyFrames(EvolvingGraph* graph) {
  std::vector<KeyFrame>& keys = graph->key_frames;
  if (keys.size() < 2) return;
  std::vector<std::string> forms(keys.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < static_cast<int>(keys.size()); ++k) {
    forms[k] = CanonicalizeGraph(keys[k].graph, /*with_kinds=*/true).form;
  }
  size_t out = 0;
  for (size_t k = 1; k < keys.size(); ++k) {
    if (forms[k] == forms[out]) {
      keys[out].last_frame = keys[k].last_frame;
      continue;
    }
    ++out;
    if (out != k) {
      keys[out] = std::move(keys[k]);
      forms[out] = std::move(forms[k]);
    }
  }
  keys.resize(out + 1);
}

}  // namespace

EvolvingGraph BuildEvolvingGraph(const SpatioTemporalSegmentation& segmentation,
                                 const TriangleAdjacency& adjacency,
                                 const EvolvingGraphOptions& options) {
  assert(adjacency.num_triangles() == segmentation.num_triangles &&
         "adjacency built from another mesh");
  if (options.local_footprints) {
    EvolvingGraph result = BuildLocalEvolvingGraph(segmentation, adjacency, options);
    if (options.merge_isomorphic_key_frames) MergeIsomorphicKeyFrames(&result);
    return result;
  }
  const int m = segmentation.num_frames;
  std::vector<std::pair<int, int>> spans;
  spans.reserve(segmentation.segments.size());
  for (const SpatioTemporalSegment& seg : segmentation.segments) {
    spans.emplace_back(seg.first_frame, seg.last_frame);
  }
  std::vector<int> shown;
  const std::vector<int> starts = KeyFrameStarts(m, spans, options.min_key_frame_fraction, &shown);

  EvolvingGraph result;
  result.key_frames.resize(starts.size());
  for (size_t k = 0; k < starts.size(); ++k) {
    KeyFrame& key = result.key_frames[k];
    key.first_frame = starts[k];
    key.last_frame = k + 1 < starts.size() ? starts[k + 1] - 1 : m - 1;
    for (size_t s = 0; s < segmentation.segments.size(); ++s) {
      const SpatioTemporalSegment& seg = segmentation.segments[s];
      if (seg.first_frame <= shown[k] && shown[k] <= seg.last_frame) {
        key.active_segments.push_back(static_cast<int32_t>(s));
      }
    }
  }
  const Atoms atoms = BuildAtoms(segmentation, adjacency);
  const int num_keys = static_cast<int>(result.key_frames.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < num_keys; ++k) {
    BuildKeyFrameGraph(segmentation, atoms, &result.key_frames[k]);
  }
  if (options.merge_isomorphic_key_frames) MergeIsomorphicKeyFrames(&result);
  return result;
}

}  // namespace gallop
