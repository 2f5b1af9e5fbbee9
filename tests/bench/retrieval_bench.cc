// Retrieval benchmark: how well each method ranks a corpus for queries that are transformed
// copies of corpus members, on a tuning part and on a held-out part (retrieval_parts.h fixes
// both). A method is judged on the held-out part; a large gap between the parts means it was
// tuned to the tuning part.
//
// For each part and method: P@1 and MRR per transformation, overall and by query length (under
// 60 frames, 60-200, over 200), and the share of (same motion, other body) corpus members scored
// above (same body, other motion) ones. Relevant to a query: its source and, for synthetic
// sources, every body doing the same motion. Model methods train their cluster model on the
// part's corpus; a real clip's queries are labelled by a model trained without that clip. The
// held-out part adds the shape-robustness curve of each real clip: the largest offset along the
// vertex normals and the largest one-axis stretch at which the changed body, same motion,
// still scores above every other-motion corpus member for the clip as the query.
//
// Usage: retrieval_bench [--methods=baseline,thesis,graphs,fused] [--parts=tuning,held-out]
//   [--data=DIR | --no-shared] [--no-tubes] [--no-robustness] [--frames=48] [--verbose]
//   [--dump-scores=VARIANT]
// A method is a preset name optionally followed by ':key=value' overrides (core/method.h keys),
// e.g. --methods=graphs:tau_s=0.6:num_clusters=12, and may be labelled, LABEL=preset:....
// Two benchmark-only experiments: ':score=query|min|blendW' normalises delta_AB otherwise than
// rho, ':step=SECONDS' repeats each key frame's label once per SECONDS it lasts before aligning;
// ':hub=K[:hub_alpha=A]' lowers each candidate's score by A x its hub level (MethodSpec::hub).
// The histogram baseline takes ':surface_smoothing=N:noise_sigma_factor=F:lag_seconds=S:sigma=W'.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/analysis/strain.h"
#include "core/analysis/strain_histograms.h"
#include "core/analysis_pipeline.h"
#include "core/histogram_channel.h"
#include "core/method.h"
#include "core/similarity/alignment.h"
#include "core/similarity/graph_edit_distance.h"
#include "core/similarity/kmeans.h"
#include "core/similarity/motion_model.h"
#include "core/similarity/significance.h"
#include "tests/bench/retrieval_parts.h"

namespace gallop::bench {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// --- methods ----------------------------------------------------------------------------------

struct MethodSpec {
  std::string label;  // as given on the command line
  bool baseline = false;
  StrainHistogramOptions histogram;  // when baseline
  MethodOptions options;
  // Benchmark-only experiments: how delta_ab is normalised ("rho" = the method's own).
  std::string score = "rho";
  // Benchmark-only experiment, 0 = off (one label per key frame): each key frame's label repeated
  // once per this many seconds it lasts (at least once).
  double label_step_seconds = 0;
  // Benchmark-only experiment, 0 = off (the model's own frame codebook, MotionModelOptions::
  // frame_codes as in the `motion` preset, is the chosen form of it): the histogram channel
  // scored by a Smith-Waterman alignment of per-frame codes (a K-means codebook of `codes` centres
  // over the training corpus's histogram rows) instead of the subsequence DTW. The sequence holds
  // one code per frame, or per codes_step seconds, or one per run of equal codes (codes_rle); rows
  // are compared as cumulative histograms with codes_cdf; the gap costs codes_beta x the mean
  // centre distance; codes_norm as `score`.
  int codes = 0;
  // Benchmark-only experiment, 0 = off: hubness correction in the manner of CSLS. Each
  // candidate's score is lowered by hub_alpha x its hub level, the mean of the hub best scores
  // the other corpus members get against it as queries.
  int hub = 0;
  double hub_alpha = 0.5;
  double codes_beta = 0.08;
  double codes_step = 0;
  bool codes_rle = false;
  bool codes_cdf = false;
  std::string codes_norm = "rho";
};

[[noreturn]] void Usage(const std::string& why) {
  std::fprintf(stderr,
               "usage: retrieval_bench [--methods=baseline,thesis,graphs,fused[:key=value...]] "
               "[--parts=tuning,held-out] [--data=DIR|--no-shared] [--no-tubes] "
               "[--no-robustness] [--frames=N] [--verbose] [--dump-scores=VARIANT]\n%s\n",
               why.c_str());
  std::exit(2);
}

MethodSpec ParseMethod(const std::string& text) {
  MethodSpec spec;
  spec.label = text;
  std::vector<std::string> parts = absl::StrSplit(text, ':');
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
        Usage("baseline option '" + parts[i] +
              "': expected surface_smoothing, noise_sigma_factor, lag_seconds or sigma");
      }
    }
    return spec;
  }
  absl::StatusOr<MethodOptions> base = MethodByName(parts[0]);
  if (!base.ok()) Usage(std::string(base.status().message()));
  spec.options = *base;
  for (size_t i = 1; i < parts.size(); ++i) {
    if (parts[i].rfind("score=", 0) == 0) {
      spec.score = parts[i].substr(6);
    } else if (parts[i].rfind("step=", 0) == 0) {
      spec.label_step_seconds = std::atof(parts[i].c_str() + 5);
    } else if (parts[i].rfind("codes=", 0) == 0) {
      spec.codes = std::atoi(parts[i].c_str() + 6);
    } else if (parts[i].rfind("codes_beta=", 0) == 0) {
      spec.codes_beta = std::atof(parts[i].c_str() + 11);
    } else if (parts[i].rfind("codes_step=", 0) == 0) {
      spec.codes_step = std::atof(parts[i].c_str() + 11);
    } else if (parts[i].rfind("hub=", 0) == 0) {
      spec.hub = std::atoi(parts[i].c_str() + 4);
    } else if (parts[i].rfind("hub_alpha=", 0) == 0) {
      spec.hub_alpha = std::atof(parts[i].c_str() + 10);
    } else if (parts[i] == "codes_rle") {
      spec.codes_rle = true;
    } else if (parts[i] == "codes_cdf") {
      spec.codes_cdf = true;
    } else if (parts[i].rfind("codes_norm=", 0) == 0) {
      spec.codes_norm = parts[i].substr(11);
    } else if (absl::Status s = SetMethodOption(parts[i], &spec.options); !s.ok()) {
      Usage(std::string(s.message()));
    }
  }
  if (absl::Status s = ValidateMethodScore(spec.options); !s.ok()) {
    Usage(spec.label + ": " + std::string(s.message()));
  }
  return spec;
}

