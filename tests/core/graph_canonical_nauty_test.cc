// CanonicalizeGraph checked against nauty, an independent exact canonical labelling: on the
// key-frame graphs the analyses actually produce (synthetic library, real animations when
// present) and on random coloured graphs, two graphs must get equal Gallop forms exactly when
// nauty's forms are equal, with node kinds as colours and without. Any graph on which the search
// budget ran out is named in the failure message (the fallback form is the one documented
// exception to "isomorphic implies equal").
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/analysis_pipeline.h"
#include "core/graph.h"
#include "core/io/pc2.h"
#include "core/method.h"
#include "core/similarity/graph_canonical.h"
#include "core/synthetic/library.h"
#include "tests/core/nauty_oracle.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using testing::NautyCanonicalForm;

struct Sample {
  std::string source;  // where the graph comes from, for failure messages
  Graph graph;
};

// MakeGraph with the kinds as NodeKinds.
Graph MakeKindedGraph(int n, std::vector<std::pair<int32_t, int32_t>> edges,
                      const std::vector<NodeKind>& kinds) {
  std::string letters;
  for (const NodeKind kind : kinds) letters += kind == NodeKind::kDeformed ? 'd' : 'r';
  return testing::MakeGraph(n, std::move(edges), letters);
}

// `g`, a random relabelling of it (isomorphic: forms must be equal), and `g` with one node
// pair's adjacency toggled or one node's kind flipped (the near misses a weak invariant would
// confuse; usually not isomorphic, nauty decides).
void AddWithVariants(const std::string& source, const Graph& g, std::mt19937_64& rng,
                     std::vector<Sample>& out) {
  const int n = g.num_nodes();
  out.push_back({source, g});
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  out.push_back({source + " relabelled", PermuteGraph(g, order)});
  if (n >= 2) {
    std::uniform_int_distribution<int32_t> node(0, n - 1);
    int32_t u = node(rng), v = node(rng);
    while (v == u) v = node(rng);
    auto edges = g.edges;
    const std::pair<int32_t, int32_t> pair(std::min(u, v), std::max(u, v));
    const auto it = std::find(edges.begin(), edges.end(), pair);
    if (it == edges.end()) {
      edges.push_back(pair);
    } else {
      edges.erase(it);
    }
    out.push_back({source + " pair toggled", MakeKindedGraph(n, std::move(edges), g.kinds)});
    std::vector<NodeKind> kinds = g.kinds;
    kinds[u] = kinds[u] == NodeKind::kRigid ? NodeKind::kDeformed : NodeKind::kRigid;
    out.push_back({source + " kind flipped", MakeKindedGraph(n, g.edges, kinds)});
  }
}

struct OracleReport {
  int64_t graphs = 0;
  int64_t nauty_classes = 0;
  // Sources of the graphs whose search ran out of budget.
  std::vector<std::string> fallbacks;
};

// Fails the test where Gallop and nauty disagree about whether two samples are isomorphic
// (kinds included iff `with_kinds`), and where equal forms come with different canonical
// relabellings (GedCache computes distances on those). Each sample is compared with the first
// sample of its Gallop form and with the first of its nauty class, which by transitivity covers
// every pair. Fallback forms are held only to "equal implies isomorphic"; they are listed in
// the report.
OracleReport ExpectAgreesWithNauty(const std::vector<Sample>& samples, bool with_kinds) {
  struct ByGallop {
    size_t sample;
    std::string nauty_form;
    Graph relabelled;
  };
  struct ByNauty {
    size_t sample;
    std::string gallop_form;
  };
  absl::flat_hash_map<std::string, ByGallop> by_gallop;
  // Canonical (not fallback) samples only.
  absl::flat_hash_map<std::string, ByNauty> by_nauty;
  absl::flat_hash_set<std::string> nauty_classes;
  OracleReport report;
  int failures = 0;
  auto fail = [&](const std::string& what, size_t a, size_t b) {
    if (++failures <= 10) {
      ADD_FAILURE() << what << " (with_kinds " << with_kinds << "): " << samples[a].source << " ("
                    << samples[a].graph.num_nodes() << " nodes) and " << samples[b].source;
    }
  };
  for (size_t i = 0; i < samples.size(); ++i) {
    const Graph& g = samples[i].graph;
    const CanonicalLabelling c = CanonicalizeGraph(g, with_kinds);
    const std::string nauty = NautyCanonicalForm(g, with_kinds);
    ++report.graphs;
    if (!c.canonical) {
      report.fallbacks.push_back(absl::StrCat(samples[i].source, " (", g.num_nodes(), " nodes)"));
    }
    std::vector<int32_t> sorted = c.order;
    std::sort(sorted.begin(), sorted.end());
    std::vector<int32_t> identity(g.num_nodes());
    std::iota(identity.begin(), identity.end(), 0);
    if (sorted != identity) {
      fail("order is not a permutation", i, i);
      continue;
    }
    Graph relabelled = PermuteGraph(g, c.order);
    relabelled.sizes.clear();
    if (!with_kinds) relabelled.kinds.assign(g.num_nodes(), NodeKind::kRigid);

    const auto [git, new_form] = by_gallop.try_emplace(c.form, ByGallop{i, nauty, relabelled});
    if (!new_form) {
      if (git->second.nauty_form != nauty) {
        fail("equal Gallop forms, not isomorphic", git->second.sample, i);
      }
      if (git->second.relabelled != relabelled) {
        fail("equal Gallop forms, different canonical relabellings", git->second.sample, i);
      }
    }
    if (nauty_classes.insert(nauty).second) ++report.nauty_classes;
    // The fallback form is the input labelling's: isomorphic copies may differ.
    if (!c.canonical) continue;
    const auto [nit, new_class] = by_nauty.try_emplace(nauty, ByNauty{i, c.form});
    if (!new_class && nit->second.gallop_form != c.form) {
      fail("isomorphic, Gallop forms differ", nit->second.sample, i);
    }
  }
  EXPECT_EQ(failures, 0);
  return report;
}

