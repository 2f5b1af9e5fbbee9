// Key frames and the evolving graph (SPEC.md section 3, thesis section 5.3.2): at frame p each
// active segment is one 'deformed' node; the remaining triangles split into connected components,
// each a 'rigid' node; an edge joins nodes holding adjacent triangles. Key frames are frame 0 and
// every frame whose set of active segments differs from the previous frame's.
#ifndef GALLOP_CORE_EVOLVING_GRAPH_H_
#define GALLOP_CORE_EVOLVING_GRAPH_H_

#include <cstdint>
#include <vector>

#include "core/graph.h"
#include "core/mesh_topology.h"
#include "core/spatiotemporal_segmentation.h"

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
  // Extension, off by default (0 = the SPEC). Key frames standing for fewer than this fraction
  // of the M frames are absorbed, shortest first (ties: earliest), into the key frame before
  // them (the first one into the one after it), like the theta2 merging of temporal segments.
  // Two segment events one frame apart make a one-frame state that a lower frame rate does not
  // sample at all (and the first frame, whose previous-pose strain is 0 by definition, always
  // reads 'all rigid'); a length relative to M keeps the key frames of one motion alike at any
  // frame rate. In [0, 1].
  double min_key_frame_fraction = 0;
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

#endif  // GALLOP_CORE_EVOLVING_GRAPH_H_
