#include "core/similarity/motion_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/coding.h"
#include "core/similarity/graph_edit_distance.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// testing::MakeGraph with node 0 deformed and sizes that vary, which the default distance
// ignores.
Graph MakeGraph(int n, std::vector<std::pair<int32_t, int32_t>> edges) {
  Graph g = testing::MakeGraph(n, std::move(edges), "d");
  for (int i = 0; i < n; ++i) g.sizes[i] = 10 + 3 * i;
  return g;
}

Graph Path(int n) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int i = 0; i + 1 < n; ++i) edges.emplace_back(i, i + 1);
  return MakeGraph(n, edges);
}

Graph Star(int leaves) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int i = 1; i <= leaves; ++i) edges.emplace_back(0, i);
  return MakeGraph(leaves + 1, edges);
}

// The complete graph on n nodes, minus its first `missing` edges.
Graph Dense(int n, int missing) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int u = 0; u < n; ++u) {
    for (int v = u + 1; v < n; ++v) edges.emplace_back(u, v);
  }
  edges.erase(edges.begin(), edges.begin() + missing);
  return MakeGraph(n, edges);
}

// The graph with node i renamed new_index[i] (kinds and sizes follow), sizes changed too.
Graph Relabel(const Graph& g, const std::vector<int>& new_index) {
  Graph out;
  out.kinds.resize(g.num_nodes());
  out.sizes.resize(g.num_nodes());
  for (int i = 0; i < g.num_nodes(); ++i) {
    out.kinds[new_index[i]] = g.kinds[i];
    out.sizes[new_index[i]] = g.sizes[i] * 2 + 1;
  }
  for (auto [u, v] : g.edges) {
    u = new_index[u];
    v = new_index[v];
    out.edges.emplace_back(std::min(u, v), std::max(u, v));
  }
  std::sort(out.edges.begin(), out.edges.end());
  return out;
}

// Node i -> (i * step + shift) mod n, a permutation when step is coprime with n.
std::vector<int> Rotation(int n, int step, int shift) {
  std::vector<int> p(n);
  for (int i = 0; i < n; ++i) p[i] = (i * step + shift) % n;
  return p;
}

constexpr int kFamilies = 4;

// Four clearly separated families (tiny, paths, stars, near-complete): intra-family edit
// distances 1-2, inter-family 8 or more. The first eight graphs are the distinct ones (two per
// family, families in order 0..3 twice); then repeats and relabelled isomorphs.
struct Corpus {
  std::vector<Graph> graphs;
  std::vector<int> family;
};

Corpus FamilyCorpus() {
  Corpus c;
  const auto add = [&](Graph g, int family) {
    c.graphs.push_back(std::move(g));
    c.family.push_back(family);
  };
  add(Path(1), 0);
  add(Path(6), 1);
  add(Star(8), 2);
  add(Dense(5, 0), 3);
  add(Path(2), 0);
  add(Path(7), 1);
  add(Star(9), 2);
  add(Dense(5, 1), 3);
  add(Relabel(Path(7), Rotation(7, 3, 2)), 1);
  add(Relabel(Star(9), Rotation(10, 7, 4)), 2);
  add(Relabel(Dense(5, 1), Rotation(5, 2, 1)), 3);
  add(Path(2), 0);
  add(Path(6), 1);
  add(Dense(5, 0), 3);
  return c;
}

MotionModelOptions FamilyOptions() {
  MotionModelOptions options;
  options.num_clusters = kFamilies;
  return options;
}

MotionModel TrainFamilies(const MotionModelOptions& options = FamilyOptions()) {
  auto model = MotionModel::Train(FamilyCorpus().graphs, options);
  EXPECT_THAT(model, IsOk());
  return *std::move(model);
}