// Only the analysis part of a method's description: the model fields come after it and do not
// change the graphs; histograms are computed once per StrainHistogramOptions.
std::string AnalysisKey(const MethodOptions& m) {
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

// The distinct analysis and histogram configurations the methods need, and each method's.
struct Configs {
  std::vector<std::string> analysis_keys;
  std::vector<AnalysisOptions> analyses;
  std::vector<StrainHistogramOptions> histograms;
  std::vector<int> analysis_of;    // per method; -1 for the baseline
  std::vector<int> histograms_of;  // per method; -1 when its score uses no histograms
};

Configs MakeConfigs(const std::vector<MethodSpec>& methods) {
  Configs c;
  auto histogram_config = [&](const StrainHistogramOptions& h) {
    auto it = std::find(c.histograms.begin(), c.histograms.end(), h);
    if (it == c.histograms.end()) it = c.histograms.insert(c.histograms.end(), h);
    return static_cast<int>(it - c.histograms.begin());
  };
  for (const MethodSpec& m : methods) {
    if (m.baseline) {
      c.analysis_of.push_back(-1);
      c.histograms_of.push_back(histogram_config(m.histogram));
      continue;
    }
    c.histograms_of.push_back(
        m.options.histogram_weight > 0 ? histogram_config(m.options.analysis.histograms) : -1);
    const std::string key = AnalysisKey(m.options);
    auto it = std::find(c.analysis_keys.begin(), c.analysis_keys.end(), key);
    if (it == c.analysis_keys.end()) {
      c.analysis_keys.push_back(key);
      c.analyses.push_back(m.options.analysis);
      c.analyses.back().compute_histograms = false;  // computed once per histogram config
      it = c.analysis_keys.end() - 1;
    }
    c.analysis_of.push_back(static_cast<int>(it - c.analysis_keys.begin()));
  }
  return c;
}

// --- features ---------------------------------------------------------------------------------

// What the methods need of one animation.
struct Item {
  std::vector<std::vector<Graph>> graphs;       // per analysis config: key-frame graphs
  std::vector<std::vector<FrameRange>> ranges;  // per analysis config: key-frame spans
  std::vector<Eigen::MatrixXd> histograms;      // per histogram config
  int frames = 0;
  double frame_rate = 0;
};

Item Features(const Configs& configs, const DeformingMesh& mesh, double frame_rate) {
  Item item;
  item.frames = mesh.num_frames();
  item.frame_rate = frame_rate;
  for (AnalysisOptions options : configs.analyses) {
    options.frame_rate = frame_rate;
    const Analysis a = AnalyzeMesh(mesh, options);
    item.graphs.push_back(KeyFrameGraphs(a.graph));
    item.ranges.push_back(KeyFrameRanges(a.graph));
  }
  for (const StrainHistogramOptions& h : configs.histograms) {
    absl::StatusOr<Eigen::MatrixXd> histograms = ComputeStrainHistograms(mesh, frame_rate, h);
    if (!histograms.ok()) {
      std::fprintf(stderr, "retrieval_bench: %s\n",
                   std::string(histograms.status().message()).c_str());
      std::exit(2);
    }
    item.histograms.push_back(*std::move(histograms));
  }
  return item;
}

// --- scoring ----------------------------------------------------------------------------------

// Scores of every query against every candidate (queries x candidates), higher = more alike.
using ScoreMatrix = Eigen::MatrixXd;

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

// Rows of a histogram matrix as the codebook compares them: as they are, or cumulative.
Eigen::MatrixXd Represent(const Eigen::MatrixXd& h, bool cdf) {
  if (!cdf) return h;
  Eigen::MatrixXd c = h;
  for (Eigen::Index b = 1; b < c.cols(); ++b) c.col(b) += c.col(b - 1);
  return c;
}

// The per-frame codebook of MethodSpec::codes.
struct Codebook {
  Eigen::MatrixXd centres;
  ScoringScheme scoring;
};

double Norm(const MethodSpec& method, const std::string& norm, double d, double self,
            double other) {
  (void)method;
  if (!(self > 0 && other > 0)) return 0;
  if (norm == "query") return d / self;
  if (norm == "min") return d / std::min(self, other);
  if (norm.rfind("blend", 0) == 0) {
    const double w = std::atof(norm.c_str() + 5);
    return d / (std::pow(self, w) * std::pow(other, 1 - w));
  }
  return d / std::sqrt(self * other);
}

// A model method's cluster model and the label sequences it gives items.
class Labeller {
 public:
  Labeller(const MethodSpec& method, int config, int histogram_config, GedCache* cache)
      : method_(method), config_(config), histogram_config_(histogram_config), cache_(cache) {}

  // Trains on every graph of `training`. Exits on failure.
  void Train(const std::vector<const Item*>& training) {
    if (method_.codes > 0) TrainCodebook(training);
    std::vector<Graph> graphs;
    std::vector<Eigen::MatrixXd> histograms;
    for (const Item* it : training) {
      graphs.insert(graphs.end(), it->graphs[config_].begin(), it->graphs[config_].end());
      if (method_.options.model.frame_codes > 0) {
        histograms.push_back(it->histograms[histogram_config_]);
      }
    }
    absl::StatusOr<MotionModel> model =
        MotionModel::Train(graphs, histograms, method_.options.model, cache_);
    if (!model.ok()) {
      std::fprintf(stderr, "retrieval_bench: %s: %s\n", method_.label.c_str(),
                   std::string(model.status().message()).c_str());
      std::exit(1);
    }
    model_ = *std::move(model);
  }

  std::vector<int> Labels(const Item& item) const {
    return ExpandByDuration(model_->Label(item.graphs[config_], cache_), item.ranges[config_],
                            item.frame_rate, method_.label_step_seconds);
  }
  const MotionModel& model() const { return *model_; }

  std::vector<int> Codes(const Item& item) const {
    const Eigen::MatrixXd rows = Represent(item.histograms[histogram_config_], method_.codes_cdf);
    std::vector<int> per_frame(rows.rows());
    for (Eigen::Index r = 0; r < rows.rows(); ++r) {
      per_frame[r] = NearestCentre(codebook_.centres, rows.row(r).transpose());
    }
    std::vector<int> out;
    if (method_.codes_step > 0) {
      const double frames_per_code = method_.codes_step * item.frame_rate;
      for (double f = 0; f < static_cast<double>(per_frame.size()); f += frames_per_code) {
        out.push_back(per_frame[static_cast<size_t>(f)]);
      }
    } else {
      out = per_frame;
    }
    if (method_.codes_rle) out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }
  const ScoringScheme& code_scoring() const { return codebook_.scoring; }

 private:
  void TrainCodebook(const std::vector<const Item*>& training) {
    Eigen::Index total = 0;
    for (const Item* it : training) total += it->histograms[histogram_config_].rows();
    Eigen::MatrixXd points(total, training[0]->histograms[histogram_config_].cols());
    Eigen::Index at = 0;
    for (const Item* it : training) {
      const Eigen::MatrixXd r = Represent(it->histograms[histogram_config_], method_.codes_cdf);
      points.middleRows(at, r.rows()) = r;
      at += r.rows();
    }
    KMeansOptions k;
    k.k = method_.codes;
    k.restarts = 4;
    k.max_iterations = 50;
    absl::StatusOr<KMeansResult> km = KMeans(points, {}, k);
    if (!km.ok()) {
      std::fprintf(stderr, "retrieval_bench: codebook: %s\n",
                   std::string(km.status().message()).c_str());
      std::exit(1);
    }
    codebook_.centres = km->centres;
    const Eigen::Index n = km->centres.rows();
    Eigen::MatrixXd d(n, n);
    for (Eigen::Index a = 0; a < n; ++a) {
      for (Eigen::Index b = 0; b < n; ++b) {
        d(a, b) = (km->centres.row(a) - km->centres.row(b)).lpNorm<1>();
      }
    }
    const double mean = d.mean();
    codebook_.scoring.substitution = (Eigen::MatrixXd::Constant(n, n, mean) - d).eval();
    codebook_.scoring.gap = method_.codes_beta * mean;
  }

  const MethodSpec& method_;
  int config_;
  int histogram_config_;
  GedCache* cache_;
  std::optional<MotionModel> model_;
  Codebook codebook_;
};

// Scores for one method: `labels` (model methods) holds the label sequences of queries then
// candidates.
ScoreMatrix Score(const MethodSpec& method, int histogram_config,
                  const std::vector<const Item*>& queries,
                  const std::vector<const Item*>& candidates, const Labeller* labeller) {
  const int nq = static_cast<int>(queries.size());
  const int nc = static_cast<int>(candidates.size());
  ScoreMatrix scores(nq, nc);
  if (method.baseline) {
#pragma omp parallel for schedule(dynamic)
    for (int q = 0; q < nq; ++q) {
      HistogramMatcher matcher(queries[q]->histograms[histogram_config]);
      for (int c = 0; c < nc; ++c) {
        scores(q, c) = matcher.Similarity(candidates[c]->histograms[histogram_config]);
      }
    }
    return scores;
  }
  std::vector<std::vector<int>> query_labels(nq), candidate_labels(nc);
  for (int q = 0; q < nq; ++q) query_labels[q] = labeller->Labels(*queries[q]);
  for (int c = 0; c < nc; ++c) candidate_labels[c] = labeller->Labels(*candidates[c]);
  const ScoringScheme& scoring = labeller->model().scoring();
  std::vector<double> candidate_self(nc);
  for (int c = 0; c < nc; ++c) {
    candidate_self[c] = SmithWatermanScore(candidate_labels[c], candidate_labels[c], scoring);
  }
  const bool codes = method.codes > 0 && histogram_config >= 0;
  std::vector<std::vector<int>> query_codes, candidate_codes;
  std::vector<double> candidate_code_self;
  if (codes) {
    for (int q = 0; q < nq; ++q) query_codes.push_back(labeller->Codes(*queries[q]));
    for (int c = 0; c < nc; ++c) {
      candidate_codes.push_back(labeller->Codes(*candidates[c]));
      candidate_code_self.push_back(
          SmithWatermanScore(candidate_codes[c], candidate_codes[c], labeller->code_scoring()));
    }
  }
#pragma omp parallel for schedule(dynamic)
  for (int q = 0; q < nq; ++q) {
    const double self = SmithWatermanScore(query_labels[q], query_labels[q], scoring);
    std::optional<HistogramChannel> matcher;
    if (histogram_config >= 0 && !codes) {
      matcher.emplace(queries[q]->histograms[histogram_config], queries[q]->frame_rate,
                      &labeller->model());
    }
    const double code_self =
        codes ? SmithWatermanScore(query_codes[q], query_codes[q], labeller->code_scoring()) : 0;
    for (int c = 0; c < nc; ++c) {
      const double d = SmithWatermanScore(query_labels[q], candidate_labels[c], scoring);
      const double other = candidate_self[c];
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
      if (matcher) {
        score = MotionScore(method.options, score,
                            *matcher->Affinity(candidates[c]->histograms[histogram_config],
                                               candidates[c]->frame_rate));
      } else if (codes) {
        const double cd =
            SmithWatermanScore(query_codes[q], candidate_codes[c], labeller->code_scoring());
        score = MotionScore(method.options, score,
                            Norm(method, method.codes_norm, cd, code_self, candidate_code_self[c]));
      }
      scores(q, c) = score;
    }
  }
  return scores;
}

// --- metrics ----------------------------------------------------------------------------------

struct Query {
  int source = 0;  // corpus index
  std::string variant;
  int frames = 0;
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
  double best = -HUGE_VAL;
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

std::string LengthBucket(int frames) {
  if (frames < 60) return "length<60";
  if (frames <= 200) return "length60-200";
  return "length>200";
}

std::map<std::string, Metrics> Evaluate(const std::vector<CorpusEntry>& corpus,
                                        const std::vector<Query>& queries,
                                        const ScoreMatrix& scores, bool verbose,
                                        const std::string& label) {
  std::map<std::string, Metrics> by_kind;
  for (size_t q = 0; q < queries.size(); ++q) {
    const Eigen::VectorXd row = scores.row(q).transpose();
    const int rank = RankOfFirstRelevant(corpus, queries[q].source, row);
    for (const std::string& kind :
         {queries[q].variant, LengthBucket(queries[q].frames), std::string("all")}) {
      Metrics& m = by_kind[kind];
      ++m.queries;
      m.p_at_1 += rank == 1;
      m.mrr += 1.0 / rank;
      AddShapePairs(corpus, queries[q].source, row, &m);
    }
    if (verbose && rank > 1) {
      Eigen::Index top = 0;
      row.maxCoeff(&top);
      std::printf("  [%s] %-24s %-18s %3d frames rank %2d  top %s (%.4f) source %.4f\n",
                  label.c_str(), corpus[queries[q].source].name.c_str(), queries[q].variant.c_str(),
                  queries[q].frames, rank, corpus[top].name.c_str(), row[top],
                  row[queries[q].source]);
    }
  }
  for (auto& [kind, m] : by_kind) m.Finish();
  return by_kind;
}

// How well E-values separate relevant from irrelevant results, pooled over a part's queries.
struct SignificanceMetrics {
  int64_t relevant = 0;
  int64_t irrelevant = 0;
  int64_t relevant_hits = 0;        // relevant results with E < 0.01
  int64_t irrelevant_hits = 0;      // irrelevant results with E < 0.01
  int failed_fits = 0;              // queries whose scores could not be fitted
  double auc_e = std::nan("");      // P(a relevant result's E < an irrelevant one's), ties half
  double auc_score = std::nan("");  // the same for the raw scores (higher is more alike)
};

// Mann-Whitney AUC of `positive` against `negative` values, higher meaning positive; ties 1/2.
double Auc(std::vector<double> positive, std::vector<double> negative) {
  if (positive.empty() || negative.empty()) return std::nan("");
  std::sort(negative.begin(), negative.end());
  double wins = 0;
  for (double p : positive) {
    const auto lo = std::lower_bound(negative.begin(), negative.end(), p);
    const auto hi = std::upper_bound(negative.begin(), negative.end(), p);
    wins += static_cast<double>(lo - negative.begin()) + 0.5 * static_cast<double>(hi - lo);
  }
  return wins / (static_cast<double>(positive.size()) * static_cast<double>(negative.size()));
}

SignificanceMetrics EvaluateSignificance(const std::vector<CorpusEntry>& corpus,
                                         const std::vector<Query>& queries,
                                         const ScoreMatrix& scores) {
  SignificanceMetrics m;
  std::vector<double> rel_e, irr_e, rel_s, irr_s;
  for (size_t q = 0; q < queries.size(); ++q) {
    std::vector<double> row(scores.cols());
    for (Eigen::Index c = 0; c < scores.cols(); ++c) row[c] = scores(q, c);
    // Scores in [0, 1] (rho, the fused score) are fitted on the scale the server uses; the
    // baseline's minus-distances as they are.
    std::vector<double> fitted = row;
    if (std::all_of(row.begin(), row.end(), [](double s) { return s >= 0 && s <= 1; })) {
      for (double& s : fitted) s = ChanceScale(s);
    }
    const absl::StatusOr<SearchSignificance> sig = SearchEValues(fitted);
    if (!sig.ok()) {
      ++m.failed_fits;
      continue;
    }
    for (Eigen::Index c = 0; c < scores.cols(); ++c) {
      const bool relevant = Relevant(corpus, queries[q].source, static_cast<int>(c));
      const double e = sig->e_values[c];
      (relevant ? rel_e : irr_e).push_back(-e);
      (relevant ? rel_s : irr_s).push_back(row[c]);
      (relevant ? m.relevant_hits : m.irrelevant_hits) += e < 0.01;
    }
  }
  m.relevant = static_cast<int64_t>(rel_e.size());
  m.irrelevant = static_cast<int64_t>(irr_e.size());
  m.auc_e = Auc(rel_e, irr_e);
  m.auc_score = Auc(rel_s, irr_s);
  return m;
}

// --- shape robustness -------------------------------------------------------------------------

// Per real clip and shape change: whether the changed body scored above every other-motion
// corpus member with the clip as the query, and the margin (its score minus the best of them).
struct RobustnessRow {
  std::string clip;
  ShapeChange change;
  bool above = false;
  double margin = 0;
};

// --- the run ----------------------------------------------------------------------------------

struct Flags {
  std::vector<std::string> methods = {"baseline", "thesis", "graphs", "fused"};
  std::vector<std::string> parts = {"tuning", "held-out"};
  std::filesystem::path data;
  bool shared = true;
  bool tubes = true;
  bool robustness = true;
  int frames = 48;
  bool verbose = false;
  std::string dump_scores;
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
    } else if (auto v = value("--parts")) {
      flags.parts = absl::StrSplit(*v, ',', absl::SkipEmpty());
    } else if (auto v = value("--data")) {
      flags.data = *v;
    } else if (auto v = value("--frames")) {
      flags.frames = std::atoi(v->c_str());
    } else if (auto v = value("--dump-scores")) {
      flags.dump_scores = *v;
    } else if (arg == "--no-shared") {
      flags.shared = false;
    } else if (arg == "--no-tubes") {
      flags.tubes = false;
    } else if (arg == "--no-robustness") {
      flags.robustness = false;
    } else if (arg == "--verbose") {
      flags.verbose = true;
    } else {
      Usage("unknown argument: " + std::string(arg));
    }
  }
  for (const std::string& p : flags.parts) {
    if (p != "tuning" && p != "held-out") Usage("unknown part: " + p);
  }
  return flags;
}

