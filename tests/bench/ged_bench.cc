// Graph edit distance benchmarks (docs/method.md#graph-edit-distance).
// 1. Google Benchmark cases: exact, beam and bipartite GED and the canonical form on random
//    key-frame-like graphs (a random tree plus a few chords, random kinds; fixed seeds), one pair
//    per iteration; approximations report their mean excess over the exact distance.
// 2. `--matrix`: every key-frame graph of the real animations (GALLOP_DATA_DIR or --data=DIR,
//    default ../shared/data beside the source tree) and of the synthetic library, the distinct
//    ones by canonical form, the modes side by side on 300 sampled distinct pairs, and the time
//    of the full GED matrix through GedCache (default options: exact up to 10 nodes, beam w = 10
//    above). The thesis needed about 2 hours for 1135 graphs. `--method=NAME` (default thesis,
//    the thesis' analysis) names the preset whose analysis gives the graphs. `--save-graphs=FILE`
//    keeps the key-frame graphs, `--graphs=FILE` reads them instead of analysing the animations
//    again,
//    `--sample-only` stops before the full matrix.
// 3. `--dump-pairs=FILE [--dump-count=N] [--dump-max-nodes=K]`: writes N sampled pairs (of
//    distinct key-frame graphs with --matrix, of random graphs otherwise; both graphs of at most
//    K nodes) with our distance and time per call, for tests/bench/ged_networkx.py.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/analysis_pipeline.h"
#include "core/io/read_any.h"
#include "core/method.h"
#include "core/similarity/graph_canonical.h"
#include "core/similarity/graph_edit_distance.h"
#include "core/synthetic/library.h"

namespace gallop {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// A connected sparse graph like the key-frame graphs: node i > 0 hangs on a random earlier node,
// then `chords` extra edges; kinds random.
Graph KeyFrameLikeGraph(std::mt19937& rng, int n, int chords) {
  Graph g;
  std::bernoulli_distribution deformed(0.5);
  for (int i = 0; i < n; ++i) {
    g.kinds.push_back(deformed(rng) ? NodeKind::kDeformed : NodeKind::kRigid);
    g.sizes.push_back(1);
  }
  std::set<std::pair<int32_t, int32_t>> edges;
  for (int i = 1; i < n; ++i) {
    edges.emplace(std::uniform_int_distribution<int>(0, i - 1)(rng), i);
  }
  for (int c = 0; c < chords && n >= 3; ++c) {
    int u = std::uniform_int_distribution<int>(0, n - 1)(rng);
    int v = std::uniform_int_distribution<int>(0, n - 1)(rng);
    if (u == v) continue;
    edges.emplace(std::min(u, v), std::max(u, v));
  }
  g.edges.assign(edges.begin(), edges.end());
  return g;
}

// Erdos-Renyi G(n, 1/2): the hard case for the exact search (weak degree bounds).
Graph DenseGraph(std::mt19937& rng, int n) {
  Graph g;
  g.kinds.assign(n, NodeKind::kRigid);
  g.sizes.assign(n, 1);
  std::bernoulli_distribution edge(0.5);
  for (int u = 0; u < n; ++u) {
    for (int v = u + 1; v < n; ++v) {
      if (edge(rng)) g.edges.emplace_back(u, v);
    }
  }
  return g;
}

struct PairPool {
  std::vector<std::pair<Graph, Graph>> pairs;
  std::vector<double> exact;  // empty when too large to solve exactly
};

// 32 pairs of sizes n and n - (0..2), seeded by the configuration.
PairPool MakePool(int n, bool dense) {
  PairPool pool;
  std::mt19937 rng(1000 + n * 2 + (dense ? 1 : 0));
  for (int k = 0; k < 32; ++k) {
    const int m = std::max(1, n - k % 3);
    if (dense) {
      pool.pairs.emplace_back(DenseGraph(rng, n), DenseGraph(rng, m));
    } else {
      pool.pairs.emplace_back(KeyFrameLikeGraph(rng, n, n / 4), KeyFrameLikeGraph(rng, m, m / 4));
    }
  }
  if (n <= 12) {
    GedOptions exact;
    exact.mode = GedMode::kExact;
    for (const auto& [a, b] : pool.pairs) {
      pool.exact.push_back(GraphEditDistance(a, b, exact).distance);
    }
  }
  return pool;
}

void RunGed(benchmark::State& state, GedMode mode, bool dense) {
  const PairPool pool = MakePool(static_cast<int>(state.range(0)), dense);
  GedOptions options;
  options.mode = mode;
  size_t k = 0;
  int64_t expanded = 0;
  double excess = 0;
  for (auto _ : state) {
    const auto& [a, b] = pool.pairs[k % pool.pairs.size()];
    const GedResult r = GraphEditDistance(a, b, options);
    benchmark::DoNotOptimize(r.distance);
    expanded += r.nodes_expanded;
    if (!pool.exact.empty()) excess += r.distance - pool.exact[k % pool.pairs.size()];
    ++k;
  }
  state.counters["pairs/s"] =
      benchmark::Counter(static_cast<double>(k), benchmark::Counter::kIsRate);
  state.counters["expanded"] = static_cast<double>(expanded) / std::max<size_t>(k, 1);
  if (!pool.exact.empty()) state.counters["excess"] = excess / std::max<size_t>(k, 1);
}

void BM_GedExact(benchmark::State& state) { RunGed(state, GedMode::kExact, false); }
void BM_GedBeam(benchmark::State& state) { RunGed(state, GedMode::kBeam, false); }
void BM_GedBipartite(benchmark::State& state) { RunGed(state, GedMode::kBipartite, false); }
void BM_GedExactDense(benchmark::State& state) { RunGed(state, GedMode::kExact, true); }
void BM_GedBeamDense(benchmark::State& state) { RunGed(state, GedMode::kBeam, true); }
void BM_GedBipartiteDense(benchmark::State& state) { RunGed(state, GedMode::kBipartite, true); }
BENCHMARK(BM_GedExact)->Arg(3)->Arg(5)->Arg(8)->Arg(10)->Arg(12);
BENCHMARK(BM_GedBeam)->Arg(5)->Arg(10)->Arg(20)->Arg(50);
BENCHMARK(BM_GedBipartite)->Arg(5)->Arg(10)->Arg(20)->Arg(50);
BENCHMARK(BM_GedExactDense)->Arg(6)->Arg(8)->Arg(10);
BENCHMARK(BM_GedBeamDense)->Arg(8)->Arg(10);
BENCHMARK(BM_GedBipartiteDense)->Arg(8)->Arg(10);

void BM_CanonicalForm(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::mt19937 rng(77 + n);
  std::vector<Graph> graphs;
  for (int k = 0; k < 32; ++k) graphs.push_back(KeyFrameLikeGraph(rng, n, n / 4));
  size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CanonicalForm(graphs[k++ % graphs.size()], true));
  }
}
BENCHMARK(BM_CanonicalForm)->Arg(5)->Arg(10)->Arg(50);