// Each family's graphs share one label and different families have different labels.
void ExpectFamiliesSeparated(const std::vector<int>& labels, const std::vector<int>& family) {
  ASSERT_EQ(labels.size(), family.size());
  std::vector<int> label_of_family(kFamilies, -1);
  for (size_t i = 0; i < labels.size(); ++i) {
    int& expected = label_of_family[family[i]];
    if (expected < 0) expected = labels[i];
    EXPECT_EQ(labels[i], expected) << "graph " << i << " of family " << family[i];
  }
  EXPECT_EQ(std::set<int>(label_of_family.begin(), label_of_family.end()).size(),
            static_cast<size_t>(kFamilies));
}

std::filesystem::path V1BlobPath() {
  return std::filesystem::path(GALLOP_TESTDATA_DIR) / "motion_model_v1.bin";
}

TEST(MotionModelTest, EachFamilyFallsInOneCluster) {
  const Corpus corpus = FamilyCorpus();
  const MotionModel model = TrainFamilies();
  EXPECT_EQ(model.num_clusters(), kFamilies);
  ExpectFamiliesSeparated(model.training_labels(), corpus.family);
  // Clusters are numbered by first appearance, and the families first appear in order 0..3.
  for (int f = 0; f < kFamilies; ++f) EXPECT_EQ(model.training_labels()[f], f);
}

TEST(MotionModelTest, StatsDescribeTheTraining) {
  const Corpus corpus = FamilyCorpus();
  const MotionModel model = TrainFamilies();
  const TrainingStats& s = model.stats();
  EXPECT_EQ(s.num_graphs, static_cast<int>(corpus.graphs.size()));
  EXPECT_EQ(s.num_distinct_graphs, 8);
  EXPECT_EQ(s.num_prototypes, 8);
  EXPECT_FALSE(s.prototypes_capped);
  EXPECT_EQ(s.pca_components, model.pca().components());
  EXPECT_GE(s.explained_variance, 0.95);
  EXPECT_EQ(s.num_clusters_requested, kFamilies);
  EXPECT_EQ(s.num_clusters, kFamilies);
  EXPECT_EQ(s.num_distinct_points, 8);
  EXPECT_EQ(s.restart_inertia.size(), 10u);
  EXPECT_EQ(s.inertia, *std::min_element(s.restart_inertia.begin(), s.restart_inertia.end()));
  EXPECT_EQ(s.inertia, s.restart_inertia[s.best_restart]);
  ASSERT_EQ(s.cluster_sizes.size(), static_cast<size_t>(kFamilies));
  EXPECT_EQ(s.cluster_sizes[0], 3);  // Path(1), Path(2) twice
  EXPECT_EQ(s.cluster_sizes[1], 4);
  EXPECT_EQ(s.cluster_sizes[2], 3);
  EXPECT_EQ(s.cluster_sizes[3], 4);
  EXPECT_FALSE(s.iterations.empty());
}

TEST(MotionModelTest, PrototypesAreTheDistinctGraphsInOrderOfFirstAppearance) {
  const Corpus corpus = FamilyCorpus();
  const MotionModel model = TrainFamilies();
  ASSERT_EQ(model.prototypes().size(), 8u);
  for (int p = 0; p < 8; ++p) EXPECT_EQ(model.prototypes()[p], corpus.graphs[p]) << p;
}

TEST(MotionModelTest, LabelOfATrainingGraphEqualsItsTrainingLabel) {
  const Corpus corpus = FamilyCorpus();
  const MotionModel model = TrainFamilies();
  EXPECT_EQ(model.Label(corpus.graphs), model.training_labels());
  GedCache cache(model.options().ged);
  for (size_t i = 0; i < corpus.graphs.size(); ++i) {
    EXPECT_EQ(model.Label(corpus.graphs[i]), model.training_labels()[i]) << i;
    EXPECT_EQ(model.Label(corpus.graphs[i], &cache), model.training_labels()[i]) << i;
  }
}