std::filesystem::path DataDir(const Flags& flags) {
  if (!flags.shared) return {};
  if (!flags.data.empty()) return flags.data;
  if (const char* env = std::getenv("GALLOP_DATA_DIR")) return env;
  return std::filesystem::path(GALLOP_SOURCE_DIR) / ".." / "shared" / "data";
}

// What one part gives each method.
struct PartResult {
  std::map<std::string, Metrics> metrics;
  SignificanceMetrics significance;
  std::vector<RobustnessRow> robustness;
  double seconds = 0;
};

// The leave-one-out folds of a part: fold 0 trains on every corpus member; fold 1 + r on every
// member but real clip r. Returns, per corpus member, the fold its queries are labelled in.
std::vector<int> FoldOfSource(const Part& part, std::vector<int>* excluded) {
  std::vector<int> fold(part.corpus.size(), 0);
  excluded->assign(1, -1);
  for (size_t s = 0; s < part.corpus.size(); ++s) {
    if (!part.corpus[s].real) continue;
    fold[s] = static_cast<int>(excluded->size());
    excluded->push_back(static_cast<int>(s));
  }
  return fold;
}

class PartRun {
 public:
  PartRun(const Flags& flags, const std::vector<MethodSpec>& methods, const Configs& configs,
          Part part)
      : flags_(flags), methods_(methods), configs_(configs), part_(std::move(part)) {}