// --- key-frame corpus -------------------------------------------------------------------------

struct Flags {
  bool matrix = false;
  std::filesystem::path data;
  std::string dump_pairs;
  int dump_count = 200;
  // Key-frame graphs written after the analysis, or read instead of running it.
  std::string save_graphs;
  std::string graphs;
  // Only dump pairs whose graphs both have at most this many nodes (0: any).
  int dump_max_nodes = 0;
  // Skip the full matrices (sampled comparison of the modes only).
  bool sample_only = false;
  // The method preset whose analysis gives the key-frame graphs (core/method.h).
  std::string method = "thesis";
};

// Takes our flags out of argv so that Google Benchmark sees only its own.
Flags ParseFlags(int* argc, char** argv) {
  Flags flags;
  int out = 1;
  for (int i = 1; i < *argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&](std::string_view name) -> std::optional<std::string> {
      if (arg.substr(0, name.size()) == name && arg.size() > name.size() &&
          arg[name.size()] == '=') {
        return std::string(arg.substr(name.size() + 1));
      }
      return std::nullopt;
    };
    if (arg == "--matrix") {
      flags.matrix = true;
    } else if (auto v = value("--data")) {
      flags.data = *v;
    } else if (auto v = value("--dump-pairs")) {
      flags.dump_pairs = *v;
    } else if (auto v = value("--dump-count")) {
      flags.dump_count = std::atoi(v->c_str());
    } else if (auto v = value("--save-graphs")) {
      flags.save_graphs = *v;
    } else if (auto v = value("--graphs")) {
      flags.graphs = *v;
    } else if (auto v = value("--dump-max-nodes")) {
      flags.dump_max_nodes = std::atoi(v->c_str());
    } else if (auto v = value("--method")) {
      flags.method = *v;
    } else if (arg == "--sample-only") {
      flags.sample_only = true;
    } else {
      argv[out++] = argv[i];
    }
  }
  *argc = out;
  return flags;
}

