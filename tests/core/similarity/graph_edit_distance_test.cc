#include "core/similarity/graph_edit_distance.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/similarity/graph_canonical.h"
#include "tests/core/graph_oracles.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using Edges = std::vector<std::pair<int32_t, int32_t>>;

using testing::BruteCanonical;
using testing::LabelledGraph;
using testing::MakeGraph;
using testing::RandomRelabelling;

Graph RandomGraph(std::mt19937& rng, int n, double p, bool random_kinds) {
  std::bernoulli_distribution edge(p), deformed(0.5);
  Edges edges;
  for (int u = 0; u < n; ++u) {
    for (int v = u + 1; v < n; ++v) {
      if (edge(rng)) edges.emplace_back(u, v);
    }
  }
  std::string kinds;
  for (int i = 0; i < n && random_kinds; ++i) kinds += deformed(rng) ? 'd' : 'r';
  return MakeGraph(n, edges, kinds);
}

// The oracle: the cheapest edit path over every partial injection of a's nodes into b's,
// costed pair by pair over both adjacency matrices.
class BruteForce {
 public:
  BruteForce(const Graph& a, const Graph& b, bool kind_cost)
      : a_(a), b_(b), kind_cost_(kind_cost), map_(a.num_nodes(), -1), used_(b.num_nodes(), 0) {}

  int Distance() {
    Assign(0);
    return best_;
  }

 private:
  static bool HasEdge(const Graph& g, int u, int v) {
    return std::binary_search(g.edges.begin(), g.edges.end(),
                              std::pair<int32_t, int32_t>(std::min(u, v), std::max(u, v)));
  }

  int Cost() const {
    const int na = a_.num_nodes(), nb = b_.num_nodes();
    std::vector<int> preimage(nb, -1);
    int cost = 0;
    for (int i = 0; i < na; ++i) {
      if (map_[i] < 0) {
        ++cost;
      } else {
        preimage[map_[i]] = i;
        if (kind_cost_ && a_.kinds[i] != b_.kinds[map_[i]]) ++cost;
      }
    }
    for (int x = 0; x < nb; ++x) cost += preimage[x] < 0 ? 1 : 0;
    for (int i = 0; i < na; ++i) {
      for (int j = i + 1; j < na; ++j) {
        const bool in_a = HasEdge(a_, i, j);
        const bool in_b = map_[i] >= 0 && map_[j] >= 0 && HasEdge(b_, map_[i], map_[j]);
        cost += in_a != in_b ? 1 : 0;
      }
    }
    for (int x = 0; x < nb; ++x) {
      for (int y = x + 1; y < nb; ++y) {
        if ((preimage[x] < 0 || preimage[y] < 0) && HasEdge(b_, x, y)) ++cost;
      }
    }
    return cost;
  }

  void Assign(int i) {
    if (i == a_.num_nodes()) {
      best_ = std::min(best_, Cost());
      return;
    }
    map_[i] = -1;
    Assign(i + 1);
    for (int v = 0; v < b_.num_nodes(); ++v) {
      if (used_[v]) continue;
      used_[v] = 1;
      map_[i] = v;
      Assign(i + 1);
      used_[v] = 0;
    }
    map_[i] = -1;
  }

  const Graph& a_;
  const Graph& b_;
  const bool kind_cost_;
  std::vector<int> map_;
  std::vector<char> used_;
  int best_ = INT_MAX;
};

// Every labelled graph on n nodes (all rigid), as edge subsets.
std::vector<Graph> AllLabelledGraphs(int n) {
  std::vector<Graph> out;
  for (uint32_t mask = 0; mask < (1u << (n * (n - 1) / 2)); ++mask) {
    out.push_back(LabelledGraph(n, mask, 0));
  }
  return out;
}

// One representative per isomorphism class of graphs with at most max_nodes nodes.
std::vector<Graph> NonIsomorphicGraphs(int max_nodes) {
  std::vector<Graph> out;
  for (int n = 0; n <= max_nodes; ++n) {
    std::set<std::string> seen;
    for (const Graph& g : AllLabelledGraphs(n)) {
      if (seen.insert(BruteCanonical(g, /*with_kinds=*/false)).second) out.push_back(g);
    }
  }
  return out;
}