TEST(MotionModelTest, UnseenIsomorphOfATrainingGraphGetsItsLabel) {
  const Corpus corpus = FamilyCorpus();
  const MotionModel model = TrainFamilies();
  const struct {
    int training_index;
    std::vector<int> relabelling;
  } cases[] = {{1, Rotation(6, 5, 3)}, {2, Rotation(9, 2, 5)}, {7, Rotation(5, 3, 4)}, {4, {1, 0}}};
  for (const auto& c : cases) {
    const Graph unseen = Relabel(corpus.graphs[c.training_index], c.relabelling);
    ASSERT_NE(unseen, corpus.graphs[c.training_index]);
    EXPECT_EQ(model.Label(unseen), model.training_labels()[c.training_index])
        << "isomorph of graph " << c.training_index;
  }
}

TEST(MotionModelTest, UnseenFamilyMemberJoinsItsFamily) {
  const MotionModel model = TrainFamilies();
  EXPECT_EQ(model.Label(Path(8)), 1);
  EXPECT_EQ(model.Label(Star(7)), 2);
}

TEST(MotionModelTest, EmbeddingIsTheDistanceToEachPrototype) {
  const MotionModel model = TrainFamilies();
  const Graph g = Path(4);
  const Eigen::VectorXd e = model.Embed(g);
  ASSERT_EQ(e.size(), static_cast<Eigen::Index>(model.prototypes().size()));
  for (size_t p = 0; p < model.prototypes().size(); ++p) {
    EXPECT_EQ(e[p], GraphEditDistance(g, model.prototypes()[p], model.options().ged).distance);
    EXPECT_EQ(model.Embed(model.prototypes()[p])[p], 0);
  }
  EXPECT_EQ(e[0], 3 + 3);  // Path(1) -> Path(4): three nodes and three edges inserted
}

TEST(MotionModelTest, AffinityIsSymmetricWithTheMeanDistanceOnTheDiagonal) {
  const MotionModel model = TrainFamilies();
  const int k = model.num_clusters();
  const ScoringScheme& scoring = model.scoring();
  ASSERT_EQ(scoring.substitution.rows(), k);
  ASSERT_EQ(scoring.substitution.cols(), k);
  Eigen::MatrixXd distance(k, k);
  for (int a = 0; a < k; ++a) {
    for (int b = 0; b < k; ++b) {
      distance(a, b) = (model.centres().row(a) - model.centres().row(b)).norm();
    }
  }
  const double mean = distance.mean();
  EXPECT_GT(mean, 0);
  EXPECT_NEAR(model.stats().mean_cluster_distance, mean, 1e-12 * mean);
  EXPECT_EQ(scoring.gap, model.options().gap_beta * model.stats().mean_cluster_distance);
  for (int a = 0; a < k; ++a) {
    EXPECT_EQ(scoring.substitution(a, a), model.stats().mean_cluster_distance);
    for (int b = 0; b < k; ++b) {
      EXPECT_EQ(scoring.substitution(a, b), scoring.substitution(b, a));
      EXPECT_NEAR(scoring.substitution(a, b), mean - distance(a, b), 1e-12 * mean);
      if (a != b) {
        EXPECT_LT(scoring.substitution(a, b), scoring.substitution(a, a));
      }
    }
  }
}

TEST(MotionModelTest, ClusterCountIsClampedToTheDistinctGraphs) {
  const std::vector<Graph> graphs = {Path(1), Path(3), Path(1), Path(3)};
  auto model = MotionModel::Train(graphs);  // K = 8 by default
  ASSERT_THAT(model, IsOk());
  EXPECT_EQ(model->num_clusters(), 2);
  EXPECT_EQ(model->stats().num_clusters_requested, 8);
  EXPECT_EQ(model->stats().num_clusters, 2);
  EXPECT_EQ(model->training_labels(), (std::vector<int>{0, 1, 0, 1}));
}

TEST(MotionModelTest, SingleDistinctGraphGivesOneClusterAndZeroScoring) {
  const std::vector<Graph> graphs = {Star(3), Star(3)};
  auto model = MotionModel::Train(graphs);
  ASSERT_THAT(model, IsOk());
  EXPECT_EQ(model->num_clusters(), 1);
  EXPECT_EQ(model->pca().components(), 1);
  EXPECT_EQ(model->scoring().substitution(0, 0), 0);
  EXPECT_EQ(model->scoring().gap, 0);
  EXPECT_EQ(model->Label(Path(5)), 0);
}

