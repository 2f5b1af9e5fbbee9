// Spatio-temporal segmentation, docs/method.md#spatio-temporal-segmentation (thesis section 5.3.1,
// Algorithm 5-1 and Figure 5-6). Union-find over the M x N voxel grid replaces the thesis' region
// growing: spatial unions run per frame in parallel (each frame owns its slice of the forest),
// temporal unions follow in frame order. Roots are always the smallest voxel index of their set, so
// one ascending pass turns the forest into component ids numbered by first voxel. Total O(M N
// alpha) plus the rectangle merging, O(F log F) per round for F footprint entries.
#include "core/spatiotemporal_segmentation.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

namespace gallop {
namespace {

// Path halving; parent[x] <= x everywhere, with equality exactly at roots.
inline int32_t Find(int32_t* parent, int32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

// Links the larger root under the smaller, which keeps every root the minimum of its set.
inline void Union(int32_t* parent, int32_t a, int32_t b) {
  a = Find(parent, a);
  b = Find(parent, b);
  if (a < b) {
    parent[b] = a;
  } else if (b < a) {
    parent[a] = b;
  }
}

struct Rectangle {
  std::vector<int32_t> triangles;  // ascending
  int first_frame = 0;
  int last_frame = 0;
  int64_t voxels = 0;
};

// One round: unions every pair of rectangles sharing a voxel (a common triangle and intersecting
// spans) and returns the merged list, ordered by smallest member. Returns false when nothing
// overlapped.
bool MergeOverlapping(int num_triangles, std::vector<Rectangle>* rects) {
  const int k = static_cast<int>(rects->size());
  std::vector<int32_t> offsets(static_cast<size_t>(num_triangles) + 1, 0);
  for (const Rectangle& r : *rects) {
    for (int32_t t : r.triangles) ++offsets[t + 1];
  }
  for (int t = 0; t < num_triangles; ++t) offsets[t + 1] += offsets[t];
  std::vector<int32_t> members(static_cast<size_t>(offsets[num_triangles]));
  {
    std::vector<int32_t> fill(offsets.begin(), offsets.end() - 1);
    for (int32_t s = 0; s < k; ++s) {
      for (int32_t t : (*rects)[s].triangles) members[fill[t]++] = s;
    }
  }

  std::vector<int32_t> parent(static_cast<size_t>(k));
  std::iota(parent.begin(), parent.end(), 0);
  bool merged = false;
  std::vector<std::pair<int, int32_t>> by_start;  // (first_frame, rectangle)
  for (int t = 0; t < num_triangles; ++t) {
    const int32_t begin = offsets[t], end = offsets[t + 1];
    if (end - begin < 2) continue;
    by_start.clear();
    for (int32_t x = begin; x < end; ++x) {
      by_start.emplace_back((*rects)[members[x]].first_frame, members[x]);
    }
    std::sort(by_start.begin(), by_start.end());
    // Sweep: a rectangle whose start is within the running group's reach overlaps the group
    // (this yields the components of the interval-overlap graph on this triangle).
    int32_t head = by_start[0].second;
    int reach = (*rects)[head].last_frame;
    for (size_t x = 1; x < by_start.size(); ++x) {
      const int32_t s = by_start[x].second;
      if (by_start[x].first <= reach) {
        if (Find(parent.data(), s) != Find(parent.data(), head)) {
          Union(parent.data(), s, head);
          merged = true;
        }
        reach = std::max(reach, (*rects)[s].last_frame);
      } else {
        head = s;
        reach = (*rects)[s].last_frame;
      }
    }
  }
  if (!merged) return false;

  std::vector<int32_t> group(static_cast<size_t>(k), -1);
  std::vector<Rectangle> out;
  for (int32_t s = 0; s < k; ++s) {
    const int32_t root = Find(parent.data(), s);
    if (group[root] < 0) {
      group[root] = static_cast<int32_t>(out.size());
      out.push_back(std::move((*rects)[s]));
      continue;
    }
    Rectangle& into = out[group[root]];
    Rectangle& from = (*rects)[s];
    const size_t mid = into.triangles.size();
    into.triangles.insert(into.triangles.end(), from.triangles.begin(), from.triangles.end());
    std::inplace_merge(into.triangles.begin(), into.triangles.begin() + mid, into.triangles.end());
    into.triangles.erase(std::unique(into.triangles.begin(), into.triangles.end()),
                         into.triangles.end());
    into.first_frame = std::min(into.first_frame, from.first_frame);
    into.last_frame = std::max(into.last_frame, from.last_frame);
    into.voxels += from.voxels;
  }
  *rects = std::move(out);
  return true;
}

// Adds to a footprint every connected component of the other triangles with at most
// `max_hole` triangles. Stamps make each call O(B * (max_hole + 1)) for B boundary triangles with
// no clearing: a search that outgrows max_hole marks what it saw as open, and a later search that
// reaches an open triangle is open too.
class HoleFiller {
 public:
  HoleFiller(const TriangleAdjacency& adjacency, int max_hole)
      : adjacency_(adjacency),
        max_hole_(max_hole),
        stamp_(static_cast<size_t>(adjacency.num_triangles()), 0),
        kind_(static_cast<size_t>(adjacency.num_triangles()), kFootprint) {}

  // Returns how many triangles were added to `triangles` (kept ascending).
  int64_t Fill(std::vector<int32_t>* triangles) {
    ++current_;
    for (int32_t t : *triangles) Mark(t, kFootprint);
    added_.clear();
    for (int32_t t : *triangles) {
      for (int32_t u : adjacency_.of(t)) {
        if (stamp_[u] != current_) Explore(u);
      }
    }
    if (added_.empty()) return 0;
    std::sort(added_.begin(), added_.end());
    const size_t mid = triangles->size();
    triangles->insert(triangles->end(), added_.begin(), added_.end());
    std::inplace_merge(triangles->begin(), triangles->begin() + mid, triangles->end());
    return static_cast<int64_t>(added_.size());
  }

 private:
  enum Kind : uint8_t { kFootprint, kHole, kOpen };

  void Mark(int32_t t, Kind kind) {
    stamp_[t] = current_;
    kind_[t] = kind;
  }

  void Explore(int32_t seed) {
    component_.assign(1, seed);
    Mark(seed, kHole);
    bool open = false;
    for (size_t head = 0; head < component_.size() && !open; ++head) {
      for (int32_t w : adjacency_.of(component_[head])) {
        if (stamp_[w] == current_) {
          if (kind_[w] == kOpen) open = true;
          continue;
        }
        Mark(w, kHole);
        component_.push_back(w);
        if (static_cast<int>(component_.size()) > max_hole_) {
          open = true;
          break;
        }
      }
    }
    if (open) {
      for (int32_t t : component_) kind_[t] = kOpen;
    } else {
      added_.insert(added_.end(), component_.begin(), component_.end());
    }
  }

  const TriangleAdjacency& adjacency_;
  const int max_hole_;
  uint32_t current_ = 0;
  std::vector<uint32_t> stamp_;
  std::vector<uint8_t> kind_;
  std::vector<int32_t> component_;
  std::vector<int32_t> added_;
};

}  // namespace

SpatioTemporalSegmentation SegmentSpatioTemporally(const StrainField& strain,
                                                   const TriangleAdjacency& adjacency,
                                                   const SpatioTemporalOptions& options,
                                                   absl::Span<const int> cut_frames) {
  const int m = static_cast<int>(strain.normalized.rows());
  const int n = static_cast<int>(strain.normalized.cols());
  assert(adjacency.num_triangles() == n && "adjacency built from another mesh");
  assert(static_cast<int64_t>(m) * n < std::numeric_limits<int32_t>::max());
  SpatioTemporalSegmentation result;
  result.options = options;
  result.num_frames = m;
  result.num_triangles = n;

  // label[v], v = p * n + i: -1 for a rigid voxel; first the union-find forest, then the id.
  // Left uninitialised: the labelling pass writes every entry.
  std::unique_ptr<int32_t[]> label(new int32_t[static_cast<size_t>(m) * n]);
  const float* shat = strain.normalized.data();
  std::vector<int64_t> frame_deformed(static_cast<size_t>(m), 0);
  // Candidates reach the low threshold; without hysteresis it is tau_s and every candidate is
  // strong.
  const bool hysteresis = options.hysteresis_ratio < 1;
  const double low = hysteresis ? options.hysteresis_ratio * options.tau_s : options.tau_s;
#pragma omp parallel for schedule(dynamic, 1)
  for (int p = 0; p < m; ++p) {
    const int32_t base = p * n;
    int32_t* forest = label.get();
    int64_t deformed = 0;
    for (int i = 0; i < n; ++i) {
      const bool d = double{shat[base + i]} >= low;
      forest[base + i] = d ? base + i : -1;
      deformed += d;
    }
    frame_deformed[static_cast<size_t>(p)] = deformed;
    for (int i = 0; i < n; ++i) {
      if (forest[base + i] < 0) continue;
      for (int32_t j : adjacency.of(i)) {
        if (j > i && forest[base + j] >= 0) Union(forest, base + i, base + j);
      }
    }
  }
  for (int64_t d : frame_deformed) result.deformed_voxels += d;
  std::vector<uint8_t> cut(static_cast<size_t>(m), 0);
  for (int p : cut_frames) {
    if (p >= 1 && p < m) cut[p] = 1;
  }
  for (int p = 1; p < m; ++p) {
    if (cut[p]) continue;
    const int32_t base = p * n;
    for (int i = 0; i < n; ++i) {
      if (label[base + i] >= 0 && label[base - n + i] >= 0) {
        Union(label.get(), base + i, base - n + i);
      }
    }
  }

  // Ascending pass: a voxel's parent is smaller than it and already holds its component id.
  std::vector<int64_t>& voxels = result.component_voxels;
  std::vector<int> first_frame, last_frame;
  for (int32_t v = 0; v < m * n; ++v) {
    const int32_t w = label[v];
    if (w < 0) continue;
    int32_t id;
    if (w == v) {
      id = static_cast<int32_t>(voxels.size());
      voxels.push_back(0);
      first_frame.push_back(v / n);
      last_frame.push_back(v / n);
    } else {
      id = label[w];
    }
    label[v] = id;
    ++voxels[id];
    last_frame[id] = v / n;
  }
  if (hysteresis) {
    // Components without a voxel at tau_s are rigid after all: renumber the strong ones in
    // order (which keeps the numbering by first voxel) and unlabel the rest.
    std::vector<uint8_t> strong(voxels.size(), 0);
    for (int32_t v = 0; v < m * n; ++v) {
      if (label[v] >= 0 && double{shat[v]} >= options.tau_s) strong[label[v]] = 1;
    }
    std::vector<int32_t> renumber(voxels.size(), -1);
    std::vector<int64_t> kept_voxels;
    std::vector<int> kept_first, kept_last;
    for (size_t c = 0; c < voxels.size(); ++c) {
      if (!strong[c]) {
        result.deformed_voxels -= voxels[c];
        continue;
      }
      renumber[c] = static_cast<int32_t>(kept_voxels.size());
      kept_voxels.push_back(voxels[c]);
      kept_first.push_back(first_frame[c]);
      kept_last.push_back(last_frame[c]);
    }
    for (int32_t v = 0; v < m * n; ++v) {
      if (label[v] >= 0) label[v] = renumber[label[v]];
    }
    voxels = std::move(kept_voxels);
    first_frame = std::move(kept_first);
    last_frame = std::move(kept_last);
  }
  const int num_components = static_cast<int>(voxels.size());
  result.num_components = num_components;
  const int64_t min_voxels = std::max<int64_t>(
      options.min_segment_voxels,
      static_cast<int64_t>(std::ceil(options.min_segment_fraction * static_cast<double>(m) * n)));

  // Footprint sizes, for min_footprint_fraction: a triangle-major scan counts each component
  // once per triangle.
  std::vector<int32_t> footprint(static_cast<size_t>(num_components), 0);
  const int64_t min_footprint =
      static_cast<int64_t>(std::ceil(options.min_footprint_fraction * static_cast<double>(n)));
  if (min_footprint > 0) {
    std::vector<int32_t> seen(static_cast<size_t>(num_components), -1);
    for (int i = 0; i < n; ++i) {
      for (int p = 0; p < m; ++p) {
        const int32_t c = label[static_cast<size_t>(p) * n + i];
        if (c < 0 || seen[c] == i) continue;
        seen[c] = i;
        ++footprint[c];
      }
    }
  }
  // Kept components become rectangles, numbered in component order.
  std::vector<int32_t> rect_of(static_cast<size_t>(num_components), -1);
  std::vector<Rectangle> rects;
  for (int c = 0; c < num_components; ++c) {
    if (voxels[c] < min_voxels || footprint[c] < min_footprint) {
      ++result.dropped_components;
      result.dropped_voxels += voxels[c];
      continue;
    }
    rect_of[c] = static_cast<int32_t>(rects.size());
    Rectangle r;
    r.first_frame = first_frame[c];
    r.last_frame = last_frame[c];
    r.voxels = voxels[c];
    rects.push_back(std::move(r));
  }
  result.voxel_component.resize(static_cast<size_t>(m) * n);
  for (int32_t v = 0; v < m * n; ++v) {
    result.voxel_component[v] = label[v] >= 0 ? rect_of[label[v]] : -1;
  }
  result.component_spans.reserve(rects.size());
  for (const Rectangle& r : rects) result.component_spans.emplace_back(r.first_frame, r.last_frame);
  // Footprints: one triangle-major scan collects (rectangle, triangle) pairs, seen[r] deduping
  // frames; distributing them in scan order keeps each list ascending.
  {
    std::vector<std::pair<int32_t, int32_t>> pairs;
    pairs.reserve(static_cast<size_t>(result.deformed_voxels));  // at most one per voxel
    std::vector<int32_t> seen(rects.size(), -1);
    std::vector<int32_t> footprint_size(rects.size(), 0);
    for (int i = 0; i < n; ++i) {
      for (int p = 0; p < m; ++p) {
        const int32_t c = label[static_cast<size_t>(p) * n + i];
        if (c < 0) continue;
        const int32_t r = rect_of[c];
        if (r < 0 || seen[r] == i) continue;
        seen[r] = i;
        pairs.emplace_back(r, i);
        ++footprint_size[r];
      }
    }
    for (size_t r = 0; r < rects.size(); ++r) rects[r].triangles.reserve(footprint_size[r]);
    for (const auto& [r, i] : pairs) rects[r].triangles.push_back(i);
  }

  const int max_hole = static_cast<int>(std::floor(options.fill_holes_fraction * n));
  std::optional<HoleFiller> filler;
  if (max_hole >= 1) filler.emplace(adjacency, max_hole);
  // Filling can make footprints overlap and merging can enclose new holes, so alternate until a
  // merge round finds nothing (which leaves no two rectangles sharing a voxel).
  while (true) {
    if (filler) {
      for (Rectangle& r : rects) result.filled_triangles += filler->Fill(&r.triangles);
    }
    if (!MergeOverlapping(n, &rects)) break;
    ++result.merge_rounds;
  }

  std::sort(rects.begin(), rects.end(), [](const Rectangle& a, const Rectangle& b) {
    return std::make_tuple(a.first_frame, a.triangles.front()) <
           std::make_tuple(b.first_frame, b.triangles.front());
  });
  result.segments.reserve(rects.size());
  for (Rectangle& r : rects) {
    SpatioTemporalSegment s;
    s.triangles = std::move(r.triangles);
    s.first_frame = r.first_frame;
    s.last_frame = r.last_frame;
    s.deformed_voxels = r.voxels;
    result.segments.push_back(std::move(s));
  }
  return result;
}

}  // namespace gallop
