// Retrieval benchmark (issue "Similarity", Retrieval quality): how well each method ranks a corpus
// for queries that are transformed copies of corpus members.
// Corpus: the synthetic library (5 bodies x 6 motions), the two bending tubes and the real
// animations of ../shared/data when present. Queries: every corpus member under each variant
// kind (rigid motion + uniform scale, temporal resampling x0.5 / x2 by linear interpolation,
// middle 60 %, later start, 0.1 % Gaussian vertex noise, and combinations). Relevant: the source
// and, for synthetic animations, every body doing the same motion. Reports P@1, MRR and the
// share of (same motion, other body) corpus members scoring above (same body, other motion) ones,
// per variant kind, for the strain-histogram DTW baseline and for each method (model mode: a model
// trained on the corpus; --pairwise adds the thesis' pairwise protocol). Each mesh is analysed
// once per distinct analysis configuration; graph distances are shared through one GedCache per
// distance configuration.
//
// Usage: retrieval_bench [--methods=baseline,thesis,graphs,fused] [--variants=rigid-scale,...]
//   [--data=DIR | --no-shared] [--no-tubes] [--frames=48] [--pairwise] [--verbose]
// A method is a preset name optionally followed by ':key=value' overrides (core/method.h keys),
// e.g. --methods=graphs:tau_s=0.6:num_clusters=12. Two benchmark-only experiments: ':score=query|
// min|blendW' normalises delta_AB otherwise than rho, ':step=SECONDS' repeats each key frame's
// label once per SECONDS it lasts before aligning. The histogram baseline takes
// ':surface_smoothing=N:noise_sigma_factor=F:lag_seconds=S:sigma=W' (its strains filtered as the
// methods' are, against the pose S seconds back, normalised by a width W for every clip), e.g.
// --methods=h=baseline:surface_smoothing=120:lag_seconds=0.3. --combine=A+B[@W],... adds columns
// scoring by W x A's scores + (1 - W) x B's (W = 0.5 by default; a histogram score is minus a mean
// L1 distance, in [-2, 0]).
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/alignment.h"
#include "core/analysis_pipeline.h"
#include "core/graph_edit_distance.h"
#include "core/io/read_any.h"
#include "core/method.h"
#include "core/motion_model.h"
#include "core/strain.h"
#include "core/strain_histograms.h"
#include "core/synthetic/library.h"
#include "core/synthetic/tube.h"

namespace gallop {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// --- corpus and queries -----------------------------------------------------------------------

struct CorpusEntry {
  std::string name;
  // Synthetic quadrupeds: body and motion names. Others: both are the name (only the source is
  // relevant to its queries).
  std::string body;
  std::string motion;
  bool synthetic = false;
};

DeformingMesh MakeMesh(const DeformingMesh& like, std::vector<float> positions,
                       const std::string& source) {
  absl::StatusOr<DeformingMesh> mesh =
      DeformingMesh::Create(like.triangles(), like.num_vertices(), std::move(positions), source);
  if (!mesh.ok()) {
    std::fprintf(stderr, "retrieval_bench: %s\n", std::string(mesh.status().message()).c_str());
    std::exit(1);
  }
  return *std::move(mesh);
}

// x -> scale R x + t with a rotation about a seeded random axis.
DeformingMesh RigidScale(const DeformingMesh& mesh, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
  axis.normalize();
  const double angle = 0.7 + std::uniform_real_distribution<double>(0, 2)(rng);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  const double scale = 3.7;
  const Eigen::Vector3d t(12.5, -4.0, 7.25);
  std::vector<float> out(mesh.positions().size());
  const std::vector<float>& in = mesh.positions();
  for (size_t i = 0; i < in.size(); i += 3) {
    const Eigen::Vector3d x(in[i], in[i + 1], in[i + 2]);
    const Eigen::Vector3d y = scale * (r * x) + t;
    out[i] = static_cast<float>(y.x());
    out[i + 1] = static_cast<float>(y.y());
    out[i + 2] = static_cast<float>(y.z());
  }
  return MakeMesh(mesh, std::move(out), mesh.source() + "+rigid");
}

// Frame rate times `factor`: round((M - 1) factor) + 1 frames spanning the same time, positions
// linearly interpolated between the two nearest source frames.
DeformingMesh Resample(const DeformingMesh& mesh, double factor) {
  const int m = mesh.num_frames();
  const int out_frames = std::max(2, static_cast<int>(std::lround((m - 1) * factor)) + 1);
  const size_t stride = static_cast<size_t>(mesh.num_vertices()) * 3;
  std::vector<float> out(stride * out_frames);
  const std::vector<float>& in = mesh.positions();
  for (int f = 0; f < out_frames; ++f) {
    const double t = static_cast<double>(f) * (m - 1) / (out_frames - 1);
    const int lo = std::min(static_cast<int>(std::floor(t)), m - 1);
    const int hi = std::min(lo + 1, m - 1);
    const double w = t - lo;
    for (size_t k = 0; k < stride; ++k) {
      out[f * stride + k] =
          static_cast<float>((1 - w) * in[lo * stride + k] + w * in[hi * stride + k]);
    }
  }
  return MakeMesh(mesh, std::move(out), absl::StrCat(mesh.source(), "+rate", factor));
}

// Frames [first, first + count).
DeformingMesh Frames(const DeformingMesh& mesh, int first, int count, const std::string& tag) {
  count = std::max(2, std::min(count, mesh.num_frames() - first));
  const size_t stride = static_cast<size_t>(mesh.num_vertices()) * 3;
  std::vector<float> out(mesh.positions().begin() + first * stride,
                         mesh.positions().begin() + (first + count) * stride);
  return MakeMesh(mesh, std::move(out), mesh.source() + tag);
}

DeformingMesh CropMiddle(const DeformingMesh& mesh) {
  const int m = mesh.num_frames();
  const int first = static_cast<int>(std::lround(0.2 * m));
  return Frames(mesh, first, static_cast<int>(std::lround(0.6 * m)), "+crop");
}

DeformingMesh LateStart(const DeformingMesh& mesh) {
  const int m = mesh.num_frames();
  const int first = static_cast<int>(std::lround(0.25 * m));
  return Frames(mesh, first, m - first, "+late");
}

// Gaussian noise of standard deviation `fraction` times the bounding-box diagonal (over all
// frames) on every coordinate of every frame.
DeformingMesh Noise(const DeformingMesh& mesh, double fraction, uint64_t seed) {
  const std::vector<float>& in = mesh.positions();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < in.size(); i += 3) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double{in[i + k]});
      hi[k] = std::max(hi[k], double{in[i + k]});
    }
  }
  const double sigma = fraction * (hi - lo).norm();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, sigma);
  std::vector<float> out(in.size());
  for (size_t i = 0; i < in.size(); ++i) out[i] = static_cast<float>(in[i] + normal(rng));
  return MakeMesh(mesh, std::move(out), mesh.source() + "+noise");
}