GedOptions Mode(GedMode mode, bool kind_cost = false) {
  GedOptions options;
  options.mode = mode;
  options.node_kind_cost = kind_cost;
  return options;
}

double Exact(const Graph& a, const Graph& b, bool kind_cost = false) {
  return GraphEditDistance(a, b, Mode(GedMode::kExact, kind_cost)).distance;
}

// Checks every mode on one pair against the oracle value.
void ExpectConsistentWithOracle(const Graph& a, const Graph& b, bool kind_cost, int oracle) {
  const GedResult exact = GraphEditDistance(a, b, Mode(GedMode::kExact, kind_cost));
  EXPECT_EQ(exact.distance, oracle);
  EXPECT_TRUE(exact.exact);
  EXPECT_EQ(GraphEditDistance(b, a, Mode(GedMode::kExact, kind_cost)).distance, oracle);
  for (GedMode mode : {GedMode::kBeam, GedMode::kBipartite}) {
    const GedResult ab = GraphEditDistance(a, b, Mode(mode, kind_cost));
    const GedResult ba = GraphEditDistance(b, a, Mode(mode, kind_cost));
    EXPECT_GE(ab.distance, oracle);
    EXPECT_LE(ab.lower_bound, oracle);
    EXPECT_EQ(ab.distance, ba.distance);
    EXPECT_EQ(ab.exact, ba.exact);
    EXPECT_EQ(ab.lower_bound, ba.lower_bound);
    if (ab.exact) {
      EXPECT_EQ(ab.distance, oracle);
    }
  }
}

TEST(GraphEditDistanceTest, HandComputedTinyCasesInEveryMode) {
  const Graph empty = MakeGraph(0, {});
  const Graph one = MakeGraph(1, {});
  const Graph k2 = MakeGraph(2, {{0, 1}});
  const Graph two_isolated = MakeGraph(2, {});
  const Graph p3 = MakeGraph(3, {{0, 1}, {1, 2}});
  const Graph k3 = MakeGraph(3, {{0, 1}, {1, 2}, {0, 2}});
  const Graph three_isolated = MakeGraph(3, {});
  const Graph star = MakeGraph(4, {{0, 1}, {0, 2}, {0, 3}});
  const Graph p4 = MakeGraph(4, {{0, 1}, {1, 2}, {2, 3}});
  const Graph c4 = MakeGraph(4, {{0, 1}, {1, 2}, {2, 3}, {0, 3}});
  const Graph k4 = MakeGraph(4, {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}});
  struct Case {
    const Graph* a;
    const Graph* b;
    int distance;
  };
  const std::vector<Case> cases = {
      {&empty, &empty, 0},        // nothing to edit
      {&one, &empty, 1},          // delete the node
      {&k2, &empty, 3},           // two nodes and their edge
      {&k3, &empty, 6},           // three nodes, three edges
      {&p3, &k3, 1},              // insert the closing edge
      {&p3, &three_isolated, 2},  // delete both edges
      {&two_isolated, &k2, 1},    // insert the edge
      {&one, &k2, 2},             // insert a node and an edge
      {&star, &p4, 2},            // same counts, so one edge out and one in
      {&c4, &p4, 1},              // open the cycle
      {&c4, &k4, 2},              // both diagonals
      {&p3, &p4, 2},              // a node and an edge
  };
  for (const Case& c : cases) {
    for (GedMode mode : {GedMode::kAuto, GedMode::kExact, GedMode::kBeam}) {
      EXPECT_EQ(GraphEditDistance(*c.a, *c.b, Mode(mode)).distance, c.distance)
          << CanonicalForm(*c.a, false) << " vs " << CanonicalForm(*c.b, false) << " mode "
          << static_cast<int>(mode);
      EXPECT_EQ(GraphEditDistance(*c.b, *c.a, Mode(mode)).distance, c.distance);
    }
    // The bipartite bound is only an upper bound, even on tiny graphs.
    EXPECT_GE(GraphEditDistance(*c.a, *c.b, Mode(GedMode::kBipartite)).distance, c.distance);
  }
}

