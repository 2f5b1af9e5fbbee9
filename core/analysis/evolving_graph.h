// Key frames and the evolving graph (docs/method.md#evolving-graph, thesis section 5.3.2): at frame
// p each active segment is one 'deformed' node; the remaining triangles split into connected
// components, each a 'rigid' node; an edge joins nodes holding adjacent triangles. Key frames are
// frame 0 and every frame whose set of active segments differs from the previous frame's. Options:
// absorbing short key frames (O(K^2) for K key frames), and footprints local to each key frame (one
// pass over the voxels of each key frame plus a union-find over its triangles, O(M N + K N)).
#ifndef GALLOP_CORE_ANALYSIS_EVOLVING_GRAPH_H_
#define GALLOP_CORE_ANALYSIS_EVOLVING_GRAPH_H_

#include <cstdint>
#include <vector>

#include "core/analysis/spatiotemporal_segmentation.h"
#include "core/graph.h"
#include "core/mesh_topology.h"

namespace gallop {

struct KeyFrame {
  // The subsequence [first_frame, last_frame] this key frame's graph stands for.
  int first_frame = 0;
  int last_frame = 0;
  // Indices into SpatioTemporalSegmentation::segments active at first_frame (at the first
  // frame of the absorbed next key frame when min_key_frame_fraction merged key frame 0 into
  // it), ascending.
  std::vector<int32_t> active_segments;
  // Nodes: deformed ones first (in active_segments order), then rigid components ordered by
  // their smallest triangle index.
  Graph graph;
  // Node of each triangle (N entries), for colouring the key frame's spatial segmentation.
  std::vector<int32_t> node_of_triangle;
};

struct EvolvingGraphOptions {
  // Extension, off by default (0 = the thesis). Key frames standing for fewer than this fraction
  // of the M frames are absorbed, shortest first (ties: earliest), into the key frame before
  // them (the first one into the one after it), like the theta2 merging of temporal segments.
  // Two segment events one frame apart make a one-frame state that a lower frame rate does not
  // sample at all (and the first frame, whose previous-pose strain is 0 by definition, always
  // reads 'all rigid'); a length relative to M keeps the key frames of one motion alike at any
  // frame rate. In [0, 1].
  double min_key_frame_fraction = 0;
  // Extension, off by default (false = the thesis). A deformed node holds only the triangles its
  // components hold during the key frame, not the segment's footprint over its whole span: the
  // key frames are the start and end events of the kept components (before rectangles,
  // SpatioTemporalSegmentation::component_spans), and a key frame's deformed nodes are its
  // active components, joined where they share a triangle within the key frame. In the thesis
  // a footprint is the union over the whole span and overlapping rectangles merge transitively,
  // so a frame's graph depends on frames far away: cropping the clip or changing its rate then
  // changes graphs everywhere.
  bool local_footprints = false;
  // With local_footprints: rigid regions of at most this fraction of the N triangles touching a
  // deformed node join it (the local counterpart of SpatioTemporalOptions::fill_holes_fraction,
  // which shapes segment footprints). In [0, 1).
  double hole_fraction = 0;
  // Extension, off by default (false = the thesis). Consecutive key frames whose graphs are
  // isomorphic (node kinds included, graph_canonical.h) become one key frame showing the first
  // one's graph: an event that changes which segments are active without changing the graph
  // adds nothing a label sequence can see, except length, and how many such events fall between
  // two others depends on the frame rate.
  bool merge_isomorphic_key_frames = false;

  bool operator==(const EvolvingGraphOptions&) const = default;
};

struct EvolvingGraph {
  // Ascending by first_frame; together they cover [0, M) without gaps. key_frames[0] starts at 0.
  std::vector<KeyFrame> key_frames;
};

// The key frames of `segmentation` and the graph of each. `adjacency` must be built from the
// same mesh (asserted). The footprints of segments active at one frame are disjoint by
// construction of SegmentSpatioTemporally (asserted). Deterministic; thread-safe.
EvolvingGraph BuildEvolvingGraph(const SpatioTemporalSegmentation& segmentation,
                                 const TriangleAdjacency& adjacency,
                                 const EvolvingGraphOptions& options = {});

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_EVOLVING_GRAPH_H_