// Both colourings, a summary line per colouring on stdout (ctest -V shows it), and no budget
// fallback expected.
void CheckAll(const std::string& what, const std::vector<Sample>& samples) {
  for (const bool with_kinds : {true, false}) {
    const OracleReport r = ExpectAgreesWithNauty(samples, with_kinds);
    std::printf("%s, with_kinds %d: %lld graphs, %lld nauty classes, %zu budget fallbacks\n",
                what.c_str(), with_kinds, static_cast<long long>(r.graphs),
                static_cast<long long>(r.nauty_classes), r.fallbacks.size());
    EXPECT_TRUE(r.fallbacks.empty())
        << "search budget exhausted on " << absl::StrJoin(r.fallbacks, ", ");
  }
}

void AddKeyFrames(const std::string& name, const DeformingMesh& mesh, std::mt19937_64& rng,
                  std::vector<Sample>& out) {
  const Analysis analysis = AnalyzeMesh(mesh, DefaultMethod().analysis);
  const auto& keys = analysis.graph.key_frames;
  for (size_t k = 0; k < keys.size(); ++k) {
    AddWithVariants(absl::StrCat(name, " key frame ", k), keys[k].graph, rng, out);
  }
}

TEST(GraphCanonicalNautyTest, SyntheticLibraryKeyFramesAgree) {
  std::mt19937_64 rng(1);
  std::vector<Sample> samples;
  for (const auto& animation : synthetic::GenerateSyntheticLibrary()) {
    AddKeyFrames(animation.name, animation.mesh, rng, samples);
  }
  ASSERT_FALSE(samples.empty());
  CheckAll("synthetic library key frames", samples);
}

TEST(GraphCanonicalNautyTest, RealAnimationKeyFramesAgree) {
  GALLOP_REQUIRE_SHARED_DATA(dir);
  std::vector<std::filesystem::path> objs;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".obj") objs.push_back(entry.path());
  }
  std::sort(objs.begin(), objs.end());
  std::mt19937_64 rng(2);
  std::vector<Sample> samples;
  for (const auto& obj : objs) {
    absl::StatusOr<DeformingMesh> mesh = ReadObjPc2(obj);
    ASSERT_THAT(mesh, IsOk()) << obj;
    AddKeyFrames(obj.stem().string(), *mesh, rng, samples);
  }
  ASSERT_FALSE(samples.empty());
  CheckAll(absl::StrCat("key frames of ", objs.size(), " real animations"), samples);
}

std::vector<NodeKind> RandomKinds(int n, double deformed, std::mt19937_64& rng) {
  std::bernoulli_distribution d(deformed);
  std::vector<NodeKind> kinds(n);
  for (NodeKind& k : kinds) k = d(rng) ? NodeKind::kDeformed : NodeKind::kRigid;
  return kinds;
}