TEST(MotionModelTest, FarthestPointSelectionCapsThePrototypes) {
  const Corpus corpus = FamilyCorpus();
  MotionModelOptions options = FamilyOptions();
  options.max_prototypes = 4;
  const MotionModel model = TrainFamilies(options);
  ASSERT_EQ(model.prototypes().size(), 4u);
  EXPECT_TRUE(model.stats().prototypes_capped);
  EXPECT_EQ(model.prototypes()[0], corpus.graphs[0]);
  // Farthest-point selection over four separated families picks one graph from each.
  std::set<int> families;
  for (const Graph& p : model.prototypes()) {
    const auto it = std::find(corpus.graphs.begin(), corpus.graphs.end(), p);
    ASSERT_NE(it, corpus.graphs.end());
    families.insert(corpus.family[it - corpus.graphs.begin()]);
  }
  EXPECT_EQ(families.size(), 4u);
  double radius = 0;
  for (const Graph& g : corpus.graphs) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Graph& p : model.prototypes()) {
      nearest = std::min(nearest, GraphEditDistance(g, p, options.ged).distance);
    }
    radius = std::max(radius, nearest);
  }
  EXPECT_EQ(model.stats().prototype_radius, radius);
  EXPECT_LE(radius, 2);
  ExpectFamiliesSeparated(model.training_labels(), corpus.family);
}

TEST(MotionModelTest, ThesisEmbeddingUsesEveryTrainingGraphAsPrototype) {
  const Corpus corpus = FamilyCorpus();
  MotionModelOptions options = FamilyOptions();
  options.distinct_prototypes = false;
  const MotionModel model = TrainFamilies(options);
  EXPECT_EQ(model.prototypes(), corpus.graphs);
  ExpectFamiliesSeparated(model.training_labels(), corpus.family);
  EXPECT_EQ(model.Label(corpus.graphs), model.training_labels());
}

TEST(MotionModelTest, FixedComponentCountIsUsed) {
  MotionModelOptions options = FamilyOptions();
  options.pca_components = 2;
  const MotionModel model = TrainFamilies(options);
  EXPECT_EQ(model.pca().components(), 2);
  EXPECT_EQ(model.centres().cols(), 2);
}

TEST(MotionModelTest, TrainingIsDeterministicWithOrWithoutASharedCache) {
  const Corpus corpus = FamilyCorpus();
  const MotionModelOptions options = FamilyOptions();
  GedCache cache(options.ged);
  cache.Matrix(corpus.graphs, std::vector<Graph>{Path(3), Star(2)});  // unrelated warm-up
  auto with_cache = MotionModel::Train(corpus.graphs, options, &cache);
  ASSERT_THAT(with_cache, IsOk());
  EXPECT_EQ(with_cache->Serialize(), TrainFamilies(options).Serialize());
  EXPECT_EQ(with_cache->Serialize(), TrainFamilies(options).Serialize());
}

TEST(MotionModelTest, CacheWithOtherGedOptionsIsRejectedByTrainAndIgnoredByLabel) {
  const Corpus corpus = FamilyCorpus();
  GedOptions other;
  other.node_kind_cost = true;
  GedCache cache(other);
  auto model = MotionModel::Train(corpus.graphs, FamilyOptions(), &cache);
  EXPECT_THAT(model, StatusIs(absl::StatusCode::kInvalidArgument));
  const MotionModel trained = TrainFamilies();
  EXPECT_EQ(trained.Label(corpus.graphs, &cache), trained.training_labels());
  EXPECT_EQ(cache.hits() + cache.misses(), 0);
}