std::filesystem::path DataDir(const Flags& flags) {
  if (!flags.data.empty()) return flags.data;
  if (const char* env = std::getenv("GALLOP_DATA_DIR")) return env;
  return std::filesystem::path(GALLOP_SOURCE_DIR) / ".." / "shared" / "data";
}

struct Corpus {
  std::vector<Graph> graphs;
  std::vector<std::string> source;  // animation of each graph
};

void AddAnimation(const std::string& name, const DeformingMesh& mesh,
                  const AnalysisOptions& options, Corpus& corpus) {
  const auto start = Clock::now();
  const Analysis analysis = AnalyzeMesh(mesh, options);
  int largest = 0;
  for (const KeyFrame& kf : analysis.graph.key_frames) {
    corpus.graphs.push_back(kf.graph);
    corpus.source.push_back(name);
    largest = std::max(largest, kf.graph.num_nodes());
  }
  std::printf("  %-28s %5d frames %6d triangles %4zu key frames, largest %3d nodes (%.2f s)\n",
              name.c_str(), mesh.num_frames(), mesh.num_triangles(),
              analysis.graph.key_frames.size(), largest, Seconds(start));
}

std::string GraphLine(const Graph& g) {
  std::ostringstream s;
  s << "graph " << g.num_nodes() << " ";
  if (g.num_nodes() == 0) s << "-";
  for (NodeKind k : g.kinds) s << (k == NodeKind::kRigid ? 'r' : 'd');
  s << " " << g.num_edges();
  for (const auto& [u, v] : g.edges) s << " " << u << " " << v;
  return s.str();
}

// Reads "graph" lines (as GraphLine writes them), each preceded by "source NAME".
bool ReadGraphs(const std::string& path, Corpus& corpus) {
  std::ifstream in(path);
  std::string word, source;
  while (in >> word) {
    if (word == "source") {
      in >> source;
      continue;
    }
    int n = 0, m = 0;
    std::string kinds;
    if (word != "graph" || !(in >> n >> kinds >> m)) return false;
    Graph g;
    for (int v = 0; v < n; ++v) {
      g.kinds.push_back(kinds[v] == 'd' ? NodeKind::kDeformed : NodeKind::kRigid);
      g.sizes.push_back(0);
    }
    for (int e = 0; e < m; ++e) {
      int u = 0, v = 0;
      in >> u >> v;
      g.edges.emplace_back(u, v);
    }
    corpus.graphs.push_back(std::move(g));
    corpus.source.push_back(source);
  }
  std::printf("read %zu key-frame graphs from %s\n", corpus.graphs.size(), path.c_str());
  return true;
}

Corpus LoadCorpus(const Flags& flags) {
  Corpus corpus;
  if (!flags.graphs.empty()) {
    if (!ReadGraphs(flags.graphs, corpus)) std::printf("%s: malformed\n", flags.graphs.c_str());
    return corpus;
  }
  absl::StatusOr<MethodOptions> method = MethodByName(flags.method);
  if (!method.ok()) {
    std::fprintf(stderr, "ged_bench: %s\n", std::string(method.status().message()).c_str());
    std::exit(2);
  }
  std::printf("key-frame graphs of method %s\n", method->name.c_str());
  const std::filesystem::path dir = DataDir(flags);
  std::vector<std::filesystem::path> objs;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".obj") objs.push_back(entry.path());
  }
  std::sort(objs.begin(), objs.end());
  std::printf("real animations in %s: %zu\n", dir.c_str(), objs.size());
  for (const auto& obj : objs) {
    absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(obj);
    if (!mesh.ok()) {
      std::printf("  %s: %s\n", obj.c_str(), std::string(mesh.status().message()).c_str());
      continue;
    }
    AddAnimation(obj.stem().string(), *mesh, method->analysis, corpus);
  }
  const auto start = Clock::now();
  const std::vector<synthetic::SyntheticAnimation> library = synthetic::GenerateSyntheticLibrary();
  std::printf("synthetic library: %zu animations (generated in %.2f s)\n", library.size(),
              Seconds(start));
  for (const auto& animation : library) {
    AddAnimation(animation.name, animation.mesh, method->analysis, corpus);
  }
  if (!flags.save_graphs.empty()) {
    std::ofstream out(flags.save_graphs);
    for (size_t k = 0; k < corpus.graphs.size(); ++k) {
      out << "source " << corpus.source[k] << "\n" << GraphLine(corpus.graphs[k]) << "\n";
    }
  }
  return corpus;
}

