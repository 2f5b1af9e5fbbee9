#include "core/analysis/evolving_graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/analysis/spatiotemporal_segmentation.h"
#include "core/analysis/strain.h"
#include "core/mesh_topology.h"
#include "core/synthetic/tube.h"

namespace gallop {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

TriangleAdjacency Strip(int n) {
  TriangleMatrix t(n, 3);
  for (int i = 0; i < n; ++i) t.row(i) << i, i + 1, i + 2;
  return BuildTriangleAdjacency(t);
}

SpatioTemporalSegment Segment(std::vector<int32_t> triangles, int first, int last) {
  SpatioTemporalSegment s;
  s.triangles = std::move(triangles);
  s.first_frame = first;
  s.last_frame = last;
  return s;
}

SpatioTemporalSegmentation Segmentation(int frames, int triangles,
                                        std::vector<SpatioTemporalSegment> segments) {
  SpatioTemporalSegmentation s;
  s.num_frames = frames;
  s.num_triangles = triangles;
  s.segments = std::move(segments);
  return s;
}

// The node kinds along `g` read from its lowest-numbered end, as "RDR"; "" when `g` is not a
// simple path (connected, n - 1 edges, degrees <= 2).
std::string PathKinds(const Graph& g) {
  const int n = g.num_nodes();
  if (n == 0 || g.num_edges() != n - 1) return "";
  std::vector<std::vector<int>> next(n);
  for (const auto& [u, v] : g.edges) {
    next[u].push_back(v);
    next[v].push_back(u);
  }
  int start = -1;
  for (int u = 0; u < n; ++u) {
    if (next[u].size() > 2) return "";
    if (next[u].size() <= 1 && start < 0) start = u;
  }
  std::string kinds;
  for (int prev = -1, u = start; u >= 0;) {
    kinds += g.kinds[u] == NodeKind::kDeformed ? 'D' : 'R';
    int step = -1;
    for (int w : next[u]) {
      if (w != prev) step = w;
    }
    prev = u;
    u = step;
  }
  return static_cast<int>(kinds.size()) == n ? kinds : "";
}

TEST(EvolvingGraphTest, KeyFramesAreFrameZeroAndEveryChangeOfTheActiveSet) {
  const EvolvingGraph eg = BuildEvolvingGraph(
      Segmentation(12, 20, {Segment({2, 3}, 2, 4), Segment({8, 9}, 3, 6), Segment({15}, 8, 9)}),
      Strip(20));
  std::vector<std::pair<int, int>> ranges;
  std::vector<std::vector<int32_t>> active;
  for (const KeyFrame& k : eg.key_frames) {
    ranges.emplace_back(k.first_frame, k.last_frame);
    active.push_back(k.active_segments);
  }
  EXPECT_THAT(ranges,
              ElementsAre(std::pair(0, 1), std::pair(2, 2), std::pair(3, 4), std::pair(5, 6),
                          std::pair(7, 7), std::pair(8, 9), std::pair(10, 11)));
  EXPECT_THAT(active, ElementsAre(IsEmpty(), ElementsAre(0), ElementsAre(0, 1), ElementsAre(1),
                                  IsEmpty(), ElementsAre(2), IsEmpty()));
}

TEST(EvolvingGraphTest, SegmentSpanningEverythingGivesOneKeyFrame) {
  const EvolvingGraph eg =
      BuildEvolvingGraph(Segmentation(5, 6, {Segment({0, 1, 2, 3, 4, 5}, 0, 4)}), Strip(6));
  ASSERT_EQ(eg.key_frames.size(), 1u);
  EXPECT_EQ(eg.key_frames[0].last_frame, 4);
  EXPECT_THAT(eg.key_frames[0].graph.kinds, ElementsAre(NodeKind::kDeformed));
  EXPECT_THAT(eg.key_frames[0].graph.edges, IsEmpty());
}

TEST(EvolvingGraphTest, DeformedMiddleOfAStripGivesRigidDeformedRigidPath) {
  const EvolvingGraph eg =
      BuildEvolvingGraph(Segmentation(3, 10, {Segment({4, 5}, 1, 1)}), Strip(10));
  ASSERT_EQ(eg.key_frames.size(), 3u);
  const KeyFrame& still = eg.key_frames[0];
  EXPECT_THAT(still.graph.kinds, ElementsAre(NodeKind::kRigid));
  EXPECT_THAT(still.graph.sizes, ElementsAre(10));
  EXPECT_THAT(still.node_of_triangle, ::testing::Each(0));

  const KeyFrame& bent = eg.key_frames[1];
  // Deformed nodes first, then rigid components by smallest triangle.
  EXPECT_THAT(bent.graph.kinds,
              ElementsAre(NodeKind::kDeformed, NodeKind::kRigid, NodeKind::kRigid));
  EXPECT_THAT(bent.graph.sizes, ElementsAre(2, 4, 4));
  EXPECT_THAT(bent.graph.edges, ElementsAre(std::pair(0, 1), std::pair(0, 2)));
  EXPECT_THAT(bent.node_of_triangle, ElementsAre(1, 1, 1, 1, 0, 0, 2, 2, 2, 2));
  EXPECT_EQ(PathKinds(bent.graph), "RDR");
}

TEST(EvolvingGraphTest, TwoActiveSegmentsAreSeparateDeformedNodes) {
  const EvolvingGraph eg = BuildEvolvingGraph(
      Segmentation(2, 9, {Segment({2}, 0, 1), Segment({3, 4}, 0, 1), Segment({7}, 0, 1)}),
      Strip(9));
  ASSERT_EQ(eg.key_frames.size(), 1u);
  const Graph& g = eg.key_frames[0].graph;
  EXPECT_THAT(g.kinds, ElementsAre(NodeKind::kDeformed, NodeKind::kDeformed, NodeKind::kDeformed,
                                   NodeKind::kRigid, NodeKind::kRigid, NodeKind::kRigid));
  EXPECT_THAT(g.sizes, ElementsAre(1, 2, 1, 2, 2, 1));
  // 0,1 | 2 | 3,4 | 5,6 | 7 | 8  ->  R3 - D0 - D1 - R4 - D2 - R5
  EXPECT_THAT(g.edges, ElementsAre(std::pair(0, 1), std::pair(0, 3), std::pair(1, 4),
                                   std::pair(2, 4), std::pair(2, 5)));
  EXPECT_EQ(PathKinds(g), "RDDRDR");
}

// Runs the thesis' strain and spatio-temporal segmentation on `mesh` (previous-pose strain, default
// normalization and tau_s).
EvolvingGraph Analyse(const DeformingMesh& mesh, const SpatioTemporalOptions& options,
                      TriangleAdjacency* adjacency_out = nullptr) {
  StrainOptions strain_options;
  strain_options.reference = ReferencePose::kPrevious;
  const StrainField strain = ComputeStrain(mesh, strain_options);
  TriangleAdjacency adjacency = BuildTriangleAdjacency(mesh.triangles());
  EvolvingGraph eg =
      BuildEvolvingGraph(SegmentSpatioTemporally(strain, adjacency, options), adjacency);
  if (adjacency_out != nullptr) *adjacency_out = std::move(adjacency);
  return eg;
}

std::vector<std::pair<int, int>> Ranges(const EvolvingGraph& eg) {
  std::vector<std::pair<int, int>> ranges;
  for (const KeyFrame& k : eg.key_frames) ranges.emplace_back(k.first_frame, k.last_frame);
  return ranges;
}

std::vector<std::string> Paths(const EvolvingGraph& eg) {
  std::vector<std::string> paths;
  for (const KeyFrame& k : eg.key_frames) paths.push_back(PathKinds(k.graph));
  return paths;
}

TEST(EvolvingGraphTest, Figure520BendingTubeGivesRigidThenPathTwiceWithFilledFootprints) {
  // Still (0-10), bend (10-25), hold (25-35), unbend (35-50), rest. Previous-pose strain is
  // non-zero from the first frame that differs from its predecessor.
  SpatioTemporalOptions options;
  options.fill_holes_fraction = 0.01;
  const EvolvingGraph eg = Analyse(synthetic::Figure520Tube(), options);
  EXPECT_THAT(Ranges(eg), ElementsAre(std::pair(0, 10), std::pair(11, 25), std::pair(26, 35),
                                      std::pair(36, 50), std::pair(51, 59)));
  EXPECT_THAT(Paths(eg), ElementsAre("R", "RDR", "R", "RDR", "R"));
  // The two rigid ends of the bent tube are the same size (the joint is in the middle).
  const Graph& bent = eg.key_frames[1].graph;
  EXPECT_EQ(bent.sizes[1], bent.sizes[2]);
}

TEST(EvolvingGraphTest, Figure520LiteralPipelineLeavesNeutralAxisPinholesAsRigidNodes) {
  // With the thesis defaults the deformed band has pinholes: on the neutral axis of the bend, at
  // the pivot, linear blend skinning scales the surface almost uniformly and the strain
  // lmax + 1/lmin - 2 grows only quadratically with a uniform scale, so a few triangles never
  // reach tau_s. Each pinhole becomes its own rigid node attached to the deformed node only.
  const DeformingMesh tube = synthetic::Figure520Tube();
  TriangleAdjacency adjacency;
  const EvolvingGraph eg = Analyse(tube, {}, &adjacency);
  EXPECT_THAT(Ranges(eg), ElementsAre(std::pair(0, 10), std::pair(11, 25), std::pair(26, 35),
                                      std::pair(36, 50), std::pair(51, 59)));
  const Eigen::Map<const PositionMatrix> rest = tube.frame(0);
  for (int k : {1, 3}) {
    const KeyFrame& key = eg.key_frames[k];
    const Graph& g = key.graph;
    ASSERT_GE(g.num_nodes(), 3);
    EXPECT_EQ(g.kinds[0], NodeKind::kDeformed);
    int large_rigid = 0;
    for (int v = 1; v < g.num_nodes(); ++v) {
      EXPECT_EQ(g.kinds[v], NodeKind::kRigid);
      EXPECT_THAT(g.edges, ::testing::Contains(std::pair(0, v)));
      if (g.sizes[v] > 100) {
        ++large_rigid;
        continue;
      }
      EXPECT_EQ(g.sizes[v], 1) << "node " << v;
      for (int t = 0; t < tube.num_triangles(); ++t) {
        if (key.node_of_triangle[t] != v) continue;
        // Bending toward +x about the y axis: the neutral axis is y = +-radius.
        const Eigen::Vector3f c =
            (rest.row(tube.triangles()(t, 0)) + rest.row(tube.triangles()(t, 1)) +
             rest.row(tube.triangles()(t, 2))) /
            3;
        EXPECT_GT(std::abs(c.y()), 0.9f) << "triangle " << t;
        EXPECT_LT(std::abs(c.z() - 6), 0.5f) << "triangle " << t;
      }
    }
    EXPECT_EQ(large_rigid, 2);
    EXPECT_EQ(g.num_edges(), g.num_nodes() - 1);  // a star around the deformed node
  }
}

TEST(EvolvingGraphTest, Figure522TwoJointTubeGivesRigidThenOneThenTwoBendsThenRigid) {
  // Upper joint bends from frame 10, the lower joins at 25, both stop at 40, then hold.
  SpatioTemporalOptions options;
  options.fill_holes_fraction = 0.01;
  const EvolvingGraph eg = Analyse(synthetic::Figure522Tube(), options);
  EXPECT_THAT(Ranges(eg), ElementsAre(std::pair(0, 10), std::pair(11, 25), std::pair(26, 40),
                                      std::pair(41, 59)));
  EXPECT_THAT(Paths(eg), ElementsAre("R", "RDR", "RDRDR", "R"));
  // The upper joint's segment stays active across the lower joint's arrival.
  EXPECT_THAT(eg.key_frames[1].active_segments, ElementsAre(0));
  EXPECT_THAT(eg.key_frames[2].active_segments, ElementsAre(0, 1));
}

// The definition of docs/method.md#evolving-graph, directly: per key frame, label footprints,
// flood-fill the rest in ascending seed order, collect node pairs across adjacent triangles.
KeyFrame DirectGraph(const SpatioTemporalSegmentation& st, const TriangleAdjacency& adjacency,
                     const std::vector<int32_t>& active) {
  KeyFrame key;
  key.active_segments = active;
  const int n = st.num_triangles;
  key.node_of_triangle.assign(n, -1);
  Graph& g = key.graph;
  for (int32_t s : active) {
    for (int32_t t : st.segments[s].triangles) key.node_of_triangle[t] = g.num_nodes();
    g.kinds.push_back(NodeKind::kDeformed);
    g.sizes.push_back(static_cast<int32_t>(st.segments[s].triangles.size()));
  }
  for (int seed = 0; seed < n; ++seed) {
    if (key.node_of_triangle[seed] >= 0) continue;
    const int id = g.num_nodes();
    std::vector<int32_t> stack = {seed};
    key.node_of_triangle[seed] = id;
    int size = 0;
    while (!stack.empty()) {
      const int32_t t = stack.back();
      stack.pop_back();
      ++size;
      for (int32_t u : adjacency.of(t)) {
        if (key.node_of_triangle[u] < 0) {
          key.node_of_triangle[u] = id;
          stack.push_back(u);
        }
      }
    }
    g.kinds.push_back(NodeKind::kRigid);
    g.sizes.push_back(size);
  }
  for (int t = 0; t < n; ++t) {
    for (int32_t u : adjacency.of(t)) {
      const int a = key.node_of_triangle[t], b = key.node_of_triangle[u];
      if (a != b) g.edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(g.edges.begin(), g.edges.end());
  g.edges.erase(std::unique(g.edges.begin(), g.edges.end()), g.edges.end());
  return key;
}

TEST(EvolvingGraphTest, MatchesTheDirectDefinitionOnAFragmentedSegmentation) {
  // The literal pipeline on a finer two-joint tube: many pinholes and speck segments, some
  // inside others' holes, several active at once.
  synthetic::TubeOptions options = synthetic::Figure522TubeOptions();
  options.rings = 97;
  options.segments = 64;
  const DeformingMesh tube = *synthetic::MakeTube(options);
  StrainOptions strain_options;
  strain_options.reference = ReferencePose::kPrevious;
  const TriangleAdjacency adjacency = BuildTriangleAdjacency(tube.triangles());
  const SpatioTemporalSegmentation st =
      SegmentSpatioTemporally(ComputeStrain(tube, strain_options), adjacency);
  ASSERT_GT(st.segments.size(), 4u);
  const EvolvingGraph eg = BuildEvolvingGraph(st, adjacency);
  ASSERT_GT(eg.key_frames.size(), 4u);
  for (const KeyFrame& key : eg.key_frames) {
    const KeyFrame direct = DirectGraph(st, adjacency, key.active_segments);
    EXPECT_EQ(key.graph, direct.graph) << "key frame at " << key.first_frame;
    EXPECT_EQ(key.node_of_triangle, direct.node_of_triangle) << "key frame at " << key.first_frame;
  }
}

TEST(EvolvingGraphTest, HoleInADeformedRingIsItsOwnRigidNodeUnlessFilled) {
  // 5 x 5 grid, the 8 cells around the centre deformed: nodes ring, outside, centre.
  const int w = 5;
  TriangleMatrix t(2 * w * w, 3);
  auto v = [w](int x, int y) { return y * (w + 1) + x; };
  for (int y = 0; y < w; ++y) {
    for (int x = 0; x < w; ++x) {
      const int c = 2 * (y * w + x);
      t.row(c) << v(x, y), v(x + 1, y), v(x + 1, y + 1);
      t.row(c + 1) << v(x, y), v(x + 1, y + 1), v(x, y + 1);
    }
  }
  const TriangleAdjacency adjacency = BuildTriangleAdjacency(t);
  StrainField labels;
  labels.normalized = VoxelMatrix::Zero(2, 2 * w * w);
  for (int y = 1; y <= 3; ++y) {
    for (int x = 1; x <= 3; ++x) {
      if (x == 2 && y == 2) continue;
      labels.normalized(0, 2 * (y * w + x)) = 1;
      labels.normalized(0, 2 * (y * w + x) + 1) = 1;
    }
  }
  const EvolvingGraph plain =
      BuildEvolvingGraph(SegmentSpatioTemporally(labels, adjacency), adjacency);
  ASSERT_EQ(plain.key_frames.size(), 2u);
  EXPECT_THAT(plain.key_frames[0].graph.sizes, ElementsAre(16, 32, 2));
  EXPECT_THAT(plain.key_frames[0].graph.edges, ElementsAre(std::pair(0, 1), std::pair(0, 2)));

  SpatioTemporalOptions options;
  options.fill_holes_fraction = 0.05;
  const EvolvingGraph filled =
      BuildEvolvingGraph(SegmentSpatioTemporally(labels, adjacency, options), adjacency);
  EXPECT_THAT(filled.key_frames[0].graph.sizes, ElementsAre(18, 32));
  EXPECT_EQ(PathKinds(filled.key_frames[0].graph), "DR");
}

}  // namespace
}  // namespace gallop