struct VariantKind {
  std::string name;
  std::string description;
};

const std::vector<VariantKind>& AllVariants() {
  static const auto* kinds = new std::vector<VariantKind>{
      {"rigid-scale", "random rotation, translation, uniform scale x3.7"},
      {"rate-x0.5", "half the frame rate (linear interpolation)"},
      {"rate-x2", "twice the frame rate (linear interpolation)"},
      {"crop-60", "the middle 60 % of the frames"},
      {"late-start", "the first 25 % of the frames dropped"},
      {"noise", "Gaussian vertex noise, sigma = 0.1 % of the bounding-box diagonal"},
      {"rigid+x2+crop", "rigid-scale, then rate-x2, then crop-60"},
      {"rigid+late+noise", "rigid-scale, then late-start, then noise"},
  };
  return *kinds;
}

DeformingMesh MakeVariant(const DeformingMesh& mesh, const std::string& kind, uint64_t seed) {
  if (kind == "rigid-scale") return RigidScale(mesh, seed);
  if (kind == "rate-x0.5") return Resample(mesh, 0.5);
  if (kind == "rate-x2") return Resample(mesh, 2.0);
  if (kind == "crop-60") return CropMiddle(mesh);
  if (kind == "late-start") return LateStart(mesh);
  if (kind == "noise") return Noise(mesh, 0.001, seed);
  if (kind == "rigid+x2+crop") return CropMiddle(Resample(RigidScale(mesh, seed), 2.0));
  if (kind == "rigid+late+noise") return Noise(LateStart(RigidScale(mesh, seed)), 0.001, seed);
  std::fprintf(stderr, "retrieval_bench: unknown variant %s\n", kind.c_str());
  std::exit(2);
}

// The variant's frame rate over its source's (the synthetic library plays at 30 fps; the shared
// data's rate is unknown and taken as the same).
double VariantRateFactor(const std::string& kind) {
  if (kind == "rate-x0.5") return 0.5;
  if (kind == "rate-x2" || kind == "rigid+x2+crop") return 2.0;
  return 1.0;
}

constexpr double kSourceFrameRate = 30;

// --- features ---------------------------------------------------------------------------------

// What a GED method needs of one animation under one analysis configuration.
struct GraphFeatures {
  std::vector<Graph> graphs;
  std::vector<FrameRange> ranges;
};

// --- methods ----------------------------------------------------------------------------------

struct MethodSpec {
  std::string label;  // as given on the command line
  bool baseline = false;
  StrainHistogramOptions histogram;  // when baseline
  MethodOptions options;
  // Benchmark-only experiments: how delta_ab is normalised ("rho" = the thesis).
  std::string score = "rho";
  // Benchmark-only experiment, 0 = off (the thesis: one label per key frame): each key frame's
  // label repeated once per this many seconds it lasts (at least once).
  double label_step_seconds = 0;
};

std::string AnalysisKey(const MethodOptions& m) {
  // Only the analysis part of the description: the model fields come after fill_holes_fraction
  // and do not change the graphs.
  // The histogram keys neither: histograms are computed once per HistogramOptions config.
  std::string key;
  for (const auto& [k, v] : MethodOptionValues(m)) {
    if (k == "num_clusters") break;
    if (k.rfind("histogram", 0) == 0) continue;
    absl::StrAppend(&key, k, "=", v, " ");
  }
  return key;
}