TEST(MotionModelTest, TrainRejectsInvalidInput) {
  const std::vector<Graph> good = {Path(2), Path(4)};
  Graph sizes_mismatch = Path(3);
  sizes_mismatch.sizes.pop_back();
  Graph reversed_edge = Path(3);
  reversed_edge.edges[0] = {1, 0};
  Graph unsorted = Path(4);
  std::swap(unsorted.edges[0], unsorted.edges[2]);
  Graph out_of_range = Path(3);
  out_of_range.edges.back() = {1, 3};
  Graph repeated = Path(3);
  repeated.edges.push_back(repeated.edges.back());
  const auto with = [](auto change) {
    MotionModelOptions o;
    change(o);
    return o;
  };
  const struct {
    const char* name;
    std::vector<Graph> graphs;
    MotionModelOptions options;
  } cases[] = {
      {"empty training set", {}, {}},
      {"sizes mismatch", {Path(2), sizes_mismatch}, {}},
      {"reversed edge", {reversed_edge}, {}},
      {"unsorted edges", {unsorted}, {}},
      {"edge out of range", {out_of_range}, {}},
      {"repeated edge", {repeated}, {}},
      {"num_clusters 0", good, with([](auto& o) { o.num_clusters = 0; })},
      {"pca_variance 0", good, with([](auto& o) { o.pca_variance = 0; })},
      {"pca_variance 1.5", good, with([](auto& o) { o.pca_variance = 1.5; })},
      {"pca_components -1", good, with([](auto& o) { o.pca_components = -1; })},
      {"max_prototypes 0", good, with([](auto& o) { o.max_prototypes = 0; })},
      {"kmeans_restarts 0", good, with([](auto& o) { o.kmeans_restarts = 0; })},
      {"kmeans_max_iterations 0", good, with([](auto& o) { o.kmeans_max_iterations = 0; })},
      {"gap_beta -1", good, with([](auto& o) { o.gap_beta = -1; })},
      {"gap_beta nan", good, with([](auto& o) { o.gap_beta = std::nan(""); })},
  };
  for (const auto& c : cases) {
    auto model = MotionModel::Train(c.graphs, c.options);
    EXPECT_THAT(model, StatusIs(absl::StatusCode::kInvalidArgument)) << c.name;
  }
}

TEST(MotionModelTest, SerializeRoundTripIsBitIdentical) {
  const Corpus corpus = FamilyCorpus();
  const MotionModel model = TrainFamilies();
  const std::string blob = model.Serialize();
  auto copy = MotionModel::Deserialize(blob);
  ASSERT_THAT(copy, IsOk());
  EXPECT_EQ(copy->Serialize(), blob);
  EXPECT_EQ(copy->prototypes(), model.prototypes());
  EXPECT_EQ(copy->centres(), model.centres());
  EXPECT_EQ(copy->pca().mean, model.pca().mean);
  EXPECT_EQ(copy->pca().basis, model.pca().basis);
  EXPECT_EQ(copy->pca().eigenvalues, model.pca().eigenvalues);
  EXPECT_EQ(copy->scoring().substitution, model.scoring().substitution);
  EXPECT_EQ(copy->scoring().gap, model.scoring().gap);
  EXPECT_EQ(copy->training_labels(), model.training_labels());
  EXPECT_EQ(copy->stats(), model.stats());
  EXPECT_EQ(copy->options().seed, model.options().seed);
  EXPECT_EQ(copy->Label(corpus.graphs), model.training_labels());
  for (const Graph& g : {Path(3), Path(9), Star(4), Dense(6, 3)}) {
    EXPECT_EQ(copy->Label(g), model.Label(g));
  }
}