TEST(GraphEditDistanceTest, NodeKindCostChargesSubstitutionsOfTheOtherKind) {
  const Graph rigid = MakeGraph(1, {}, "r");
  const Graph deformed = MakeGraph(1, {}, "d");
  EXPECT_EQ(Exact(rigid, deformed, false), 0);
  EXPECT_EQ(Exact(rigid, deformed, true), 1);
  const Graph rd = MakeGraph(2, {{0, 1}}, "rd");
  const Graph dd = MakeGraph(2, {{0, 1}}, "dd");
  const Graph dr = MakeGraph(2, {{0, 1}}, "dr");
  EXPECT_EQ(Exact(rd, dd, true), 1);
  EXPECT_EQ(Exact(rd, dr, true), 0);  // swap the roles of the two nodes
  EXPECT_EQ(Exact(rd, dd, false), 0);
  // A rigid hub with deformed leaves against a deformed hub with rigid leaves: all three
  // substitutions change kind (3), or one leaf becomes the hub at the cost of moving edges.
  const Graph hub_r = MakeGraph(3, {{0, 1}, {0, 2}}, "rdd");
  const Graph hub_d = MakeGraph(3, {{0, 1}, {0, 2}}, "drr");
  EXPECT_EQ(Exact(hub_r, hub_d, true), BruteForce(hub_r, hub_d, true).Distance());
  // Changing a kind (1) beats deleting and inserting the node (2).
  const Graph rr = MakeGraph(2, {}, "rr");
  EXPECT_EQ(Exact(rr, dd, true), 3);  // two kind changes plus the edge
}

TEST(GraphEditDistanceTest, ExactMatchesBruteForceOnEveryPairOfGraphsUpToFiveNodes) {
  const std::vector<Graph> graphs = NonIsomorphicGraphs(5);
  ASSERT_EQ(graphs.size(), 1u + 1 + 2 + 4 + 11 + 34);  // OEIS A000088
  for (size_t i = 0; i < graphs.size(); ++i) {
    for (size_t j = i; j < graphs.size(); ++j) {
      const int oracle = BruteForce(graphs[i], graphs[j], false).Distance();
      ExpectConsistentWithOracle(graphs[i], graphs[j], false, oracle);
      if (HasFailure()) {
        FAIL() << CanonicalForm(graphs[i], false) << " vs " << CanonicalForm(graphs[j], false);
      }
    }
  }
}

TEST(GraphEditDistanceTest, ExactMatchesBruteForceOnRandomKindedGraphsUpToSevenNodes) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> size(0, 6);
  std::uniform_real_distribution<double> density(0.1, 0.9);
  for (int trial = 0; trial < 300; ++trial) {
    // A few 7-node graphs; the oracle's cost grows as 7! there.
    const int na = trial % 50 == 0 ? 7 : size(rng);
    const int nb = trial % 50 == 0 ? 7 : size(rng);
    const Graph a = RandomGraph(rng, na, density(rng), true);
    const Graph b = RandomGraph(rng, nb, density(rng), true);
    const bool kind_cost = trial % 2 == 1;
    const int oracle = BruteForce(a, b, kind_cost).Distance();
    ExpectConsistentWithOracle(a, b, kind_cost, oracle);
    if (HasFailure()) {
      FAIL() << "trial " << trial << ": " << CanonicalForm(a, true) << " vs "
             << CanonicalForm(b, true) << " kind_cost " << kind_cost;
    }
  }
}

// g after `steps` random edit steps (edge flips, isolated node insertions, deletions of the
// last node with its edges); `edits` counts the unit edits made, so d(g, result) <= edits.
struct Edited {
  Graph graph;
  int edits = 0;
};

Edited RandomlyEdited(std::mt19937& rng, const Graph& g, int steps) {
  int n = g.num_nodes();
  std::set<std::pair<int32_t, int32_t>> edges(g.edges.begin(), g.edges.end());
  std::uniform_int_distribution<int> op(0, 5);
  int edits = 0;
  for (int step = 0; step < steps; ++step) {
    const int o = op(rng);
    if (o == 0) {
      ++n;
      ++edits;
    } else if (o == 1 && n > 0) {
      const int v = n - 1;
      for (auto it = edges.begin(); it != edges.end();) {
        if (it->first == v || it->second == v) {
          it = edges.erase(it);
          ++edits;
        } else {
          ++it;
        }
      }
      --n;
      ++edits;
    } else if (n >= 2) {
      const int u = std::uniform_int_distribution<int>(0, n - 1)(rng);
      const int v = std::uniform_int_distribution<int>(0, n - 1)(rng);
      if (u == v) continue;
      const std::pair<int32_t, int32_t> uv(std::min(u, v), std::max(u, v));
      if (!edges.erase(uv)) edges.insert(uv);
      ++edits;
    }
  }
  return {MakeGraph(n, Edges(edges.begin(), edges.end())), edits};
}