// Our time per call, repeated until 2 ms have passed so that microsecond calls are resolved.
double TimePerCall(const Graph& a, const Graph& b, const GedOptions& options, GedResult* result) {
  const auto start = Clock::now();
  int64_t calls = 0;
  do {
    *result = GraphEditDistance(a, b, options);
    ++calls;
  } while (Seconds(start) < 2e-3);
  return Seconds(start) / calls;
}

const char* ModeName(GedMode mode) {
  switch (mode) {
    case GedMode::kAuto:
      return "auto";
    case GedMode::kExact:
      return "exact";
    case GedMode::kBeam:
      return "beam";
    case GedMode::kBipartite:
      return "bipartite";
  }
  return "?";
}

int DumpPairs(const Flags& flags, const std::vector<Graph>& graphs) {
  std::ofstream out(flags.dump_pairs);
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", flags.dump_pairs.c_str());
    return 1;
  }
  out << "# gallop-ged-pairs 1\n"
         "# pair <index> <distance> <mode> <exact 0|1> <seconds per call>, then two lines\n"
         "# graph <nodes> <kinds r|d per node, '-' if none> <edges> <u v>...\n";
  std::vector<const Graph*> pool;
  for (const Graph& g : graphs) {
    if (flags.dump_max_nodes <= 0 || g.num_nodes() <= flags.dump_max_nodes) pool.push_back(&g);
  }
  if (pool.empty()) {
    std::fprintf(stderr, "no graph has at most %d nodes\n", flags.dump_max_nodes);
    return 1;
  }
  std::mt19937 rng(4242);
  std::uniform_int_distribution<size_t> pick(0, pool.size() - 1);
  const GedOptions options;  // the service default: exact up to 10 nodes, beam above
  double total = 0;
  for (int k = 0; k < flags.dump_count; ++k) {
    const Graph& a = *pool[pick(rng)];
    const Graph& b = *pool[pick(rng)];
    GedResult r;
    const double seconds = TimePerCall(a, b, options, &r);
    total += seconds;
    out << "pair " << k << " " << r.distance << " " << ModeName(r.mode) << " " << r.exact << " "
        << seconds << "\n"
        << GraphLine(a) << "\n"
        << GraphLine(b) << "\n";
  }
  std::printf("wrote %d pairs to %s (our mean %.3g s per pair)\n", flags.dump_count,
              flags.dump_pairs.c_str(), total / std::max(flags.dump_count, 1));
  return 0;
}