std::string GedKey(const GedOptions& g) {
  return absl::StrCat(static_cast<int>(g.mode), "/", g.exact_max_nodes, "/", g.beam_width, "/",
                      g.node_kind_cost);
}

// Scores of every query against every corpus entry (queries x corpus), higher = more alike.
using ScoreMatrix = Eigen::MatrixXd;

struct Flags {
  std::vector<std::string> methods = {"baseline", "thesis", "graphs", "fused"};
  std::vector<std::string> variants;
  std::filesystem::path data;
  bool shared = true;
  bool tubes = true;
  int frames = 48;
  bool pairwise = false;
  bool verbose = false;
  // Corpus entry whose analyses (source and every variant) are summarised, then exit.
  std::string inspect;
  // Print each method's score matrix for the queries of this variant kind.
  std::string dump_scores;
  // Extra columns "A+B": the mean of methods A's and B's score matrices (experiment).
  std::vector<std::string> combine;
};

Flags ParseFlags(int argc, char** argv) {
  Flags flags;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&](std::string_view name) -> std::optional<std::string> {
      if (arg.size() > name.size() && arg.substr(0, name.size()) == name &&
          arg[name.size()] == '=') {
        return std::string(arg.substr(name.size() + 1));
      }
      return std::nullopt;
    };
    if (auto v = value("--methods")) {
      flags.methods = absl::StrSplit(*v, ',', absl::SkipEmpty());
    } else if (auto v = value("--variants")) {
      flags.variants = absl::StrSplit(*v, ',', absl::SkipEmpty());
    } else if (auto v = value("--data")) {
      flags.data = *v;
    } else if (auto v = value("--frames")) {
      flags.frames = std::atoi(v->c_str());
    } else if (arg == "--no-shared") {
      flags.shared = false;
    } else if (arg == "--no-tubes") {
      flags.tubes = false;
    } else if (arg == "--pairwise") {
      flags.pairwise = true;
    } else if (auto v = value("--combine")) {
      flags.combine = absl::StrSplit(*v, ',');
    } else if (auto v = value("--dump-scores")) {
      flags.dump_scores = *v;
    } else if (auto v = value("--inspect")) {
      flags.inspect = *v;
    } else if (arg == "--verbose") {
      flags.verbose = true;
    } else {
      std::fprintf(stderr,
                   "usage: retrieval_bench [--methods=baseline,thesis,graphs,fused[:key=value...]] "
                   "[--variants=KIND,...] [--data=DIR|--no-shared] [--no-tubes] [--frames=N] "
                   "[--pairwise] [--verbose]\nunknown argument: %s\n",
                   argv[i]);
      std::exit(2);
    }
  }
  if (flags.variants.empty()) {
    for (const VariantKind& k : AllVariants()) flags.variants.push_back(k.name);
  }
  return flags;
}

MethodSpec ParseMethod(const std::string& text) {
  MethodSpec spec;
  spec.label = text;
  std::vector<std::string> parts = absl::StrSplit(text, ':');
  // "LABEL=preset:..." names the column.
  if (const size_t eq = parts[0].find('='); eq != std::string::npos) {
    spec.label = parts[0].substr(0, eq);
    parts[0] = parts[0].substr(eq + 1);
  }
  if (parts[0] == "baseline") {
    spec.baseline = true;
    for (size_t i = 1; i < parts.size(); ++i) {
      const size_t eq = parts[i].find('=');
      const std::string key = parts[i].substr(0, eq);
      const double value = eq == std::string::npos ? 0 : std::atof(parts[i].c_str() + eq + 1);
      if (key == "surface_smoothing") {
        spec.histogram.surface_smoothing_iterations = static_cast<int>(value);
      } else if (key == "noise_sigma_factor") {
        spec.histogram.noise_sigma_factor = value;
      } else if (key == "lag_seconds") {
        spec.histogram.lag_seconds = value;
      } else if (key == "sigma") {
        spec.histogram.sigma = value;
      } else {
        std::fprintf(stderr,
                     "retrieval_bench: baseline option '%s': expected surface_smoothing, "
                     "noise_sigma_factor, lag_seconds or sigma\n",
                     parts[i].c_str());
        std::exit(2);
      }
    }
    return spec;
  }
  absl::StatusOr<MethodOptions> base = MethodByName(parts[0]);
  if (!base.ok()) {
    std::fprintf(stderr, "retrieval_bench: %s\n", std::string(base.status().message()).c_str());
    std::exit(2);
  }
  spec.options = *base;
  for (size_t i = 1; i < parts.size(); ++i) {
    if (parts[i].rfind("score=", 0) == 0) {
      spec.score = parts[i].substr(6);
      continue;
    }
    if (parts[i].rfind("step=", 0) == 0) {
      spec.label_step_seconds = std::atof(parts[i].c_str() + 5);
      continue;
    }
    if (absl::Status s = SetMethodOption(parts[i], &spec.options); !s.ok()) {
      std::fprintf(stderr, "retrieval_bench: %s\n", std::string(s.message()).c_str());
      std::exit(2);
    }
  }
  return spec;
}

