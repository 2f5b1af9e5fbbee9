// Spatio-temporal segmentation, docs/method.md#spatio-temporal-segmentation (thesis section 5.3.1,
// Algorithm 5-1 and Figure 5-6). Union-find over the M x N voxel grid replaces the thesis' region
// growing: spatial unions run per frame in parallel (each frame owns its slice of the forest),
// temporal unions follow in frame order. Roots are always the smallest voxel index of their set, so
// one ascending pass turns the forest into component ids numbered by first voxel. Total O(M N
// alpha) plus the rectangle merging, O(F log F) per round for F footprint entries.
#include "core/analysis/spatiotemporal_segmentation.h"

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

// The size and frame span of each connected component, indexed by component id (components
// numbered by first voxel).
struct Components {
  std::vector<int64_t> voxels;
  std::vector<int> first_frame;
  std::vector<int> last_frame;
};

// Marks the voxels of the M x N field `shat` at or above `low` as candidates and unions the
// candidates adjacent within each frame (frames in parallel, each in its own slice of the
// forest). Writes every entry of `label`: -1 for a rigid voxel, else its union-find parent.
// Returns the number of candidates.
int64_t ConnectWithinFrames(const float* shat, int m, int n, const TriangleAdjacency& adjacency,
                            double low, int32_t* label) {
  std::vector<int64_t> frame_deformed(static_cast<size_t>(m), 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int p = 0; p < m; ++p) {
    const int32_t base = p * n;
    int64_t deformed = 0;
    for (int i = 0; i < n; ++i) {
      const bool d = double{shat[base + i]} >= low;
      label[base + i] = d ? base + i : -1;
      deformed += d;
    }
    frame_deformed[static_cast<size_t>(p)] = deformed;
    for (int i = 0; i < n; ++i) {
      if (label[base + i] < 0) continue;
      for (int32_t j : adjacency.of(i)) {
        if (j > i && label[base + j] >= 0) Union(label, base + i, base + j);
      }
    }
  }
  int64_t candidates = 0;
  for (int64_t d : frame_deformed) candidates += d;
  return candidates;
}

// Unions the candidates of one triangle in frames p - 1 and p, in frame order, for every p in
// [1, M) not in `cut_frames`.
void ConnectAcrossFrames(int m, int n, absl::Span<const int> cut_frames, int32_t* label) {
  std::vector<uint8_t> cut(static_cast<size_t>(m), 0);
  for (int p : cut_frames) {
    if (p >= 1 && p < m) cut[p] = 1;
  }
  for (int p = 1; p < m; ++p) {
    if (cut[p]) continue;
    const int32_t base = p * n;
    for (int i = 0; i < n; ++i) {
      if (label[base + i] >= 0 && label[base - n + i] >= 0) {
        Union(label, base + i, base - n + i);
      }
    }
  }
}

// Replaces each union-find parent in `label` with the component id of its voxel, components
// numbered by first voxel, and returns the size and frame span of each. One ascending pass
// suffices: a voxel's parent is smaller than it and already holds its component id.
Components NumberComponents(int m, int n, int32_t* label) {
  Components components;
  std::vector<int64_t>& voxels = components.voxels;
  std::vector<int>& first_frame = components.first_frame;
  std::vector<int>& last_frame = components.last_frame;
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
  return components;
}

// Hysteresis: components without a voxel at `tau_s` are rigid after all. Unlabels them and
// renumbers the strong ones in order (which keeps the numbering by first voxel). Returns the
// voxels unlabelled.
int64_t DropWeakComponents(const float* shat, int32_t num_voxels, double tau_s, int32_t* label,
                           Components* components) {
  const std::vector<int64_t>& voxels = components->voxels;
  std::vector<uint8_t> strong(voxels.size(), 0);
  for (int32_t v = 0; v < num_voxels; ++v) {
    if (label[v] >= 0 && double{shat[v]} >= tau_s) strong[label[v]] = 1;
  }
  std::vector<int32_t> renumber(voxels.size(), -1);
  Components kept;
  int64_t dropped = 0;
  for (size_t c = 0; c < voxels.size(); ++c) {
    if (!strong[c]) {
      dropped += voxels[c];
      continue;
    }
    renumber[c] = static_cast<int32_t>(kept.voxels.size());
    kept.voxels.push_back(voxels[c]);
    kept.first_frame.push_back(components->first_frame[c]);
    kept.last_frame.push_back(components->last_frame[c]);
  }
  for (int32_t v = 0; v < num_voxels; ++v) {
    if (label[v] >= 0) label[v] = renumber[label[v]];
  }
  *components = std::move(kept);
  return dropped;
}

// The number of triangles each of `num_components` components covers at some frame: a
// triangle-major scan counts each component once per triangle.
std::vector<int32_t> FootprintSizes(int m, int n, const int32_t* label, int num_components) {
  std::vector<int32_t> footprint(static_cast<size_t>(num_components), 0);
  std::vector<int32_t> seen(static_cast<size_t>(num_components), -1);
  for (int i = 0; i < n; ++i) {
    for (int p = 0; p < m; ++p) {
      const int32_t c = label[static_cast<size_t>(p) * n + i];
      if (c < 0 || seen[c] == i) continue;
      seen[c] = i;
      ++footprint[c];
    }
  }
  return footprint;
}