int RunMatrix(const Flags& flags) {
  const Corpus corpus = LoadCorpus(flags);
  const std::vector<Graph>& graphs = corpus.graphs;
  std::map<std::string, int> distinct_index;
  std::vector<Graph> distinct;
  std::map<int, int> nodes_histogram;
  for (const Graph& g : graphs) {
    if (distinct_index.try_emplace(CanonicalForm(g, false), distinct.size()).second) {
      distinct.push_back(g);
      ++nodes_histogram[g.num_nodes()];
    }
  }
  {
    const auto start = Clock::now();
    size_t total = 0;
    for (const Graph& g : graphs) total += CanonicalForm(g, false).size();
    std::printf("\ncanonical forms: %.1f us per key-frame graph (%zu characters in all)\n",
                1e6 * Seconds(start) / std::max<size_t>(graphs.size(), 1), total);
  }
  std::printf("key-frame graphs: %zu, distinct (canonical form, kinds ignored): %zu\n",
              graphs.size(), distinct.size());
  std::printf("distinct graphs by node count:");
  for (const auto& [n, count] : nodes_histogram) std::printf(" %d:%d", n, count);
  std::printf("\n");
  const GedOptions options;
  int beam_pairs = 0;
  for (size_t i = 0; i < distinct.size(); ++i) {
    for (size_t j = i + 1; j < distinct.size(); ++j) {
      if (std::max(distinct[i].num_nodes(), distinct[j].num_nodes()) > options.exact_max_nodes) {
        ++beam_pairs;
      }
    }
  }
  const int64_t distinct_pairs =
      static_cast<int64_t>(distinct.size()) * (static_cast<int64_t>(distinct.size()) - 1) / 2;
  std::printf("distinct unordered pairs: %lld (beam: %d, exact: %lld)\n",
              static_cast<long long>(distinct_pairs), beam_pairs,
              static_cast<long long>(distinct_pairs - beam_pairs));

  {
    // The modes side by side on a fixed sample of distinct pairs.
    std::mt19937 rng(555);
    std::uniform_int_distribution<size_t> pick(0, distinct.size() - 1);
    std::vector<std::pair<int, int>> sample;
    for (int k = 0; k < 300; ++k) sample.emplace_back(pick(rng), pick(rng));
    struct Variant {
      const char* name;
      GedOptions options;
    };
    std::vector<Variant> variants(6);
    variants[4] = {"beam w=20", {}};
    variants[4].options.mode = GedMode::kBeam;
    variants[4].options.beam_width = 20;
    variants[5] = {"beam w=40", {}};
    variants[5].options.mode = GedMode::kBeam;
    variants[5].options.beam_width = 40;
    variants[0] = {"bipartite", {}};
    variants[0].options.mode = GedMode::kBipartite;
    variants[1] = {"beam w=1", {}};
    variants[1].options.mode = GedMode::kBeam;
    variants[1].options.beam_width = 1;
    variants[2] = {"beam w=10", {}};
    variants[2].options.mode = GedMode::kBeam;
    variants[3] = {"auto (default)", {}};
    std::printf("sample of %zu distinct pairs (mean nodes %.1f):\n", sample.size(), [&] {
      double sum = 0;
      for (const auto& [i, j] : sample) sum += distinct[i].num_nodes() + distinct[j].num_nodes();
      return sum / (2.0 * sample.size());
    }());
    std::vector<double> reference;
    for (const Variant& variant : variants) {
      const auto start = Clock::now();
      double sum = 0, lower = 0, expanded = 0;
      int proven = 0, better = 0, worse = 0;
      for (size_t k = 0; k < sample.size(); ++k) {
        const GedResult r = GraphEditDistance(distinct[sample[k].first], distinct[sample[k].second],
                                              variant.options);
        sum += r.distance;
        lower += r.lower_bound;
        expanded += r.nodes_expanded;
        proven += r.exact ? 1 : 0;
        if (reference.size() < sample.size()) {
          reference.push_back(r.distance);
        } else {
          better += r.distance < reference[k] ? 1 : 0;
          worse += r.distance > reference[k] ? 1 : 0;
        }
      }
      const double seconds = Seconds(start);
      std::printf(
          "  %-15s %8.1f us/pair  mean distance %.2f  mean lower bound %.2f  proven %d"
          "  vs bipartite: %d lower, %d higher  expanded %.0f\n",
          variant.name, 1e6 * seconds / sample.size(), sum / sample.size(), lower / sample.size(),
          proven, better, worse, expanded / sample.size());
    }
  }
  if (flags.sample_only) return flags.dump_pairs.empty() ? 0 : DumpPairs(flags, distinct);
  {
    GedCache cache(options);
    const auto start = Clock::now();
    const Eigen::MatrixXd m = cache.Matrix(graphs, graphs);
    const double seconds = Seconds(start);
    std::printf(
        "full %zu x %zu matrix through a fresh GedCache (2 threads): %.3f s, %lld "
        "computed, %lld served from the cache, max distance %.0f\n",
        graphs.size(), graphs.size(), seconds, static_cast<long long>(cache.misses()),
        static_cast<long long>(cache.hits()), m.maxCoeff());
  }
  if (!flags.dump_pairs.empty()) return DumpPairs(flags, distinct);
  return 0;
}

}  // namespace
}  // namespace gallop

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const gallop::Flags flags = gallop::ParseFlags(&argc, argv);
  if (flags.matrix) return gallop::RunMatrix(flags);
  if (!flags.dump_pairs.empty()) {
    std::mt19937 rng(99);
    std::vector<gallop::Graph> graphs;
    for (int k = 0; k < 400; ++k) {
      graphs.push_back(gallop::KeyFrameLikeGraph(rng, 2 + k % 9, (2 + k % 9) / 4));
    }
    return gallop::DumpPairs(flags, graphs);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
