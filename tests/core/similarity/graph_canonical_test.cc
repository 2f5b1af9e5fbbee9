#include "core/similarity/graph_canonical.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "core/similarity/graph_edit_distance.h"
#include "tests/core/graph_oracles.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using Edges = std::vector<std::pair<int32_t, int32_t>>;

using testing::BruteCanonical;
using testing::LabelledGraph;
using testing::MakeGraph;
using testing::RandomRelabelling;

// Forms and brute-force keys must be in one-to-one correspondence over `graphs`.
void ExpectFormsSeparateExactlyTheClasses(const std::vector<Graph>& graphs, bool with_kinds) {
  std::map<std::string, std::string> form_of_class, class_of_form;
  for (const Graph& g : graphs) {
    const CanonicalLabelling c = CanonicalizeGraph(g, with_kinds);
    ASSERT_TRUE(c.canonical);
    const std::string key = BruteCanonical(g, with_kinds);
    auto [it, inserted] = form_of_class.try_emplace(key, c.form);
    EXPECT_EQ(it->second, c.form) << "isomorphic graphs got two forms: " << key;
    auto [jt, jinserted] = class_of_form.try_emplace(c.form, key);
    EXPECT_EQ(jt->second, key) << "form " << c.form << " shared by two classes";
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(GraphCanonicalTest, FormsSeparateExactlyTheIsomorphismClassesUpToFiveNodes) {
  std::vector<Graph> graphs;
  for (int n = 0; n <= 5; ++n) {
    for (uint32_t mask = 0; mask < (1u << (n * (n - 1) / 2)); ++mask) {
      graphs.push_back(LabelledGraph(n, mask, 0));
    }
  }
  ExpectFormsSeparateExactlyTheClasses(graphs, false);
}

TEST(GraphCanonicalTest, KindedFormsSeparateExactlyTheKindedClassesUpToFourNodes) {
  std::vector<Graph> graphs;
  for (int n = 0; n <= 4; ++n) {
    for (uint32_t mask = 0; mask < (1u << (n * (n - 1) / 2)); ++mask) {
      for (uint32_t kinds = 0; kinds < (1u << n); ++kinds) {
        graphs.push_back(LabelledGraph(n, mask, kinds));
      }
    }
  }
  ExpectFormsSeparateExactlyTheClasses(graphs, true);
}

TEST(GraphCanonicalTest, FormsSeparateExactlyTheClassesOfSampledSixNodeGraphs) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<uint32_t> mask(0, (1u << 15) - 1), kinds(0, 63);
  std::vector<Graph> graphs;
  for (int i = 0; i < 600; ++i) graphs.push_back(LabelledGraph(6, mask(rng), kinds(rng)));
  ExpectFormsSeparateExactlyTheClasses(graphs, true);
  ExpectFormsSeparateExactlyTheClasses(graphs, false);
}

TEST(GraphCanonicalTest, KindsCountOnlyWhenAsked) {
  const Graph rd = MakeGraph(2, {{0, 1}}, "rd");
  const Graph dd = MakeGraph(2, {{0, 1}}, "dd");
  EXPECT_EQ(CanonicalForm(rd, false), CanonicalForm(dd, false));
  EXPECT_NE(CanonicalForm(rd, true), CanonicalForm(dd, true));
  Graph resized = rd;
  resized.sizes = {500, 7};
  EXPECT_EQ(CanonicalForm(resized, true), CanonicalForm(rd, true));
}

// Graphs that colour refinement alone cannot tell apart or whose automorphism groups are huge.
std::vector<Graph> HardGraphs() {
  std::vector<Graph> out;
  Edges star, clique, cycle, bipartite, triangles, grid, ladder;
  for (int i = 1; i < 50; ++i) star.emplace_back(0, i);
  out.push_back(MakeGraph(50, star));
  for (int u = 0; u < 24; ++u) {
    for (int v = u + 1; v < 24; ++v) clique.emplace_back(u, v);
  }
  out.push_back(MakeGraph(24, clique));
  for (int i = 0; i < 40; ++i) cycle.emplace_back(i, (i + 1) % 40);
  out.push_back(MakeGraph(40, cycle));
  for (int u = 0; u < 10; ++u) {
    for (int v = 10; v < 20; ++v) bipartite.emplace_back(u, v);
  }
  out.push_back(MakeGraph(20, bipartite));
  for (int t = 0; t < 13; ++t) {
    triangles.emplace_back(3 * t, 3 * t + 1);
    triangles.emplace_back(3 * t + 1, 3 * t + 2);
    triangles.emplace_back(3 * t, 3 * t + 2);
  }
  out.push_back(MakeGraph(39, triangles));
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 7; ++c) {
      if (c + 1 < 7) grid.emplace_back(r * 7 + c, r * 7 + c + 1);
      if (r + 1 < 6) grid.emplace_back(r * 7 + c, (r + 1) * 7 + c);
    }
  }
  out.push_back(MakeGraph(42, grid));
  // Petersen graph.
  Edges petersen;
  for (int i = 0; i < 5; ++i) {
    petersen.emplace_back(i, (i + 1) % 5);
    petersen.emplace_back(i, i + 5);
    petersen.emplace_back(5 + i, 5 + (i + 2) % 5);
  }
  out.push_back(MakeGraph(10, petersen));
  // Pentagonal prism: 3-regular on 10 nodes like Petersen.
  for (int i = 0; i < 5; ++i) {
    ladder.emplace_back(i, (i + 1) % 5);
    ladder.emplace_back(i, i + 5);
    ladder.emplace_back(5 + i, 5 + (i + 1) % 5);
  }
  out.push_back(MakeGraph(10, ladder));
  return out;
}