// The components with at least `min_voxels` voxels and `min_footprint` footprint triangles as
// rectangles without triangles yet, numbered in component order; `rect_of` gets each
// component's rectangle or -1. Counts the others in `result`'s dropped_components and
// dropped_voxels.
std::vector<Rectangle> KeepComponents(int m, int n, const int32_t* label,
                                      const Components& components, int64_t min_voxels,
                                      int64_t min_footprint, std::vector<int32_t>* rect_of,
                                      SpatioTemporalSegmentation* result) {
  const int num_components = static_cast<int>(components.voxels.size());
  const std::vector<int32_t> footprint =
      min_footprint > 0 ? FootprintSizes(m, n, label, num_components)
                        : std::vector<int32_t>(static_cast<size_t>(num_components), 0);
  rect_of->assign(static_cast<size_t>(num_components), -1);
  std::vector<Rectangle> rects;
  for (int c = 0; c < num_components; ++c) {
    if (components.voxels[c] < min_voxels || footprint[c] < min_footprint) {
      ++result->dropped_components;
      result->dropped_voxels += components.voxels[c];
      continue;
    }
    (*rect_of)[c] = static_cast<int32_t>(rects.size());
    Rectangle r;
    r.first_frame = components.first_frame[c];
    r.last_frame = components.last_frame[c];
    r.voxels = components.voxels[c];
    rects.push_back(std::move(r));
  }
  return rects;
}

// Sets each rectangle's triangles (ascending) to the footprint of its component. One
// triangle-major scan collects (rectangle, triangle) pairs, seen[r] deduping frames;
// distributing them in scan order keeps each list ascending. `max_pairs` bounds the pairs
// (reserved up front).
void CollectFootprints(int m, int n, const int32_t* label, const std::vector<int32_t>& rect_of,
                       int64_t max_pairs, std::vector<Rectangle>* rects) {
  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(static_cast<size_t>(max_pairs));
  std::vector<int32_t> seen(rects->size(), -1);
  std::vector<int32_t> footprint_size(rects->size(), 0);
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
  for (size_t r = 0; r < rects->size(); ++r) (*rects)[r].triangles.reserve(footprint_size[r]);
  for (const auto& [r, i] : pairs) (*rects)[r].triangles.push_back(i);
}

// Fills holes of at most `max_hole` triangles in the footprints (none when max_hole < 1) and
// merges overlapping rectangles. Filling can make footprints overlap and merging can enclose new
// holes, so the two alternate until a merge round finds nothing (which leaves no two rectangles
// sharing a voxel). Counts into `result`'s filled_triangles and merge_rounds.
void FillHolesAndMerge(const TriangleAdjacency& adjacency, int n, int max_hole,
                       std::vector<Rectangle>* rects, SpatioTemporalSegmentation* result) {
  std::optional<HoleFiller> filler;
  if (max_hole >= 1) filler.emplace(adjacency, max_hole);
  while (true) {
    if (filler) {
      for (Rectangle& r : *rects) result->filled_triangles += filler->Fill(&r.triangles);
    }
    if (!MergeOverlapping(n, rects)) break;
    ++result->merge_rounds;
  }
}

// The rectangles as segments, ordered by (first_frame, smallest triangle).
std::vector<SpatioTemporalSegment> SortedSegments(std::vector<Rectangle> rects) {
  std::sort(rects.begin(), rects.end(), [](const Rectangle& a, const Rectangle& b) {
    return std::make_tuple(a.first_frame, a.triangles.front()) <
           std::make_tuple(b.first_frame, b.triangles.front());
  });
  std::vector<SpatioTemporalSegment> segments;
  segments.reserve(rects.size());
  for (Rectangle& r : rects) {
    SpatioTemporalSegment s;
    s.triangles = std::move(r.triangles);
    s.first_frame = r.first_frame;
    s.last_frame = r.last_frame;
    s.deformed_voxels = r.voxels;
    segments.push_back(std::move(s));
  }
  return segments;
}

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
  // Left uninitialised: ConnectWithinFrames writes every entry.
  std::unique_ptr<int32_t[]> label(new int32_t[static_cast<size_t>(m) * n]);
  const float* shat = strain.normalized.data();
  // Candidates reach the low threshold; without hysteresis it is tau_s and every candidate is
  // strong.
  const bool hysteresis = options.hysteresis_ratio < 1;
  const double low = hysteresis ? options.hysteresis_ratio * options.tau_s : options.tau_s;
  result.deformed_voxels = ConnectWithinFrames(shat, m, n, adjacency, low, label.get());
  ConnectAcrossFrames(m, n, cut_frames, label.get());
  Components components = NumberComponents(m, n, label.get());
  if (hysteresis) {
    result.deformed_voxels -=
        DropWeakComponents(shat, m * n, options.tau_s, label.get(), &components);
  }
  result.num_components = static_cast<int>(components.voxels.size());

  const int64_t min_voxels = std::max<int64_t>(
      options.min_segment_voxels,
      static_cast<int64_t>(std::ceil(options.min_segment_fraction * static_cast<double>(m) * n)));
  const int64_t min_footprint =
      static_cast<int64_t>(std::ceil(options.min_footprint_fraction * static_cast<double>(n)));
  std::vector<int32_t> rect_of;
  std::vector<Rectangle> rects =
      KeepComponents(m, n, label.get(), components, min_voxels, min_footprint, &rect_of, &result);
  result.voxel_component.resize(static_cast<size_t>(m) * n);
  for (int32_t v = 0; v < m * n; ++v) {
    result.voxel_component[v] = label[v] >= 0 ? rect_of[label[v]] : -1;
  }
  result.component_spans.reserve(rects.size());
  for (const Rectangle& r : rects) result.component_spans.emplace_back(r.first_frame, r.last_frame);
  // At most one footprint entry per deformed voxel.
  CollectFootprints(m, n, label.get(), rect_of, result.deformed_voxels, &rects);

  const int max_hole = static_cast<int>(std::floor(options.fill_holes_fraction * n));
  FillHolesAndMerge(adjacency, n, max_hole, &rects, &result);
  result.segments = SortedSegments(std::move(rects));
  result.component_voxels = std::move(components.voxels);
  return result;
}

}  // namespace gallop