Graph RandomGraph(int n, double p, double deformed, std::mt19937_64& rng) {
  std::bernoulli_distribution edge(p);
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int u = 0; u < n; ++u) {
    for (int v = u + 1; v < n; ++v) {
      if (edge(rng)) edges.emplace_back(u, v);
    }
  }
  return MakeKindedGraph(n, std::move(edges), RandomKinds(n, deformed, rng));
}

Graph RandomTree(int n, double deformed, std::mt19937_64& rng) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int v = 1; v < n; ++v)
    edges.emplace_back(std::uniform_int_distribution<int>(0, v - 1)(rng), v);
  return MakeKindedGraph(n, std::move(edges), RandomKinds(n, deformed, rng));
}

// `copies` disjoint copies of one random graph on `size` nodes (kinds copied too), every copy's
// node 0 joined to an extra hub node when `hub`: a body with identical limbs, whose
// automorphism group (copies! permutations at least) is what the pruning must cope with.
Graph Copies(int copies, int size, double p, bool hub, double deformed, std::mt19937_64& rng) {
  const Graph part = RandomGraph(size, p, deformed, rng);
  const int n = copies * size + (hub ? 1 : 0);
  std::vector<std::pair<int32_t, int32_t>> edges;
  std::vector<NodeKind> kinds;
  for (int c = 0; c < copies; ++c) {
    for (const auto& [u, v] : part.edges) edges.emplace_back(c * size + u, c * size + v);
    kinds.insert(kinds.end(), part.kinds.begin(), part.kinds.end());
    if (hub) edges.emplace_back(c * size, n - 1);
  }
  if (hub) kinds.push_back(NodeKind::kRigid);
  return MakeKindedGraph(n, std::move(edges), kinds);
}

// Cycle, rows x cols grid or torus, complete bipartite: vertex-transitive or nearly, where
// refinement alone splits nothing.
Graph Cycle(int n) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int v = 0; v < n; ++v) edges.emplace_back(v, (v + 1) % n);
  return MakeKindedGraph(n, std::move(edges), std::vector<NodeKind>(n, NodeKind::kRigid));
}

Graph Grid(int rows, int cols, bool torus) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (torus || c + 1 < cols) edges.emplace_back(r * cols + c, r * cols + (c + 1) % cols);
      if (torus || r + 1 < rows) edges.emplace_back(r * cols + c, ((r + 1) % rows) * cols + c);
    }
  }
  const int n = rows * cols;
  return MakeKindedGraph(n, std::move(edges), std::vector<NodeKind>(n, NodeKind::kRigid));
}

Graph CompleteBipartite(int a, int b) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int u = 0; u < a; ++u) {
    for (int v = a; v < a + b; ++v) edges.emplace_back(u, v);
  }
  return MakeKindedGraph(a + b, std::move(edges), std::vector<NodeKind>(a + b, NodeKind::kRigid));
}

// A uniformly random simple d-regular graph (pairing model, redrawn until simple; n d even).
// Refinement cannot split a regular graph at all, and after individualising a vertex it rarely
// stops at the orbits, so the search itself must find the least leaf.
Graph RandomRegular(int n, int d, double deformed, std::mt19937_64& rng) {
  std::vector<int32_t> points(static_cast<size_t>(n) * d);
  for (size_t i = 0; i < points.size(); ++i) points[i] = static_cast<int32_t>(i / d);
  while (true) {
    std::shuffle(points.begin(), points.end(), rng);
    std::vector<std::pair<int32_t, int32_t>> edges;
    bool simple = true;
    for (size_t i = 0; i + 1 < points.size() && simple; i += 2) {
      simple = points[i] != points[i + 1];
      edges.emplace_back(std::min(points[i], points[i + 1]), std::max(points[i], points[i + 1]));
    }
    std::sort(edges.begin(), edges.end());
    if (!simple || std::adjacent_find(edges.begin(), edges.end()) != edges.end()) continue;
    return MakeKindedGraph(n, std::move(edges), RandomKinds(n, deformed, rng));
  }
}

// The Paley graph of prime q = 1 (mod 4): u ~ v iff u - v is a nonzero square mod q. Strongly
// regular, so refinement splits nothing even after one vertex is individualised.
Graph Paley(int q) {
  std::vector<bool> square(q, false);
  for (int x = 1; x < q; ++x) square[x * x % q] = true;
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int u = 0; u < q; ++u) {
    for (int v = u + 1; v < q; ++v) {
      if (square[v - u]) edges.emplace_back(u, v);
    }
  }
  return MakeKindedGraph(q, std::move(edges), std::vector<NodeKind>(q, NodeKind::kRigid));
}