  std::vector<PartResult> Run() {
    AnalyseCorpusAndQueries();
    std::vector<PartResult> results;
    for (size_t mi = 0; mi < methods_.size(); ++mi) results.push_back(RunMethod(mi));
    return results;
  }

  const Part& part() const { return part_; }

 private:
  void AnalyseCorpusAndQueries() {
    auto start = Clock::now();
    for (const DeformingMesh& mesh : part_.meshes) {
      corpus_.push_back(Features(configs_, mesh, part_.frame_rate));
    }
    std::printf("[%s] corpus: %zu animations analysed, %.1f s\n", part_.name.c_str(),
                corpus_.size(), Seconds(start));
    std::vector<double> edges;
    for (const DeformingMesh& mesh : part_.meshes) edges.push_back(RelativeMeanEdge(mesh));
    std::sort(edges.begin(), edges.end());
    std::printf("[%s] relative mean edge (core/analysis/strain.h) min %.5f median %.5f max %.5f\n",
                part_.name.c_str(), edges.front(), edges[edges.size() / 2], edges.back());
    start = Clock::now();
    for (size_t s = 0; s < part_.meshes.size(); ++s) {
      for (const VariantKind& kind : part_.variants) {
        const VariantMesh v = MakeVariant(part_.meshes[s], part_.frame_rate, kind.name, 1000 + s);
        queries_.push_back({static_cast<int>(s), kind.name, v.mesh.num_frames()});
        query_items_.push_back(Features(configs_, v.mesh, v.frame_rate));
      }
    }
    std::printf("[%s] %zu queries made and analysed, %.1f s\n", part_.name.c_str(), queries_.size(),
                Seconds(start));
    if (flags_.robustness) {
      start = Clock::now();
      for (size_t s = 0; s < part_.meshes.size(); ++s) {
        if (!part_.corpus[s].real) continue;
        for (const std::string& kind : ShapeChangeKinds()) {
          for (double level : ShapeChangeLevels(kind)) {
            const ShapeChange change{kind, level};
            shape_changes_.push_back({static_cast<int>(s), change});
            shape_items_.push_back(
                Features(configs_, MakeShapeChange(part_.meshes[s], change), part_.frame_rate));
          }
        }
      }
      if (!shape_items_.empty()) {
        std::printf("[%s] %zu shape changes made and analysed, %.1f s\n", part_.name.c_str(),
                    shape_items_.size(), Seconds(start));
      }
    }
  }