std::filesystem::path DataDir(const Flags& flags) {
  if (!flags.data.empty()) return flags.data;
  if (const char* env = std::getenv("GALLOP_DATA_DIR")) return env;
  return std::filesystem::path(GALLOP_SOURCE_DIR) / ".." / "shared" / "data";
}

// --- metrics ----------------------------------------------------------------------------------

struct Query {
  int source = 0;  // corpus index
  std::string variant;
};

struct Metrics {
  int queries = 0;
  double p_at_1 = 0;  // sums until Finish()
  double mrr = 0;
  int64_t shape_pairs = 0;
  int64_t shape_above = 0;
  void Finish() {
    if (queries > 0) {
      p_at_1 /= queries;
      mrr /= queries;
    }
  }
  double shape() const {
    return shape_pairs > 0 ? static_cast<double>(shape_above) / shape_pairs : std::nan("");
  }
};

bool Relevant(const std::vector<CorpusEntry>& corpus, int source, int candidate) {
  if (candidate == source) return true;
  const CorpusEntry& s = corpus[source];
  const CorpusEntry& c = corpus[candidate];
  return s.synthetic && c.synthetic && s.motion == c.motion;
}

// Rank (1-based) of the best relevant entry, counting ties with irrelevant entries against it.
int RankOfFirstRelevant(const std::vector<CorpusEntry>& corpus, int source,
                        const Eigen::VectorXd& scores) {
  double best = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < scores.size(); ++c) {
    if (Relevant(corpus, source, c)) best = std::max(best, scores[c]);
  }
  int rank = 1;
  for (int c = 0; c < scores.size(); ++c) {
    if (!Relevant(corpus, source, c) && scores[c] >= best) ++rank;
  }
  return rank;
}

void AddShapePairs(const std::vector<CorpusEntry>& corpus, int source,
                   const Eigen::VectorXd& scores, Metrics* m) {
  const CorpusEntry& s = corpus[source];
  if (!s.synthetic) return;
  for (size_t b = 0; b < corpus.size(); ++b) {
    const CorpusEntry& x = corpus[b];
    if (!x.synthetic || x.motion != s.motion || x.body == s.body) continue;
    for (size_t c = 0; c < corpus.size(); ++c) {
      const CorpusEntry& y = corpus[c];
      if (!y.synthetic || y.body != s.body || y.motion == s.motion) continue;
      ++m->shape_pairs;
      m->shape_above += scores[b] > scores[c];
    }
  }
}

std::map<std::string, Metrics> Evaluate(const std::vector<CorpusEntry>& corpus,
                                        const std::vector<Query>& queries,
                                        const ScoreMatrix& scores, bool verbose,
                                        const std::string& label) {
  std::map<std::string, Metrics> by_kind;
  for (size_t q = 0; q < queries.size(); ++q) {
    const Eigen::VectorXd row = scores.row(q).transpose();
    const int rank = RankOfFirstRelevant(corpus, queries[q].source, row);
    for (const std::string& kind : {queries[q].variant, std::string("all")}) {
      Metrics& m = by_kind[kind];
      ++m.queries;
      m.p_at_1 += rank == 1;
      m.mrr += 1.0 / rank;
      AddShapePairs(corpus, queries[q].source, row, &m);
    }
    if (verbose && rank > 1) {
      int top = 0;
      for (int c = 1; c < row.size(); ++c) {
        if (row[c] > row[top]) top = c;
      }
      std::printf("  [%s] %-24s %-18s rank %2d  top %s (%.4f) source %.4f\n", label.c_str(),
                  corpus[queries[q].source].name.c_str(), queries[q].variant.c_str(), rank,
                  corpus[top].name.c_str(), row[top], row[queries[q].source]);
    }
  }
  for (auto& [kind, m] : by_kind) m.Finish();
  return by_kind;
}

// --- the run ----------------------------------------------------------------------------------

struct Item {
  // Per analysis configuration (index into the distinct keys).
  std::vector<GraphFeatures> graphs;
  // Per distinct histogram configuration, in the order of histogram_configs.
  std::vector<Eigen::MatrixXd> histograms;
  int frames = 0;
  double frame_rate = 0;
};

// Labels of one item's key frames repeated by duration (MethodSpec::label_step_seconds).
std::vector<int> ExpandByDuration(const std::vector<int>& labels,
                                  const std::vector<FrameRange>& ranges, double frame_rate,
                                  double step) {
  if (step <= 0) return labels;
  std::vector<int> out;
  for (size_t k = 0; k < labels.size(); ++k) {
    const double seconds = (ranges[k].last - ranges[k].first + 1) / frame_rate;
    const int copies = std::max(1, static_cast<int>(std::lround(seconds / step)));
    out.insert(out.end(), static_cast<size_t>(copies), labels[k]);
  }
  return out;
}