// The d-dimensional hypercube: 2^d nodes and an automorphism group of order 2^d d!.
Graph Hypercube(int d) {
  const int n = 1 << d;
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int v = 0; v < n; ++v) {
    for (int b = 0; b < d; ++b) {
      if (!(v >> b & 1)) edges.emplace_back(v, v | 1 << b);
    }
  }
  return MakeKindedGraph(n, std::move(edges), std::vector<NodeKind>(n, NodeKind::kRigid));
}

TEST(GraphCanonicalNautyTest, RandomColouredGraphsAgree) {
  std::mt19937_64 rng(3);
  std::vector<Sample> samples;
  // Small sizes densely sampled, so that random isomorphic pairs occur by chance too; then the
  // key-frame sizes (up to about 200 nodes) and the 64-bit word boundaries of both codes.
  std::vector<int> sizes;
  for (int n = 0; n <= 12; ++n) sizes.push_back(n);
  for (int n : {16, 24, 32, 48, 63, 64, 65, 100, 128, 129, 200, 256}) sizes.push_back(n);
  for (const int n : sizes) {
    const int trials = n <= 8 ? 24 : n <= 12 ? 8 : 2;
    for (int t = 0; t < trials; ++t) {
      for (const double deformed : {0.0, 0.3, 0.5}) {
        for (const double degree : {1.0, 2.0, 4.0}) {
          const double p = n > 1 ? std::min(1.0, degree / (n - 1)) : 0;
          AddWithVariants(absl::StrCat("G(", n, ", ", p, ") deformed ", deformed, " #", t),
                          RandomGraph(n, p, deformed, rng), rng, samples);
        }
        AddWithVariants(absl::StrCat("G(", n, ", 0.5) deformed ", deformed, " #", t),
                        RandomGraph(n, 0.5, deformed, rng), rng, samples);
        AddWithVariants(absl::StrCat("tree(", n, ") deformed ", deformed, " #", t),
                        RandomTree(n, deformed, rng), rng, samples);
      }
    }
  }
  for (const int copies : {2, 3, 4, 6, 8, 16}) {
    for (const int size : {1, 2, 3, 5, 8}) {
      for (const bool hub : {false, true}) {
        for (int t = 0; t < 3; ++t) {
          AddWithVariants(absl::StrCat(copies, " copies of ", size, " nodes, hub ", hub, " #", t),
                          Copies(copies, size, 0.4, hub, 0.3, rng), rng, samples);
        }
      }
    }
  }
  for (const int n : {3, 4, 5, 8, 13, 64, 65, 200}) {
    AddWithVariants(absl::StrCat("cycle(", n, ")"), Cycle(n), rng, samples);
  }
  for (const auto& [rows, cols] :
       {std::pair(2, 3), std::pair(3, 3), std::pair(4, 5), std::pair(8, 8), std::pair(10, 20)}) {
    AddWithVariants(absl::StrCat("grid ", rows, "x", cols), Grid(rows, cols, false), rng, samples);
    AddWithVariants(absl::StrCat("torus ", rows, "x", cols), Grid(rows, cols, true), rng, samples);
  }
  for (const auto& [a, b] :
       {std::pair(1, 5), std::pair(3, 3), std::pair(4, 7), std::pair(10, 10), std::pair(1, 199)}) {
    AddWithVariants(absl::StrCat("K(", a, ", ", b, ")"), CompleteBipartite(a, b), rng, samples);
  }
  for (const int n : {6, 8, 10, 12, 16, 20, 32, 64, 65, 128}) {
    for (const int d : {3, 4}) {
      for (const double deformed : {0.0, 0.2}) {
        for (int t = 0; t < 3; ++t) {
          AddWithVariants(absl::StrCat(d, "-regular(", n, ") deformed ", deformed, " #", t),
                          RandomRegular(n, d, deformed, rng), rng, samples);
        }
      }
    }
  }
  for (const int q : {5, 13, 17, 29, 37, 41, 53, 61, 101}) {
    AddWithVariants(absl::StrCat("Paley(", q, ")"), Paley(q), rng, samples);
  }
  for (int d = 1; d <= 7; ++d) {
    AddWithVariants(absl::StrCat("hypercube(", d, ")"), Hypercube(d), rng, samples);
  }
  CheckAll("random coloured graphs", samples);
}

}  // namespace
}  // namespace gallop