  PartResult RunMethod(size_t mi) {
    const MethodSpec& method = methods_[mi];
    const auto start = Clock::now();
    const int nc = static_cast<int>(corpus_.size());
    std::vector<const Item*> candidates;
    for (const Item& it : corpus_) candidates.push_back(&it);
    std::vector<int> excluded;
    const std::vector<int> fold_of = FoldOfSource(part_, &excluded);
    ScoreMatrix scores(queries_.size(), nc);
    PartResult result;
    std::unique_ptr<GedCache>& cache = caches_[GedKey(method.options.model.ged)];
    if (!cache) cache = std::make_unique<GedCache>(method.options.model.ged);
    for (size_t fold = 0; fold < excluded.size(); ++fold) {
      std::vector<const Item*> fold_queries;
      std::vector<size_t> rows;
      for (size_t q = 0; q < queries_.size(); ++q) {
        if (fold_of[queries_[q].source] != static_cast<int>(fold)) continue;
        fold_queries.push_back(&query_items_[q]);
        rows.push_back(q);
      }
      std::optional<Labeller> labeller;
      if (!method.baseline) {
        labeller.emplace(method, configs_.analysis_of[mi], configs_.histograms_of[mi], cache.get());
        std::vector<const Item*> training;
        for (int c = 0; c < nc; ++c) {
          if (c != excluded[fold]) training.push_back(&corpus_[c]);
        }
        labeller->Train(training);
      }
      ScoreMatrix fold_scores = Score(method, configs_.histograms_of[mi], fold_queries, candidates,
                                      labeller ? &*labeller : nullptr);
      if (method.hub > 0) {
        const ScoreMatrix among = Score(method, configs_.histograms_of[mi], candidates, candidates,
                                        labeller ? &*labeller : nullptr);
        for (int c = 0; c < nc; ++c) {
          std::vector<double> column;
          for (int x = 0; x < nc; ++x) {
            if (x != c) column.push_back(among(x, c));
          }
          const size_t k = std::min<size_t>(method.hub, column.size());
          std::partial_sort(column.begin(), column.begin() + k, column.end(), std::greater<>());
          double level = 0;
          for (size_t i = 0; i < k; ++i) level += column[i] / k;
          fold_scores.col(c).array() -= method.hub_alpha * level;
        }
      }
      for (size_t r = 0; r < rows.size(); ++r) scores.row(rows[r]) = fold_scores.row(r);
      if (fold > 0) {
        Robustness(method, mi, excluded[fold], candidates, labeller ? &*labeller : nullptr,
                   &result.robustness);
      }
    }
    DumpScores(method, scores);
    result.metrics = Evaluate(part_.corpus, queries_, scores, flags_.verbose,
                              absl::StrCat(part_.name, " ", method.label));
    result.significance = EvaluateSignificance(part_.corpus, queries_, scores);
    result.seconds = Seconds(start);
    std::printf("[%s] %s: %.1f s\n", part_.name.c_str(), method.label.c_str(), result.seconds);
    return result;
  }