TEST(MotionModelTest, SerializeRoundTripKeepsEveryOption) {
  MotionModelOptions options = FamilyOptions();
  options.pca_variance = 0.8;
  options.max_prototypes = 5;
  options.kmeans_restarts = 3;
  options.kmeans_max_iterations = 17;
  options.seed = 0xFEDCBA9876543210ull;
  options.gap_beta = 0.25;
  options.distinct_prototypes = false;
  options.ged.mode = GedMode::kBeam;
  options.ged.exact_max_nodes = 7;
  options.ged.beam_width = 4;
  options.ged.node_kind_cost = true;
  const MotionModel model = TrainFamilies(options);
  auto copy = MotionModel::Deserialize(model.Serialize());
  ASSERT_THAT(copy, IsOk());
  const MotionModelOptions& o = copy->options();
  EXPECT_EQ(o.num_clusters, options.num_clusters);
  EXPECT_EQ(o.pca_variance, options.pca_variance);
  EXPECT_EQ(o.pca_components, options.pca_components);
  EXPECT_EQ(o.max_prototypes, options.max_prototypes);
  EXPECT_EQ(o.kmeans_restarts, options.kmeans_restarts);
  EXPECT_EQ(o.kmeans_max_iterations, options.kmeans_max_iterations);
  EXPECT_EQ(o.seed, options.seed);
  EXPECT_EQ(o.gap_beta, options.gap_beta);
  EXPECT_EQ(o.distinct_prototypes, options.distinct_prototypes);
  EXPECT_EQ(o.ged.mode, options.ged.mode);
  EXPECT_EQ(o.ged.exact_max_nodes, options.ged.exact_max_nodes);
  EXPECT_EQ(o.ged.beam_width, options.ged.beam_width);
  EXPECT_EQ(o.ged.node_kind_cost, options.ged.node_kind_cost);
  EXPECT_EQ(copy->Serialize(), model.Serialize());
}

TEST(MotionModelTest, BlobStartsWithMagicAndLittleEndianVersion) {
  const std::string blob = TrainFamilies().Serialize();
  ASSERT_GT(blob.size(), 12u);
  EXPECT_EQ(blob.substr(0, 8), "GLPMODEL");
  EXPECT_EQ(blob.substr(8, 4), std::string("\x02\x00\x00\x00", 4));
}

TEST(MotionModelTest, EveryTruncationIsDataLoss) {
  const std::string blob = TrainFamilies().Serialize();
  for (size_t length = 0; length < blob.size(); ++length) {
    auto model = MotionModel::Deserialize(std::string_view(blob).substr(0, length));
    ASSERT_THAT(model, StatusIs(absl::StatusCode::kDataLoss)) << "length " << length;
  }
  auto in_version = MotionModel::Deserialize(std::string_view(blob).substr(0, 10));
  EXPECT_NE(in_version.status().message().find("field version"), std::string::npos)
      << in_version.status();
  auto in_prototypes = MotionModel::Deserialize(std::string_view(blob).substr(0, 80));
  EXPECT_NE(in_prototypes.status().message().find("field prototypes"), std::string::npos)
      << in_prototypes.status();
  auto in_checksum = MotionModel::Deserialize(std::string_view(blob).substr(0, blob.size() - 2));
  EXPECT_NE(in_checksum.status().message().find("field checksum"), std::string::npos)
      << in_checksum.status();
}

TEST(MotionModelTest, EveryCorruptByteIsDataLoss) {
  const std::string blob = TrainFamilies().Serialize();
  for (size_t i = 0; i < blob.size(); ++i) {
    for (const unsigned char flip : {0x01, 0x80, 0xFF}) {
      std::string corrupt = blob;
      corrupt[i] = static_cast<char>(corrupt[i] ^ flip);
      auto model = MotionModel::Deserialize(corrupt);
      ASSERT_THAT(model, StatusIs(absl::StatusCode::kDataLoss))
          << "byte " << i << " xor " << int{flip};
    }
  }
}

TEST(MotionModelTest, ChecksumMismatchIsNamed) {
  std::string blob = TrainFamilies().Serialize();
  // The last double before the checksum is stats.mean_cluster_distance: any value is plausible.
  blob[blob.size() - 5] ^= 0x01;
  auto model = MotionModel::Deserialize(blob);
  EXPECT_THAT(model, StatusIs(absl::StatusCode::kDataLoss, HasSubstr("checksum")));
}

TEST(MotionModelTest, UnknownVersionIsDataLossNamingTheVersion) {
  const std::string blob = TrainFamilies().Serialize();
  for (const uint32_t version : {0u, 3u, 0x01000000u}) {
    std::string future = blob;
    for (int b = 0; b < 4; ++b) future[8 + b] = static_cast<char>((version >> (8 * b)) & 0xFF);
    auto model = MotionModel::Deserialize(future);
    EXPECT_THAT(model, StatusIs(absl::StatusCode::kDataLoss));
    EXPECT_NE(model.status().message().find("version " + std::to_string(version)),
              std::string::npos)
        << model.status();
  }
}