std::vector<Graph> AllGraphs(const std::vector<Item>& items, int config) {
  std::vector<Graph> all;
  for (const Item& it : items) {
    all.insert(all.end(), it.graphs[config].graphs.begin(), it.graphs[config].graphs.end());
  }
  return all;
}

int Run(const Flags& flags) {
  const auto run_start = Clock::now();
  std::vector<MethodSpec> methods;
  for (const std::string& m : flags.methods) methods.push_back(ParseMethod(m));
  std::vector<std::string> config_keys;
  std::vector<AnalysisOptions> configs;
  std::vector<StrainHistogramOptions> histogram_configs;
  std::vector<int> config_of(methods.size(), -1);
  // For a method whose score weighs in histograms (histogram_weight > 0): its histogram config.
  std::vector<int> histograms_of(methods.size(), -1);
  auto histogram_config = [&](const StrainHistogramOptions& h) {
    auto it = std::find(histogram_configs.begin(), histogram_configs.end(), h);
    if (it == histogram_configs.end()) {
      histogram_configs.push_back(h);
      it = histogram_configs.end() - 1;
    }
    return static_cast<int>(it - histogram_configs.begin());
  };
  for (size_t i = 0; i < methods.size(); ++i) {
    if (methods[i].baseline) {
      config_of[i] = histogram_config(methods[i].histogram);
      continue;
    }
    if (absl::Status s = ValidateMethodScore(methods[i].options); !s.ok()) {
      std::fprintf(stderr, "retrieval_bench: %s: %s\n", methods[i].label.c_str(),
                   std::string(s.message()).c_str());
      return 2;
    }
    if (methods[i].options.histogram_weight > 0) {
      histograms_of[i] = histogram_config(methods[i].options.analysis.histograms);
    }
    const std::string key = AnalysisKey(methods[i].options);
    auto it = std::find(config_keys.begin(), config_keys.end(), key);
    if (it == config_keys.end()) {
      config_keys.push_back(key);
      configs.push_back(methods[i].options.analysis);
      // The same histograms as AnalyzeMesh would compute, once per distinct config (above).
      configs.back().compute_histograms = false;
      it = config_keys.end() - 1;
    }
    config_of[i] = static_cast<int>(it - config_keys.begin());
  }

  // Corpus meshes.
  std::vector<CorpusEntry> corpus;
  std::vector<DeformingMesh> meshes;
  {
    synthetic::LibraryOptions lib;
    lib.frames = flags.frames;
    for (synthetic::SyntheticAnimation& a : synthetic::GenerateSyntheticLibrary(lib)) {
      corpus.push_back({a.name, a.body, std::string(synthetic::MotionName(a.motion)), true});
      meshes.push_back(std::move(a.mesh));
    }
    if (flags.tubes) {
      corpus.push_back({"tube-figure-5-20", "tube-figure-5-20", "tube-figure-5-20", false});
      meshes.push_back(synthetic::Figure520Tube());
      corpus.push_back({"tube-figure-5-22", "tube-figure-5-22", "tube-figure-5-22", false});
      meshes.push_back(synthetic::Figure522Tube());
    }
    if (flags.shared) {
      const std::filesystem::path dir = DataDir(flags);
      std::error_code ec;
      if (!std::filesystem::exists(dir / "horse-gallop.obj", ec)) {
        std::printf("shared data not found at %s: corpus is synthetic only\n", dir.c_str());
      } else {
        std::vector<std::filesystem::path> files;
        for (const auto& e : std::filesystem::directory_iterator(dir)) {
          if (e.path().extension() == ".obj") files.push_back(e.path());
        }
        std::sort(files.begin(), files.end());
        for (const std::filesystem::path& f : files) {
          absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(f);
          if (!mesh.ok()) {
            std::printf("skipping %s: %s\n", f.c_str(),
                        std::string(mesh.status().message()).c_str());
            continue;
          }
          const std::string name = f.stem().string();
          corpus.push_back({name, name, name, false});
          meshes.push_back(*std::move(mesh));
        }
      }
    }
  }
  const int num_corpus = static_cast<int>(corpus.size());
  std::printf("corpus: %d animations (%s ... %s), %zu analysis configurations, %.1f s\n",
              num_corpus, corpus.front().name.c_str(), corpus.back().name.c_str(), configs.size(),
              Seconds(run_start));

  auto features_of = [&](const DeformingMesh& mesh, double frame_rate) {
    Item item;
    item.frames = mesh.num_frames();
    item.frame_rate = frame_rate;
    for (AnalysisOptions options : configs) {
      options.frame_rate = frame_rate;
      const Analysis a = AnalyzeMesh(mesh, options);
      item.graphs.push_back({KeyFrameGraphs(a.graph), KeyFrameRanges(a.graph)});
    }
    for (const StrainHistogramOptions& h : histogram_configs) {
      absl::StatusOr<Eigen::MatrixXd> histograms = ComputeStrainHistograms(mesh, frame_rate, h);
      if (!histograms.ok()) {
        std::fprintf(stderr, "retrieval_bench: %s\n",
                     std::string(histograms.status().message()).c_str());
        std::exit(2);
      }
      item.histograms.push_back(*std::move(histograms));
    }
    return item;
  };

  if (!flags.inspect.empty()) {
    const std::vector<std::string> names = absl::StrSplit(flags.inspect, ',');
    for (int s = 0; s < num_corpus; ++s) {
      if (std::find(names.begin(), names.end(), corpus[s].name) == names.end()) continue;
      std::printf("%s\n", corpus[s].name.c_str());
      for (size_t c = 0; c < configs.size(); ++c) {
        std::printf("config %zu: %s\n", c, config_keys[c].c_str());
        std::vector<std::string> kinds = {"source"};
        if (flags.variants != std::vector<std::string>{"none"}) {
          kinds.insert(kinds.end(), flags.variants.begin(), flags.variants.end());
        }
        for (const std::string& kind : kinds) {
          const DeformingMesh mesh =
              kind == "source" ? meshes[s] : MakeVariant(meshes[s], kind, 1000 + s);
          AnalysisOptions options = configs[c];
          options.frame_rate = kSourceFrameRate * (kind == "source" ? 1 : VariantRateFactor(kind));
          const Analysis a = AnalyzeMesh(mesh, options);
          std::string sizes;
          for (const KeyFrame& k : a.graph.key_frames) {
            int deformed = 0;
            for (NodeKind kind : k.graph.kinds) deformed += kind == NodeKind::kDeformed;
            absl::StrAppend(&sizes, " ", deformed, "/", k.graph.num_nodes());
          }
          double d1 = 0, d2 = 0;
          {
            const size_t stride = static_cast<size_t>(mesh.num_vertices()) * 3;
            const std::vector<float>& x = mesh.positions();
            for (int p = 1; p + 1 < mesh.num_frames(); ++p) {
              for (size_t k = 0; k < stride; ++k) {
                const double a = x[p * stride + k] - x[(p - 1) * stride + k];
                const double b =
                    x[(p + 1) * stride + k] - 2.0 * x[p * stride + k] + x[(p - 1) * stride + k];
                d1 += a * a;
                d2 += b * b;
              }
            }
          }
          std::printf("  R = %.3f\n", d1 > 0 ? d2 / d1 : 0.0);
          double iou = std::nan("");
          if (kind == "noise" || kind == "rigid-scale") {
            StrainOptions so = configs[c].strain;
            so.reference = ReferencePose::kPrevious;
            const StrainField clean = ComputeStrain(meshes[s], so);
            const StrainField noisy = ComputeStrain(mesh, so);
            const double tau = configs[c].spatiotemporal.tau_s;
            int64_t both = 0, any = 0;
            for (Eigen::Index v = 0; v < clean.normalized.size(); ++v) {
              const bool x = clean.normalized.data()[v] >= tau;
              const bool y = noisy.normalized.data()[v] >= tau;
              both += x && y;
              any += x || y;
            }
            iou = any > 0 ? static_cast<double>(both) / any : 1;
          }
          std::printf(
              "  %-18s t %.1f iou %.2f frames %3d sigma %.3g/%.3g temporal %2d deformed %7lld "
              "comps %5d dropped "
              "%5d segs %4zu keys %3zu:%s\n",
              kind.c_str(), a.temporal_smoothing_frames, iou, a.frames, a.rest_sigma,
              a.previous_sigma, a.temporal.num_segments(),
              static_cast<long long>(a.spatiotemporal.deformed_voxels),
              a.spatiotemporal.num_components, a.spatiotemporal.dropped_components,
              a.spatiotemporal.segments.size(), a.graph.key_frames.size(), sizes.c_str());
        }
      }
    }
    return 0;
  }

  auto analysis_start = Clock::now();
  std::vector<Item> corpus_items;
  for (const DeformingMesh& mesh : meshes) {
    corpus_items.push_back(features_of(mesh, kSourceFrameRate));
  }
  std::printf("corpus analysed: %.1f s\n", Seconds(analysis_start));

  analysis_start = Clock::now();
  std::vector<Query> queries;
  std::vector<Item> query_items;
  for (int s = 0; s < num_corpus; ++s) {
    for (const std::string& kind : flags.variants) {
      const DeformingMesh variant = MakeVariant(meshes[s], kind, 1000 + s);
      queries.push_back({s, kind});
      query_items.push_back(features_of(variant, kSourceFrameRate * VariantRateFactor(kind)));
    }
  }
  meshes.clear();
  std::printf("%zu queries made and analysed: %.1f s\n", queries.size(), Seconds(analysis_start));

  // Caches by GED configuration, shared by the methods.
  std::map<std::string, std::unique_ptr<GedCache>> caches;
  std::vector<std::map<std::string, Metrics>> results(methods.size());
  std::vector<double> method_seconds(methods.size(), 0);
  std::map<std::string, ScoreMatrix> all_scores;
  std::vector<std::pair<std::string, std::map<std::string, Metrics>>> pairwise_results;
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    const MethodSpec& method = methods[mi];
    const auto start = Clock::now();
    ScoreMatrix scores(queries.size(), num_corpus);
    if (method.baseline) {
      const int h = config_of[mi];
#pragma omp parallel for schedule(dynamic)
      for (int q = 0; q < static_cast<int>(queries.size()); ++q) {
        for (int c = 0; c < num_corpus; ++c) {
          scores(q, c) =
              HistogramSimilarity(query_items[q].histograms[h], corpus_items[c].histograms[h]);
        }
      }
    } else {
      const int config = config_of[mi];
      std::unique_ptr<GedCache>& cache = caches[GedKey(method.options.model.ged)];
      if (!cache) cache = std::make_unique<GedCache>(method.options.model.ged);
      const std::vector<Graph> training = AllGraphs(corpus_items, config);
      absl::StatusOr<MotionModel> model =
          MotionModel::Train(training, method.options.model, cache.get());
      if (!model.ok()) {
        std::fprintf(stderr, "retrieval_bench: %s: %s\n", method.label.c_str(),
                     std::string(model.status().message()).c_str());
        return 1;
      }
      const TrainingStats& st = model->stats();
      std::printf(
          "[%s] model: %d graphs, %d distinct, %d prototypes%s, r = %d (%.3f), K = %d, %.1f s\n",
          method.label.c_str(), st.num_graphs, st.num_distinct_graphs, st.num_prototypes,
          st.prototypes_capped ? " (capped)" : "", st.pca_components, st.explained_variance,
          st.num_clusters, Seconds(start));
      std::vector<std::vector<int>> corpus_labels(num_corpus);
      {
        size_t at = 0;
        for (int c = 0; c < num_corpus; ++c) {
          const size_t n = corpus_items[c].graphs[config].graphs.size();
          corpus_labels[c].assign(model->training_labels().begin() + at,
                                  model->training_labels().begin() + at + n);
          at += n;
        }
      }
      const std::vector<Graph> query_graphs = AllGraphs(query_items, config);
      const std::vector<int> all_query_labels = model->Label(query_graphs, cache.get());
      std::printf("[%s] queries labelled: %.1f s\n", method.label.c_str(), Seconds(start));
      std::vector<std::vector<int>> query_labels(queries.size());
      {
        size_t at = 0;
        for (size_t q = 0; q < queries.size(); ++q) {
          const size_t n = query_items[q].graphs[config].graphs.size();
          query_labels[q].assign(all_query_labels.begin() + at, all_query_labels.begin() + at + n);
          at += n;
        }
      }
      for (int c = 0; c < num_corpus; ++c) {
        corpus_labels[c] = ExpandByDuration(corpus_labels[c], corpus_items[c].graphs[config].ranges,
                                            corpus_items[c].frame_rate, method.label_step_seconds);
      }
      for (size_t q = 0; q < queries.size(); ++q) {
        query_labels[q] = ExpandByDuration(query_labels[q], query_items[q].graphs[config].ranges,
                                           query_items[q].frame_rate, method.label_step_seconds);
      }
      const ScoringScheme& scoring = model->scoring();
      std::vector<double> corpus_self(num_corpus);
      for (int c = 0; c < num_corpus; ++c) {
        corpus_self[c] = SmithWatermanScore(corpus_labels[c], corpus_labels[c], scoring);
      }
#pragma omp parallel for schedule(dynamic)
      for (int q = 0; q < static_cast<int>(queries.size()); ++q) {
        const double self = SmithWatermanScore(query_labels[q], query_labels[q], scoring);
        for (int c = 0; c < num_corpus; ++c) {
          const double d = SmithWatermanScore(query_labels[q], corpus_labels[c], scoring);
          const double other = corpus_self[c];
          double score = 0;
          if (self > 0 && other > 0) {
            if (method.score == "query") {
              score = d / self;
            } else if (method.score == "min") {
              score = d / std::min(self, other);
            } else if (method.score.rfind("blend", 0) == 0) {
              const double w = std::atof(method.score.c_str() + 5);
              score = d / (std::pow(self, w) * std::pow(other, 1 - w));
            } else {
              score = d / std::sqrt(self * other);
            }
          }
          if (histograms_of[mi] >= 0) {
            const int h = histograms_of[mi];
            score = MotionScore(
                method.options, score,
                HistogramAffinity(query_items[q].histograms[h], corpus_items[c].histograms[h]));
          }
          scores(q, c) = score;
        }
      }
    }
    method_seconds[mi] = Seconds(start);
    if (!flags.dump_scores.empty()) {
      std::printf("[%s] scores of %s queries (rows) against the corpus (columns, same order)\n",
                  method.label.c_str(), flags.dump_scores.c_str());
      for (size_t q = 0; q < queries.size(); ++q) {
        if (queries[q].variant != flags.dump_scores) continue;
        std::printf("%-24s", corpus[queries[q].source].name.c_str());
        for (int c = 0; c < num_corpus; ++c) {
          const bool same = Relevant(corpus, queries[q].source, c);
          std::printf(" %s%3.0f", same ? "*" : " ", 100 * scores(q, c));
        }
        std::printf("\n");
      }
    }
    results[mi] = Evaluate(corpus, queries, scores, flags.verbose, method.label);
    all_scores[method.label] = scores;
    if (flags.pairwise && !method.baseline) {
      // The thesis' protocol: a model fitted on the two animations' graphs alone, per pair.
      const auto pair_start = Clock::now();
      const int config = config_of[mi];
      GedCache* cache = caches[GedKey(method.options.model.ged)].get();
      ScoreMatrix pair_scores(queries.size(), num_corpus);
      for (size_t q = 0; q < queries.size(); ++q) {
        const std::vector<Graph>& qg = query_items[q].graphs[config].graphs;
        for (int c = 0; c < num_corpus; ++c) {
          absl::StatusOr<PairwiseLabels> labels =
              LabelPair(qg, corpus_items[c].graphs[config].graphs, method.options.model, cache);
          pair_scores(q, c) =
              labels.ok() ? ComputeSimilarity(labels->a, labels->b, labels->scoring).rho : 0;
        }
      }
      const std::string label = method.label + " pairwise";
      pairwise_results.emplace_back(label,
                                    Evaluate(corpus, queries, pair_scores, flags.verbose, label));
      std::printf("[%s] done: %.1f s\n", label.c_str(), Seconds(pair_start));
    }
    std::printf("[%s] done: %.1f s\n", method.label.c_str(), method_seconds[mi]);
  }

  // Tables: one per metric, variant kinds as rows, methods as columns.
  std::vector<std::string> kinds = flags.variants;
  kinds.push_back("all");
  std::vector<std::string> labels;
  for (const MethodSpec& m : methods) labels.push_back(m.label);
  for (auto& [label, r] : pairwise_results) {
    labels.push_back(label);
    results.push_back(r);
  }
  for (const std::string& combo : flags.combine) {
    // "A+B" or "A+B@W": W * A's scores + (1 - W) * B's, W = 0.5 by default.
    std::string names = combo;
    double weight = 0.5;
    if (const size_t at = combo.find('@'); at != std::string::npos) {
      names = combo.substr(0, at);
      weight = std::atof(combo.c_str() + at + 1);
    }
    const std::vector<std::string> parts = absl::StrSplit(names, '+');
    if (parts.size() != 2 || !all_scores.count(parts[0]) || !all_scores.count(parts[1]) ||
        !(weight >= 0 && weight <= 1)) {
      std::fprintf(stderr,
                   "retrieval_bench: --combine=%s names no two methods (weight in [0, 1])\n",
                   combo.c_str());
      return 2;
    }
    const ScoreMatrix mean = weight * all_scores[parts[0]] + (1 - weight) * all_scores[parts[1]];
    labels.push_back(combo);
    results.push_back(Evaluate(corpus, queries, mean, flags.verbose, combo));
  }
  auto table = [&](const char* title, auto value) {
    std::printf("\n%s\n%-18s %6s", title, "variant", "n");
    for (const std::string& l : labels) {
      std::printf(" %*s", static_cast<int>(std::max<size_t>(8, l.size())), l.c_str());
    }
    std::printf("\n");
    for (const std::string& kind : kinds) {
      std::printf("%-18s %6d", kind.c_str(), results[0][kind].queries);
      for (size_t mi = 0; mi < labels.size(); ++mi) {
        std::printf(" %*.3f", static_cast<int>(std::max<size_t>(8, labels[mi].size())),
                    value(results[mi][kind]));
      }
      std::printf("\n");
    }
  };
  table("P@1 (ties with irrelevant entries count against)",
        [](const Metrics& m) { return m.p_at_1; });
  table("MRR", [](const Metrics& m) { return m.mrr; });
  table("shape pairs: share of (same motion, other body) above (same body, other motion)",
        [](const Metrics& m) { return m.shape(); });
  std::printf("\nseconds per method (model + labelling + scoring):");
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    std::printf(" %s %.1f", methods[mi].label.c_str(), method_seconds[mi]);
  }
  std::printf("\nmethods:\n");
  for (const MethodSpec& m : methods) {
    if (m.baseline) {
      std::printf(
          "  %s: %d-bin histograms of previous-pose s_hat per frame, L1, DTW / path length; "
          "surface_smoothing=%d noise_sigma_factor=%g lag_seconds=%g (0: one frame) sigma=%g (0: "
          "the clip's)\n",
          m.label.c_str(), m.histogram.bins, m.histogram.surface_smoothing_iterations,
          m.histogram.noise_sigma_factor, m.histogram.lag_seconds, m.histogram.sigma);
    } else {
      std::printf("  %s: %s\n", m.label.c_str(), DescribeMethod(m.options).c_str());
    }
  }
  std::printf("total %.1f s\n", Seconds(run_start));
  return 0;
}

}  // namespace
}  // namespace gallop

int main(int argc, char** argv) { return gallop::Run(gallop::ParseFlags(argc, argv)); }