  // The robustness rows of real clip `clip` (corpus index) for one method.
  void Robustness(const MethodSpec& method, size_t mi, int clip,
                  const std::vector<const Item*>& candidates, const Labeller* labeller,
                  std::vector<RobustnessRow>* rows) {
    std::vector<const Item*> all = candidates;
    std::vector<size_t> changes;
    for (size_t k = 0; k < shape_changes_.size(); ++k) {
      if (shape_changes_[k].first != clip) continue;
      changes.push_back(k);
      all.push_back(&shape_items_[k]);
    }
    if (changes.empty()) return;
    const ScoreMatrix s =
        Score(method, configs_.histograms_of[mi], {&corpus_[clip]}, all, labeller);
    double best_other = -HUGE_VAL;
    for (size_t c = 0; c < candidates.size(); ++c) {
      if (static_cast<int>(c) == clip || part_.corpus[c].motion == part_.corpus[clip].motion) {
        continue;
      }
      best_other = std::max(best_other, s(0, c));
    }
    for (size_t j = 0; j < changes.size(); ++j) {
      const double v = s(0, candidates.size() + j);
      rows->push_back({part_.corpus[clip].name, shape_changes_[changes[j]].second, v > best_other,
                       v - best_other});
    }
  }

  void DumpScores(const MethodSpec& method, const ScoreMatrix& scores) const {
    if (flags_.dump_scores.empty()) return;
    std::printf("[%s] %s: scores of %s queries (rows) against the corpus (columns, same order)\n",
                part_.name.c_str(), method.label.c_str(), flags_.dump_scores.c_str());
    for (size_t q = 0; q < queries_.size(); ++q) {
      if (queries_[q].variant != flags_.dump_scores) continue;
      std::printf("%-24s", part_.corpus[queries_[q].source].name.c_str());
      for (Eigen::Index c = 0; c < scores.cols(); ++c) {
        const bool same = Relevant(part_.corpus, queries_[q].source, static_cast<int>(c));
        std::printf(" %s%3.0f", same ? "*" : " ", 100 * scores(q, c));
      }
      std::printf("\n");
    }
  }