TEST(MotionModelTest, BadMagicAndTrailingBytesAreDataLoss) {
  const std::string blob = TrainFamilies().Serialize();
  std::string other = blob;
  other[0] = 'X';
  EXPECT_THAT(MotionModel::Deserialize(other), StatusIs(absl::StatusCode::kDataLoss));
  auto trailing = MotionModel::Deserialize(blob + std::string(1, '\0'));
  EXPECT_THAT(trailing, StatusIs(absl::StatusCode::kDataLoss, HasSubstr("after the checksum")));
  EXPECT_THAT(MotionModel::Deserialize(""), StatusIs(absl::StatusCode::kDataLoss));
}

// Appends little-endian fields in the model blob's layout.
class LittleEndian {
 public:
  LittleEndian& U8(uint8_t v) {
    out_.push_back(static_cast<char>(v));
    return *this;
  }
  LittleEndian& U32(uint32_t v) {
    PutFixed32(&out_, v);
    return *this;
  }
  LittleEndian& U64(uint64_t v) {
    PutFixed64(&out_, v);
    return *this;
  }
  LittleEndian& F64(double v) {
    PutDouble(&out_, v);
    return *this;
  }
  std::string& data() { return out_; }

 private:
  std::string out_;
};

// A cluster count that the k x 1 centres fit but the k x k substitution matrix (8 TB) does not
// must be refused before anything of size k x k is allocated.
TEST(MotionModelTest, ClusterCountWhoseSubstitutionMatrixCannotFitIsDataLoss) {
  constexpr uint32_t kClusters = 1u << 20;
  LittleEndian w;
  w.data() = "GLPMODEL";
  w.U32(1);
  // Options: num_clusters, pca_variance, pca_components, max_prototypes, kmeans_restarts,
  // kmeans_max_iterations, seed, gap_beta, distinct_prototypes, ged mode, exact_max_nodes,
  // beam_width, node_kind_cost.
  w.U32(1u << 30).F64(0.9).U32(0).U32(200).U32(1).U32(10).U64(0).F64(0).U8(0).U8(0).U32(8);
  w.U32(16).U8(0);
  // One prototype: one rigid node of size 1, no edges.
  w.U32(1).U32(1).U8(0).U32(1).U32(0);
  // PCA: dimension 1, one component; mean, eigenvalue, basis.
  w.U32(1).U32(1).F64(0).F64(1).F64(1);
  w.U32(kClusters);
  w.data().append(size_t{8} * kClusters, '\0');  // the k x 1 centres, all 0.0
  auto model = MotionModel::Deserialize(w.data());
  ASSERT_THAT(model, StatusIs(absl::StatusCode::kDataLoss, HasSubstr("field centres")));
  EXPECT_NE(model.status().message().find("1048576 x 1048576 substitution matrix"),
            std::string::npos)
      << model.status();
}

// Regenerates tests/testdata/motion_model_v1.bin; run by hand only when the v1 fixture must be
// rebuilt (never once a later format exists):
//   motion_model_test --gtest_also_run_disabled_tests --gtest_filter='*WriteVersion1Blob'
TEST(MotionModelTest, DISABLED_WriteVersion1Blob) {
  ASSERT_EQ(MotionModel::kFormatVersion, 1u);
  const std::string blob = TrainFamilies().Serialize();
  std::ofstream out(V1BlobPath(), std::ios::binary | std::ios::trunc);
  out.write(blob.data(), static_cast<std::streamsize>(blob.size()));
  ASSERT_TRUE(out.good()) << V1BlobPath();
}