TEST(GraphEditDistanceTest, ExactNeverExceedsTheEditsThatMadeAGraph) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 60; ++trial) {
    const Graph g = RandomGraph(rng, 7 + trial % 4, 0.3, false);
    const Edited h = RandomlyEdited(rng, g, 1 + trial % 6);
    const GedResult exact = GraphEditDistance(g, h.graph, Mode(GedMode::kExact));
    EXPECT_LE(exact.distance, h.edits) << "trial " << trial;
    EXPECT_GE(GraphEditDistance(g, h.graph, Mode(GedMode::kBeam)).distance, exact.distance);
  }
}

TEST(GraphEditDistanceTest, UnboundedBeamIsExhaustiveAndEqualsExact) {
  std::mt19937 rng(7);
  GedOptions wide = Mode(GedMode::kBeam);
  wide.beam_width = 1 << 20;  // more than the partial mappings of two 6-node graphs
  for (int trial = 0; trial < 40; ++trial) {
    const Graph a = RandomGraph(rng, 1 + trial % 6, 0.4, false);
    const Graph b = RandomGraph(rng, 6 - trial % 6, 0.5, false);
    EXPECT_EQ(GraphEditDistance(a, b, wide).distance, Exact(a, b)) << "trial " << trial;
  }
}

TEST(GraphEditDistanceTest, ApproximationsBoundExactFromAboveOnLargerGraphs) {
  std::mt19937 rng(99);
  GedOptions narrow = Mode(GedMode::kBeam);
  narrow.beam_width = 1;
  for (int trial = 0; trial < 30; ++trial) {
    const Graph a = RandomGraph(rng, 6 + trial % 5, 0.3, true);
    const Graph b = RandomGraph(rng, 10 - trial % 4, 0.3, true);
    const bool kind_cost = trial % 3 == 0;
    narrow.node_kind_cost = kind_cost;
    const GedResult exact = GraphEditDistance(a, b, Mode(GedMode::kExact, kind_cost));
    const GedResult beam = GraphEditDistance(a, b, Mode(GedMode::kBeam, kind_cost));
    const GedResult bipartite = GraphEditDistance(a, b, Mode(GedMode::kBipartite, kind_cost));
    const GedResult beam1 = GraphEditDistance(a, b, narrow);
    EXPECT_LE(exact.lower_bound, exact.distance);
    EXPECT_LE(beam.lower_bound, exact.distance);
    EXPECT_GE(beam.distance, exact.distance);
    EXPECT_GE(beam1.distance, exact.distance);
    // The beam is seeded with the bipartite path, so it is never worse.
    EXPECT_LE(beam.distance, bipartite.distance);
    EXPECT_GE(bipartite.distance, exact.distance);
    EXPECT_EQ(GraphEditDistance(b, a, narrow).distance, beam1.distance);
  }
}

TEST(GraphEditDistanceTest, IsomorphicCopiesAreAtDistanceZero) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const Graph g = RandomGraph(rng, trial % 11, 0.35, true);
    const Graph h = RandomRelabelling(rng, g);
    EXPECT_EQ(Exact(g, h, true), 0);
    EXPECT_EQ(Exact(g, h, false), 0);
    for (GedMode mode : {GedMode::kAuto, GedMode::kExact, GedMode::kBeam, GedMode::kBipartite}) {
      EXPECT_EQ(GraphEditDistance(g, g, Mode(mode, true)).distance, 0);
    }
  }
}