  const Flags& flags_;
  const std::vector<MethodSpec>& methods_;
  const Configs& configs_;
  Part part_;
  std::vector<Item> corpus_;
  std::vector<Query> queries_;
  std::vector<Item> query_items_;
  std::vector<std::pair<int, ShapeChange>> shape_changes_;
  std::vector<Item> shape_items_;
  std::map<std::string, std::unique_ptr<GedCache>> caches_;
};

// --- report -----------------------------------------------------------------------------------

int Width(const std::string& label) { return static_cast<int>(std::max<size_t>(8, label.size())); }

template <typename Value>
void PrintTable(const char* title, const std::vector<std::string>& rows,
                const std::vector<MethodSpec>& methods, const std::vector<PartResult>& results,
                Value value) {
  std::printf("\n%s\n%-18s %6s", title, "", "n");
  for (const MethodSpec& m : methods) std::printf(" %*s", Width(m.label), m.label.c_str());
  std::printf("\n");
  for (const std::string& row : rows) {
    auto it = results[0].metrics.find(row);
    if (it == results[0].metrics.end()) continue;
    std::printf("%-18s %6d", row.c_str(), it->second.queries);
    for (size_t mi = 0; mi < methods.size(); ++mi) {
      std::printf(" %*.3f", Width(methods[mi].label), value(results[mi].metrics.at(row)));
    }
    std::printf("\n");
  }
}

void PrintPart(const Part& part, const std::vector<MethodSpec>& methods,
               const std::vector<PartResult>& results) {
  std::printf("\n=== %s part: %zu corpus animations, %zu transformations ===\n", part.name.c_str(),
              part.corpus.size(), part.variants.size());
  for (const VariantKind& k : part.variants) {
    std::printf("  %-18s %s\n", k.name.c_str(), k.description.c_str());
  }
  std::vector<std::string> rows;
  for (const VariantKind& k : part.variants) rows.push_back(k.name);
  for (const char* r : {"length<60", "length60-200", "length>200", "all"}) rows.push_back(r);
  PrintTable("P@1 (ties with irrelevant entries count against)", rows, methods, results,
             [](const Metrics& m) { return m.p_at_1; });
  PrintTable("MRR", rows, methods, results, [](const Metrics& m) { return m.mrr; });
  PrintTable("shape pairs: share of (same motion, other body) above (same body, other motion)",
             rows, methods, results, [](const Metrics& m) { return m.shape(); });
  std::printf(
      "\nsignificance (E-values fitted per query on its scores against the corpus): ROC AUC of "
      "E and of the raw score, relevant vs irrelevant results; share with E < 0.01\n"
      "%-18s %8s %8s %10s %12s %8s\n",
      "method", "AUC(E)", "AUC(s)", "rel E<.01", "irrel E<.01", "no fit");
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    const SignificanceMetrics& s = results[mi].significance;
    std::printf("%-18s %8.3f %8.3f %10.3f %12.4f %8d\n", methods[mi].label.c_str(), s.auc_e,
                s.auc_score, s.relevant > 0 ? double(s.relevant_hits) / s.relevant : std::nan(""),
                s.irrelevant > 0 ? double(s.irrelevant_hits) / s.irrelevant : std::nan(""),
                s.failed_fits);
  }
}