TEST(MotionModelTest, ReadsTheCheckedInVersion1Blob) {
  std::ifstream in(V1BlobPath(), std::ios::binary);
  ASSERT_TRUE(in.good()) << "missing fixture " << V1BlobPath();
  const std::string blob((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(blob.substr(8, 4), std::string("\x01\x00\x00\x00", 4)) << "fixture is not version 1";
  auto model = MotionModel::Deserialize(blob);
  ASSERT_THAT(model, IsOk());

  const Corpus corpus = FamilyCorpus();
  const MotionModelOptions defaults;
  EXPECT_EQ(model->options().num_clusters, kFamilies);
  EXPECT_EQ(model->options().seed, defaults.seed);
  EXPECT_EQ(model->options().pca_variance, defaults.pca_variance);
  EXPECT_EQ(model->options().kmeans_restarts, defaults.kmeans_restarts);
  EXPECT_EQ(model->options().gap_beta, defaults.gap_beta);
  EXPECT_EQ(model->options().ged.mode, defaults.ged.mode);
  EXPECT_EQ(model->num_clusters(), kFamilies);
  ASSERT_EQ(model->prototypes().size(), 8u);
  for (int p = 0; p < 8; ++p) EXPECT_EQ(model->prototypes()[p], corpus.graphs[p]) << p;
  EXPECT_EQ(model->stats().num_graphs, static_cast<int>(corpus.graphs.size()));
  EXPECT_EQ(model->pca().dimension(), 8);
  EXPECT_GE(model->stats().explained_variance, 0.95);
  ExpectFamiliesSeparated(model->training_labels(), corpus.family);
  for (int f = 0; f < kFamilies; ++f) EXPECT_EQ(model->training_labels()[f], f);
  // The stored projection and centres still label the corpus as they did when written.
  EXPECT_EQ(model->Label(corpus.graphs), model->training_labels());
  EXPECT_EQ(model->Label(Path(8)), 1);
  EXPECT_EQ(model->scoring().substitution(0, 0), model->stats().mean_cluster_distance);
  EXPECT_DOUBLE_EQ(model->scoring().gap, model->stats().mean_cluster_distance / 6);
  if (MotionModel::kFormatVersion == 1) {
    // While this build writes v1, re-serialising reproduces the fixture byte for byte.
    EXPECT_EQ(model->Serialize(), blob);
  }
}

TEST(LabelPairTest, EqualSequencesGetIdenticalLabels) {
  const std::vector<Graph> a = {Path(1), Path(6), Star(8), Path(7), Dense(5, 0), Path(2)};
  MotionModelOptions options;
  options.num_clusters = 3;
  auto labels = LabelPair(a, a, options);
  ASSERT_THAT(labels, IsOk());
  EXPECT_EQ(labels->a, labels->b);
  EXPECT_EQ(labels->a.size(), a.size());
  EXPECT_EQ(labels->scoring.substitution.rows(), 3);
}

TEST(LabelPairTest, LabelsComeFromAModelOfBothSequencesWithEveryGraphAPrototype) {
  const Corpus corpus = FamilyCorpus();
  const std::vector<Graph> a(corpus.graphs.begin(), corpus.graphs.begin() + 6);
  const std::vector<Graph> b(corpus.graphs.begin() + 6, corpus.graphs.end());
  MotionModelOptions options = FamilyOptions();
  options.max_prototypes = 2;  // lifted: pairwise mode uses every distinct graph
  auto pair = LabelPair(a, b, options);
  ASSERT_THAT(pair, IsOk());
  const MotionModel model = TrainFamilies();
  EXPECT_EQ(pair->a, model.Label(a));
  EXPECT_EQ(pair->b, model.Label(b));
  EXPECT_EQ(pair->scoring.substitution, model.scoring().substitution);
  EXPECT_EQ(pair->scoring.gap, model.scoring().gap);
}

TEST(LabelPairTest, OneEmptySequenceIsAllowedAndTwoAreInvalid) {
  const std::vector<Graph> a = {Path(1), Path(4)};
  auto one = LabelPair(a, {});
  ASSERT_THAT(one, IsOk());
  EXPECT_EQ(one->a.size(), 2u);
  EXPECT_TRUE(one->b.empty());
  EXPECT_THAT(LabelPair({}, {}), StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace gallop