TEST(GraphEditDistanceTest, AutoModeIsExactUpToThresholdAndBeamAbove) {
  std::mt19937 rng(3);
  const Graph ten = RandomGraph(rng, 10, 0.3, false);
  const Graph other_ten = RandomGraph(rng, 10, 0.3, false);
  const Graph eleven = RandomGraph(rng, 11, 0.3, false);
  GedOptions options;  // kAuto, exact_max_nodes 10
  const GedResult small = GraphEditDistance(ten, other_ten, options);
  EXPECT_EQ(small.mode, GedMode::kExact);
  EXPECT_TRUE(small.exact);
  EXPECT_EQ(small.distance, Exact(ten, other_ten));
  const GedResult large = GraphEditDistance(ten, eleven, options);
  EXPECT_EQ(large.mode, GedMode::kBeam);
  EXPECT_GE(large.distance, Exact(ten, eleven));
  options.exact_max_nodes = 11;
  EXPECT_EQ(GraphEditDistance(ten, eleven, options).mode, GedMode::kExact);
  options.exact_max_nodes = 3;
  EXPECT_EQ(GraphEditDistance(MakeGraph(3, {}), MakeGraph(4, {}), options).mode, GedMode::kBeam);
  EXPECT_EQ(GraphEditDistance(MakeGraph(3, {}), MakeGraph(2, {}), options).mode, GedMode::kExact);
}

TEST(GraphEditDistanceTest, BeamHandlesGraphsBeyondOneMachineWord) {
  std::mt19937 rng(11);
  const Graph a = RandomGraph(rng, 90, 0.04, true);
  const Graph b = RandomGraph(rng, 70, 0.05, true);
  const GedResult ab = GraphEditDistance(a, b);
  const GedResult ba = GraphEditDistance(b, a);
  EXPECT_EQ(ab.mode, GedMode::kBeam);
  EXPECT_EQ(ab.distance, ba.distance);
  EXPECT_GE(ab.distance, ab.lower_bound);
  EXPECT_GE(ab.lower_bound, 20);  // at least the 20 surplus nodes
  EXPECT_LE(ab.distance, GraphEditDistance(a, b, Mode(GedMode::kBipartite)).distance);
}

TEST(GraphEditDistanceTest, GraphsBeyondTheSearchLimitGetTheBipartiteBound) {
  const Graph big = MakeGraph(513, {{0, 1}, {1, 2}});
  const GedResult r = GraphEditDistance(big, MakeGraph(0, {}));
  EXPECT_EQ(r.mode, GedMode::kBipartite);
  EXPECT_EQ(r.distance, 513 + 2);
  EXPECT_TRUE(r.exact);
}

TEST(GedCacheTest, MatrixEqualsPairwiseDistancesAndCountsEachClassPairOnce) {
  std::mt19937 rng(21);
  std::vector<Graph> graphs;
  for (int i = 0; i < 8; ++i) graphs.push_back(RandomGraph(rng, 2 + i % 6, 0.4, true));
  // Isomorphic copies add requests but no new classes.
  graphs.push_back(RandomRelabelling(rng, graphs[0]));
  graphs.push_back(RandomRelabelling(rng, graphs[3]));
  std::set<std::string> classes;
  for (const Graph& g : graphs) classes.insert(CanonicalForm(g, false));
  const int64_t k = static_cast<int64_t>(classes.size());
  GedCache cache(Mode(GedMode::kExact));
  const Eigen::MatrixXd m = cache.Matrix(graphs, graphs);
  const int n = static_cast<int>(graphs.size());
  ASSERT_EQ(m.rows(), n);
  ASSERT_EQ(m.cols(), n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) EXPECT_EQ(m(i, j), Exact(graphs[i], graphs[j]));
  }
  EXPECT_EQ(cache.misses(), k * (k + 1) / 2);
  EXPECT_EQ(cache.hits() + cache.misses(), int64_t{n} * n);
  EXPECT_EQ(cache.size(), k * (k + 1) / 2);
  const Eigen::MatrixXd again = cache.Matrix(graphs, graphs);
  EXPECT_EQ(again, m);
  EXPECT_EQ(cache.misses(), k * (k + 1) / 2);
  EXPECT_EQ(cache.Distance(graphs[9], graphs[1]), m(3, 1));
  EXPECT_EQ(cache.misses(), k * (k + 1) / 2);
}