// Largest level of `kind` such that it and every smaller level scored above (0 if none).
double LargestPassingLevel(const std::vector<RobustnessRow>& rows, const std::string& clip,
                           const std::string& kind) {
  double passing = 0;
  for (double level : ShapeChangeLevels(kind)) {
    for (const RobustnessRow& r : rows) {
      if (r.clip != clip || r.change.kind != kind || r.change.level != level) continue;
      if (!r.above) return passing;
      passing = level;
    }
  }
  return passing;
}

void PrintRobustness(const std::vector<MethodSpec>& methods,
                     const std::vector<PartResult>& results) {
  if (results.empty() || results[0].robustness.empty()) return;
  std::printf(
      "\nshape robustness (held-out): score of the changed body minus the best other-motion "
      "corpus member, the real clip as the query (> 0: ranked above all of them)\n");
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    std::printf("[%s]\n%-16s", methods[mi].label.c_str(), "clip");
    for (const std::string& kind : ShapeChangeKinds()) {
      for (double level : ShapeChangeLevels(kind)) {
        std::printf(" %9s", absl::StrCat(kind == "offset" ? "o" : kind.substr(8), level).c_str());
      }
    }
    std::printf(" | largest offset, stretch x/y/z\n");
    std::vector<std::string> clips;
    for (const RobustnessRow& r : results[mi].robustness) {
      if (std::find(clips.begin(), clips.end(), r.clip) == clips.end()) clips.push_back(r.clip);
    }
    for (const std::string& clip : clips) {
      std::printf("%-16s", clip.c_str());
      for (const RobustnessRow& r : results[mi].robustness) {
        if (r.clip == clip) std::printf(" %+9.4f", r.margin);
      }
      std::printf(" | %g", LargestPassingLevel(results[mi].robustness, clip, "offset"));
      for (const char* kind : {"stretch-x", "stretch-y", "stretch-z"}) {
        std::printf(" %g", LargestPassingLevel(results[mi].robustness, clip, kind));
      }
      std::printf("\n");
    }
  }
}

// The one table to read: each method's headline figures on both parts, side by side.
void PrintSummary(const std::vector<MethodSpec>& methods, const std::vector<Part>& parts,
                  const std::vector<std::vector<PartResult>>& results) {
  std::printf("\nsummary: P@1 / MRR / worst transformation's P@1 / P@1 under 60 frames\n%-18s",
              "method");
  for (const Part& p : parts) std::printf(" %32s", p.name.c_str());
  std::printf("\n");
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    std::printf("%-18s", methods[mi].label.c_str());
    for (size_t p = 0; p < parts.size(); ++p) {
      const auto& m = results[p][mi].metrics;
      double worst = 1;
      for (const VariantKind& k : parts[p].variants) worst = std::min(worst, m.at(k.name).p_at_1);
      auto it = m.find("length<60");
      std::printf("    %6.3f %6.3f %6.3f %6.3f", m.at("all").p_at_1, m.at("all").mrr, worst,
                  it == m.end() ? std::nan("") : it->second.p_at_1);
    }
    std::printf("\n");
  }
}

int Run(const Flags& flags) {
  const auto run_start = Clock::now();
  std::vector<MethodSpec> methods;
  for (const std::string& m : flags.methods) methods.push_back(ParseMethod(m));
  const Configs configs = MakeConfigs(methods);
  PartOptions part_options;
  part_options.tuning_frames = flags.frames;
  part_options.tubes = flags.tubes;
  part_options.data_dir = DataDir(flags);
  std::vector<Part> parts;
  std::vector<std::vector<PartResult>> results;
  for (const std::string& name : flags.parts) {
    PartRun run(flags, methods, configs,
                name == "tuning" ? TuningPart(part_options) : HeldOutPart(part_options));
    results.push_back(run.Run());
    PrintPart(run.part(), methods, results.back());
    if (name == "held-out") PrintRobustness(methods, results.back());
    Part described = run.part();
    described.meshes.clear();
    parts.push_back(std::move(described));
  }
  PrintSummary(methods, parts, results);
  std::printf("\nmethods:\n");
  for (const MethodSpec& m : methods) {
    if (m.baseline) {
      std::printf(
          "  %s: %d-bin histograms of previous-pose s_hat per frame, L1, subsequence DTW; "
          "surface_smoothing=%d noise_sigma_factor=%g lag_seconds=%g sigma=%g\n",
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
}  // namespace gallop::bench

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines show as they come, also in a file
  return gallop::bench::Run(gallop::bench::ParseFlags(argc, argv));
}