TEST(GraphCanonicalTest, LargeSymmetricGraphsKeepTheirFormUnderRelabelling) {
  std::mt19937 rng(23);
  for (const Graph& g : HardGraphs()) {
    const CanonicalLabelling c = CanonicalizeGraph(g, false);
    EXPECT_TRUE(c.canonical) << c.form;
    for (int copy = 0; copy < 3; ++copy) {
      const Graph h = RandomRelabelling(rng, g);
      const CanonicalLabelling d = CanonicalizeGraph(h, false);
      EXPECT_EQ(d.form, c.form);
      // The canonical relabellings are the same labelled graph.
      EXPECT_EQ(PermuteGraph(h, d.order).edges, PermuteGraph(g, c.order).edges);
    }
  }
}

TEST(GraphCanonicalTest, RegularGraphsOfEqualDegreeGetDifferentForms) {
  const std::vector<Graph> hard = HardGraphs();
  EXPECT_NE(CanonicalForm(hard[6], false), CanonicalForm(hard[7], false));  // Petersen, prism
  Edges hexagon, two_triangles = {{0, 1}, {1, 2}, {0, 2}, {3, 4}, {4, 5}, {3, 5}};
  for (int i = 0; i < 6; ++i) hexagon.emplace_back(i, (i + 1) % 6);
  EXPECT_NE(CanonicalForm(MakeGraph(6, hexagon), false),
            CanonicalForm(MakeGraph(6, two_triangles), false));
}

TEST(GraphCanonicalTest, RandomKindedGraphsKeepTheirFormUnderRelabelling) {
  std::mt19937 rng(29);
  std::bernoulli_distribution deformed(0.3);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 5 + trial % 40;
    std::bernoulli_distribution edge(trial % 2 == 0 ? 2.5 / n : 0.5);
    Edges edges;
    for (int u = 0; u < n; ++u) {
      for (int v = u + 1; v < n; ++v) {
        if (edge(rng)) edges.emplace_back(u, v);
      }
    }
    std::string kinds;
    for (int i = 0; i < n; ++i) kinds += deformed(rng) ? 'd' : 'r';
    const Graph g = MakeGraph(n, edges, kinds);
    const Graph h = RandomRelabelling(rng, g);
    EXPECT_EQ(CanonicalForm(g, true), CanonicalForm(h, true)) << "trial " << trial;
    EXPECT_EQ(CanonicalForm(g, false), CanonicalForm(h, false)) << "trial " << trial;
    Graph flipped = g;
    flipped.kinds[0] = g.kinds[0] == NodeKind::kRigid ? NodeKind::kDeformed : NodeKind::kRigid;
    EXPECT_NE(CanonicalForm(g, true), CanonicalForm(flipped, true)) << "trial " << trial;
  }
}

TEST(GraphCanonicalTest, ExhaustedBudgetFallsBackToTheLabelledForm) {
  std::mt19937 rng(31);
  const Graph cycle = HardGraphs()[2];  // needs branching: refinement leaves one cell
  const CanonicalLabelling c = CanonicalizeGraph(cycle, false, /*max_tree_nodes=*/1);
  EXPECT_FALSE(c.canonical);
  ASSERT_FALSE(c.form.empty());
  EXPECT_EQ(c.form[0], 'L');
  std::vector<int32_t> identity(cycle.num_nodes());
  std::iota(identity.begin(), identity.end(), 0);
  EXPECT_EQ(c.order, identity);
  // The labelled form never matches a canonical one nor another labelled graph.
  EXPECT_NE(c.form, CanonicalForm(cycle, false));
  Graph other = cycle;
  other.edges.pop_back();
  EXPECT_NE(CanonicalizeGraph(other, false, 1).form, c.form);
  // Graphs that refinement alone makes discrete need no branching and stay canonical.
  const Graph path = MakeGraph(3, {{0, 1}, {1, 2}}, "rdd");
  EXPECT_TRUE(CanonicalizeGraph(path, true, 1).canonical);
}

TEST(GraphCanonicalTest, PermuteGraphMovesKindsSizesAndEdges) {
  const Graph g = MakeGraph(3, {{0, 1}}, "rdr");
  Graph sized = g;
  sized.sizes = {10, 20, 30};
  const Graph p = PermuteGraph(sized, std::vector<int32_t>{2, 1, 0});
  EXPECT_EQ(p.kinds,
            (std::vector<NodeKind>{NodeKind::kRigid, NodeKind::kDeformed, NodeKind::kRigid}));
  EXPECT_EQ(p.sizes, (std::vector<int32_t>{30, 20, 10}));
  EXPECT_EQ(p.edges, (Edges{{1, 2}}));
}

}  // namespace
}  // namespace gallop