TEST(GedCacheTest, MatrixReusesWhatDistanceStoredAndComputesOnlyTheNewClassPairs) {
  std::mt19937 rng(34);
  std::vector<Graph> known, added;
  for (int i = 0; i < 3; ++i) known.push_back(RandomGraph(rng, 3 + i, 0.5, false));
  for (int i = 0; i < 2; ++i) added.push_back(RandomGraph(rng, 7 + i, 0.4, false));
  GedCache cache(Mode(GedMode::kExact));
  for (const Graph& a : known) {
    for (const Graph& b : known) cache.Distance(a, b);
  }
  ASSERT_EQ(cache.size(), 6);  // 3 classes: 3 self pairs and 3 others
  const int64_t misses_before = cache.misses();
  // Rows: the known graphs relabelled; columns: the known ones plus two new classes.
  std::vector<Graph> rows, columns = known;
  for (const Graph& g : known) rows.push_back(RandomRelabelling(rng, g));
  columns.insert(columns.end(), added.begin(), added.end());
  const Eigen::MatrixXd m = cache.Matrix(rows, columns);
  for (int i = 0; i < m.rows(); ++i) {
    for (int j = 0; j < m.cols(); ++j) EXPECT_EQ(m(i, j), Exact(rows[i], columns[j]));
  }
  EXPECT_EQ(cache.misses() - misses_before, 3 * 2);  // known x added only
  EXPECT_EQ(cache.size(), 6 + 3 * 2);
  EXPECT_EQ(cache.Distance(added[1], known[0]), m(0, 4));
  EXPECT_EQ(cache.misses() - misses_before, 3 * 2);
}

TEST(GedCacheTest, KindsSeparateClassesOnlyWhenTheyCost) {
  const Graph rd = MakeGraph(2, {{0, 1}}, "rd");
  const Graph dd = MakeGraph(2, {{0, 1}}, "dd");
  GedCache ignoring(Mode(GedMode::kExact, false));
  EXPECT_EQ(ignoring.Distance(rd, dd), 0);
  EXPECT_EQ(ignoring.size(), 1);
  GedCache charging(Mode(GedMode::kExact, true));
  EXPECT_EQ(charging.Distance(rd, dd), 1);
  EXPECT_EQ(charging.Distance(dd, rd), 1);
  EXPECT_EQ(charging.misses(), 1);
  EXPECT_EQ(charging.hits(), 1);
}

TEST(GedCacheTest, ApproximateDistancesDependOnClassesNotLabellings) {
  std::mt19937 rng(8);
  GedCache cache(Mode(GedMode::kBeam));
  const Graph a = RandomGraph(rng, 14, 0.2, false);
  const Graph b = RandomGraph(rng, 13, 0.25, false);
  const double d = cache.Distance(a, b);
  GedCache fresh(Mode(GedMode::kBeam));
  EXPECT_EQ(fresh.Distance(RandomRelabelling(rng, b), RandomRelabelling(rng, a)), d);
  EXPECT_EQ(cache.Distance(a, RandomRelabelling(rng, a)), 0);
}

TEST(GedCacheTest, ConcurrentCallersAgreeWithSerialResults) {
  std::mt19937 rng(13);
  std::vector<Graph> graphs;
  for (int i = 0; i < 12; ++i) graphs.push_back(RandomGraph(rng, 3 + i % 5, 0.4, false));
  GedCache cache(Mode(GedMode::kExact));
  std::vector<std::thread> threads;
  std::vector<std::vector<double>> results(4);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (size_t i = 0; i < graphs.size(); ++i) {
        for (size_t j = 0; j < graphs.size(); ++j) {
          results[t].push_back(cache.Distance(graphs[(i + t) % graphs.size()], graphs[j]));
        }
      }
    });
  }
  for (auto& thread : threads) thread.join();
  for (int t = 0; t < 4; ++t) {
    size_t k = 0;
    for (size_t i = 0; i < graphs.size(); ++i) {
      for (size_t j = 0; j < graphs.size(); ++j) {
        EXPECT_EQ(results[t][k++], Exact(graphs[(i + t) % graphs.size()], graphs[j]));
      }
    }
  }
  EXPECT_EQ(cache.hits() + cache.misses(), 4 * 12 * 12);
}

}  // namespace
}  // namespace gallop
