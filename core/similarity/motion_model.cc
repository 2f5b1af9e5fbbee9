// Training, labelling and the versioned blob of the cluster model (docs/method.md#cluster-model,
// thesis section 5.4.1). Prototypes: all distinct graphs up to a cap, beyond it the farthest-point
// k-centres heuristic (Gonzalez 1985, a 2-approximation of the covering radius) from the first
// training graph. Distances come from GedCache, so each distinct pair is computed once. The blob
// is written field by field in little-endian order, never by copying structs, so it reads the same
// on every platform.
#include "core/similarity/motion_model.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <unordered_map>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/coding.h"
#include "core/crc32.h"
#include "core/method_options.h"
#include "core/option_table.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

constexpr std::string_view kMagic = "GLPMODEL";

// Returns "" when `options` are within their ranges in the option table, else what is wrong.
std::string OptionsError(const MotionModelOptions& options) {
  MethodOptions method;
  method.model = options;
  return OptionGroupError(method, OptionGroup::kModel);
}

// Returns "" when `g` satisfies the Graph invariants, else the first violation.
std::string GraphError(const Graph& g) {
  const int n = g.num_nodes();
  if (g.sizes.size() != g.kinds.size()) {
    return absl::StrCat("has ", g.kinds.size(), " node kinds but ", g.sizes.size(), " sizes");
  }
  for (int i = 0; i < n; ++i) {
    if (g.kinds[i] != NodeKind::kRigid && g.kinds[i] != NodeKind::kDeformed) {
      return absl::StrCat("node ", i, " has unknown kind ", static_cast<int>(g.kinds[i]));
    }
    if (g.sizes[i] < 0) return absl::StrCat("node ", i, " has negative size ", g.sizes[i]);
  }
  for (int e = 0; e < g.num_edges(); ++e) {
    const auto [u, v] = g.edges[e];
    if (!(0 <= u && u < v && v < n)) {
      return absl::StrCat("edge ", e, " (", u, ", ", v, ") is not 0 <= u < v < ", n);
    }
    if (e > 0 && !(g.edges[e - 1] < g.edges[e])) {
      return absl::StrCat("edge ", e, " (", u, ", ", v, ") is out of order or repeated");
    }
  }
  return "";
}

// WriteOptions and ReadOptions list every GedOptions field; a new field must be added to both
// (and, if it changes distances, to a new blob version).
static_assert(sizeof(GedOptions) == 16, "GedOptions changed: update the model blob");

// Stable codes for the blob, independent of the enum's declaration order.
uint8_t GedModeCode(GedMode mode) {
  switch (mode) {
    case GedMode::kAuto:
      return 0;
    case GedMode::kExact:
      return 1;
    case GedMode::kBeam:
      return 2;
    case GedMode::kBipartite:
      return 3;
  }
  return 0;
}

bool GedModeFromCode(uint8_t code, GedMode* mode) {
  static constexpr std::array<GedMode, 4> kModes = {GedMode::kAuto, GedMode::kExact, GedMode::kBeam,
                                                    GedMode::kBipartite};
  if (code >= kModes.size()) return false;
  *mode = kModes[code];
  return true;
}

// The caller's cache when it computes the distances this model was trained with, else a private
// one owned by `local`.
GedCache* ChooseCache(GedCache* cache, const GedOptions& options,
                      std::unique_ptr<GedCache>& local) {
  if (cache != nullptr && cache->options() == options) return cache;
  local = std::make_unique<GedCache>(options);
  return local.get();
}

class BlobWriter {
 public:
  void Bytes(std::string_view s) { out_.append(s); }
  void U8(uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void U32(uint32_t v) { PutFixed32(&out_, v); }
  void U64(uint64_t v) { PutFixed64(&out_, v); }
  void I32(int32_t v) { U32(static_cast<uint32_t>(v)); }
  void Bool(bool v) { U8(v ? 1 : 0); }
  void F64(double v) { PutDouble(&out_, v); }
  void Count(size_t n) { U32(static_cast<uint32_t>(n)); }
  std::string Take() { return std::move(out_); }
  const std::string& data() const { return out_; }

 private:
  std::string out_;
};

// Reads the fields BlobWriter wrote; every failure is DATA_LOSS naming the field and the offset.
class BlobReader {
 public:
  explicit BlobReader(std::string_view data) : data_(data) {}

  size_t offset() const { return offset_; }
  size_t remaining() const { return data_.size() - offset_; }

  absl::Status Bytes(absl::string_view field, size_t n, std::string_view* out) {
    GALLOP_RETURN_IF_ERROR(Need(field, n));
    *out = data_.substr(offset_, n);
    offset_ += n;
    return absl::OkStatus();
  }
  absl::Status U8(absl::string_view field, uint8_t* v) {
    GALLOP_RETURN_IF_ERROR(Need(field, 1));
    *v = static_cast<uint8_t>(data_[offset_++]);
    return absl::OkStatus();
  }
  absl::Status U32(absl::string_view field, uint32_t* v) {
    GALLOP_RETURN_IF_ERROR(Need(field, 4));
    *v = DecodeFixed32(data_.data() + offset_);
    offset_ += 4;
    return absl::OkStatus();
  }
  absl::Status U64(absl::string_view field, uint64_t* v) {
    GALLOP_RETURN_IF_ERROR(Need(field, 8));
    *v = DecodeFixed64(data_.data() + offset_);
    offset_ += 8;
    return absl::OkStatus();
  }
  absl::Status I32(absl::string_view field, int32_t* v) {
    uint32_t u = 0;
    GALLOP_RETURN_IF_ERROR(U32(field, &u));
    *v = static_cast<int32_t>(u);
    return absl::OkStatus();
  }
  absl::Status Bool(absl::string_view field, bool* v) {
    uint8_t u = 0;
    GALLOP_RETURN_IF_ERROR(U8(field, &u));
    if (u > 1) return Invalid(field, absl::StrCat("boolean byte is ", u, ", expected 0 or 1"));
    *v = u == 1;
    return absl::OkStatus();
  }
  absl::Status F64(absl::string_view field, double* v) {
    uint64_t u = 0;
    GALLOP_RETURN_IF_ERROR(U64(field, &u));
    *v = std::bit_cast<double>(u);
    return absl::OkStatus();
  }
  // A double that must be finite (every double in the blob is).
  absl::Status Finite(absl::string_view field, double* v) {
    GALLOP_RETURN_IF_ERROR(F64(field, v));
    if (!std::isfinite(*v)) return Invalid(field, absl::StrCat("value ", *v, " is not finite"));
    return absl::OkStatus();
  }
  absl::Status NonNegative(absl::string_view field, int32_t* v) {
    GALLOP_RETURN_IF_ERROR(I32(field, v));
    if (*v < 0) return Invalid(field, absl::StrCat("value ", *v, " is negative"));
    return absl::OkStatus();
  }
  // Reads an element count and checks that count elements of element_size bytes fit in the rest
  // of the blob, so a corrupt count can neither over-allocate nor run past the end.
  absl::Status Count(absl::string_view field, size_t element_size, size_t* count) {
    uint32_t n = 0;
    GALLOP_RETURN_IF_ERROR(U32(field, &n));
    if (element_size != 0 && n > remaining() / element_size) {
      return absl::DataLossError(absl::StrCat("model blob field ", field, " at byte ", offset_ - 4,
                                              " claims ", n, " entries of ", element_size,
                                              " bytes but only ", remaining(), " bytes remain"));
    }
    *count = n;
    return absl::OkStatus();
  }
  // A vector of `n` finite doubles (the count was already checked against the blob size).
  absl::Status FiniteVector(absl::string_view field, size_t n, double* out) {
    for (size_t i = 0; i < n; ++i) GALLOP_RETURN_IF_ERROR(Finite(field, &out[i]));
    return absl::OkStatus();
  }

  absl::Status Invalid(absl::string_view field, absl::string_view what) const {
    return absl::DataLossError(
        absl::StrCat("model blob field ", field, " (before byte ", offset_, "): ", what));
  }

 private:
  absl::Status Need(absl::string_view field, size_t n) const {
    if (n > remaining()) {
      return absl::DataLossError(absl::StrCat("model blob truncated in field ", field, " at byte ",
                                              offset_, ": needs ", n, " bytes, ", remaining(),
                                              " left"));
    }
    return absl::OkStatus();
  }

  std::string_view data_;
  size_t offset_ = 0;
};

// Order of the blob: magic, version, options, prototypes, PCA, centres, scoring, training labels,
// stats, (version >= 2) the frame codebook, CRC-32 of everything before it. Matrices are written
// in the order named beside them.
void WriteOptions(const MotionModelOptions& o, BlobWriter& w) {
  w.I32(o.num_clusters);
  w.F64(o.pca_variance);
  w.I32(o.pca_components);
  w.I32(o.max_prototypes);
  w.I32(o.kmeans_restarts);
  w.I32(o.kmeans_max_iterations);
  w.U64(o.seed);
  w.F64(o.gap_beta);
  w.Bool(o.distinct_prototypes);
  w.U8(GedModeCode(o.ged.mode));
  w.I32(o.ged.exact_max_nodes);
  w.I32(o.ged.beam_width);
  w.Bool(o.ged.node_kind_cost);
}

absl::Status ReadOptions(BlobReader& r, MotionModelOptions* o) {
  GALLOP_RETURN_IF_ERROR(r.I32("options.num_clusters", &o->num_clusters));
  GALLOP_RETURN_IF_ERROR(r.F64("options.pca_variance", &o->pca_variance));
  GALLOP_RETURN_IF_ERROR(r.I32("options.pca_components", &o->pca_components));
  GALLOP_RETURN_IF_ERROR(r.I32("options.max_prototypes", &o->max_prototypes));
  GALLOP_RETURN_IF_ERROR(r.I32("options.kmeans_restarts", &o->kmeans_restarts));
  GALLOP_RETURN_IF_ERROR(r.I32("options.kmeans_max_iterations", &o->kmeans_max_iterations));
  GALLOP_RETURN_IF_ERROR(r.U64("options.seed", &o->seed));
  GALLOP_RETURN_IF_ERROR(r.F64("options.gap_beta", &o->gap_beta));
  GALLOP_RETURN_IF_ERROR(r.Bool("options.distinct_prototypes", &o->distinct_prototypes));
  uint8_t mode = 0;
  GALLOP_RETURN_IF_ERROR(r.U8("options.ged.mode", &mode));
  if (!GedModeFromCode(mode, &o->ged.mode)) {
    return r.Invalid("options.ged.mode", absl::StrCat("unknown GED mode code ", mode));
  }
  GALLOP_RETURN_IF_ERROR(r.I32("options.ged.exact_max_nodes", &o->ged.exact_max_nodes));
  GALLOP_RETURN_IF_ERROR(r.I32("options.ged.beam_width", &o->ged.beam_width));
  GALLOP_RETURN_IF_ERROR(r.Bool("options.ged.node_kind_cost", &o->ged.node_kind_cost));
  if (const std::string error = OptionsError(*o); !error.empty()) {
    return r.Invalid("options", error);
  }
  return absl::OkStatus();
}

void WriteGraph(const Graph& g, BlobWriter& w) {
  w.Count(g.kinds.size());
  for (NodeKind k : g.kinds) w.U8(static_cast<uint8_t>(k));
  for (int32_t s : g.sizes) w.I32(s);
  w.Count(g.edges.size());
  for (const auto& [u, v] : g.edges) {
    w.I32(u);
    w.I32(v);
  }
}

absl::Status ReadGraph(BlobReader& r, const std::string& field, Graph* g) {
  size_t nodes = 0;
  // Each node takes 1 kind byte and a 4-byte size.
  GALLOP_RETURN_IF_ERROR(r.Count(field + ".nodes", 5, &nodes));
  g->kinds.resize(nodes);
  g->sizes.resize(nodes);
  for (size_t i = 0; i < nodes; ++i) {
    uint8_t kind = 0;
    GALLOP_RETURN_IF_ERROR(r.U8(field + ".kinds", &kind));
    if (kind > 1) return r.Invalid(field + ".kinds", absl::StrCat("node kind ", kind));
    g->kinds[i] = static_cast<NodeKind>(kind);
  }
  for (size_t i = 0; i < nodes; ++i) GALLOP_RETURN_IF_ERROR(r.I32(field + ".sizes", &g->sizes[i]));
  size_t edges = 0;
  GALLOP_RETURN_IF_ERROR(r.Count(field + ".edges", 8, &edges));
  g->edges.resize(edges);
  for (auto& [u, v] : g->edges) {
    GALLOP_RETURN_IF_ERROR(r.I32(field + ".edges", &u));
    GALLOP_RETURN_IF_ERROR(r.I32(field + ".edges", &v));
  }
  if (const std::string error = GraphError(*g); !error.empty()) return r.Invalid(field, error);
  return absl::OkStatus();
}

void WriteStats(const TrainingStats& s, BlobWriter& w) {
  w.I32(s.num_graphs);
  w.I32(s.num_distinct_graphs);
  w.I32(s.num_prototypes);
  w.Bool(s.prototypes_capped);
  w.F64(s.prototype_radius);
  w.I32(s.pca_components);
  w.F64(s.explained_variance);
  w.I32(s.num_clusters_requested);
  w.I32(s.num_clusters);
  w.I32(s.num_distinct_points);
  w.F64(s.inertia);
  w.I32(s.best_restart);
  w.Count(s.restart_inertia.size());
  for (double v : s.restart_inertia) w.F64(v);
  w.Count(s.iterations.size());
  for (const KMeansIterationStats& it : s.iterations) {
    w.I32(it.restart);
    w.I32(it.iteration);
    w.F64(it.inertia);
    w.I32(it.changed);
  }
  w.Count(s.cluster_sizes.size());
  for (int v : s.cluster_sizes) w.I32(v);
  w.F64(s.mean_cluster_distance);
}

absl::Status ReadStats(BlobReader& r, TrainingStats* s) {
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.num_graphs", &s->num_graphs));
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.num_distinct_graphs", &s->num_distinct_graphs));
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.num_prototypes", &s->num_prototypes));
  GALLOP_RETURN_IF_ERROR(r.Bool("stats.prototypes_capped", &s->prototypes_capped));
  GALLOP_RETURN_IF_ERROR(r.Finite("stats.prototype_radius", &s->prototype_radius));
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.pca_components", &s->pca_components));
  GALLOP_RETURN_IF_ERROR(r.Finite("stats.explained_variance", &s->explained_variance));
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.num_clusters_requested", &s->num_clusters_requested));
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.num_clusters", &s->num_clusters));
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.num_distinct_points", &s->num_distinct_points));
  GALLOP_RETURN_IF_ERROR(r.Finite("stats.inertia", &s->inertia));
  GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.best_restart", &s->best_restart));
  size_t n = 0;
  GALLOP_RETURN_IF_ERROR(r.Count("stats.restart_inertia", 8, &n));
  s->restart_inertia.resize(n);
  GALLOP_RETURN_IF_ERROR(r.FiniteVector("stats.restart_inertia", n, s->restart_inertia.data()));
  if (s->best_restart >= static_cast<int>(n)) {
    return r.Invalid("stats.best_restart",
                     absl::StrCat("restart ", s->best_restart, " of ", n, " restarts"));
  }
  GALLOP_RETURN_IF_ERROR(r.Count("stats.iterations", 20, &n));
  s->iterations.resize(n);
  for (KMeansIterationStats& it : s->iterations) {
    GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.iterations.restart", &it.restart));
    GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.iterations.iteration", &it.iteration));
    GALLOP_RETURN_IF_ERROR(r.Finite("stats.iterations.inertia", &it.inertia));
    GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.iterations.changed", &it.changed));
  }
  GALLOP_RETURN_IF_ERROR(r.Count("stats.cluster_sizes", 4, &n));
  s->cluster_sizes.resize(n);
  for (int& v : s->cluster_sizes) GALLOP_RETURN_IF_ERROR(r.NonNegative("stats.cluster_sizes", &v));
  GALLOP_RETURN_IF_ERROR(r.Finite("stats.mean_cluster_distance", &s->mean_cluster_distance));
  return absl::OkStatus();
}

// The scoring of centres (k x dim, one per row) whose pairwise distances are `distance`:
// substitution mean(D) - D, gap beta * mean(D). Returns mean(D).
double AffinityScoring(const Eigen::MatrixXd& distance, double beta, ScoringScheme* scoring) {
  const Eigen::Index k = distance.rows();
  double sum = 0;
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) sum += distance(a, b);
  }
  const double mean = sum / (static_cast<double>(k) * static_cast<double>(k));
  scoring->substitution = (Eigen::MatrixXd::Constant(k, k, mean) - distance).eval();
  scoring->gap = beta * mean;
  return mean;
}

// Every row of `histograms` stacked, after checking what MotionModel::Train promises.
absl::StatusOr<Eigen::MatrixXd> StackRows(absl::Span<const Eigen::MatrixXd> histograms) {
  Eigen::Index rows = 0;
  Eigen::Index bins = -1;
  for (size_t a = 0; a < histograms.size(); ++a) {
    const Eigen::MatrixXd& h = histograms[a];
    if (h.rows() == 0) continue;
    if (bins >= 0 && h.cols() != bins) {
      return absl::InvalidArgumentError(absl::StrCat("frame codebook: training animation ", a,
                                                     " has histograms of ", h.cols(),
                                                     " bins, earlier ones ", bins));
    }
    if (!h.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("frame codebook: training animation ", a,
                                                     " has a histogram entry that is not finite"));
    }
    bins = h.cols();
    rows += h.rows();
  }
  if (rows == 0 || bins <= 0) {
    return absl::InvalidArgumentError(
        "frame codebook: frame_codes > 0 but no training animation has a histogram row");
  }
  Eigen::MatrixXd points(rows, bins);
  Eigen::Index at = 0;
  for (const Eigen::MatrixXd& h : histograms) {
    if (h.rows() == 0) continue;
    points.middleRows(at, h.rows()) = h;
    at += h.rows();
  }
  return points;
}

// Codebook section of the blob (version >= 2): code count, bins, centres row-major, gap.
// The substitution matrix is recomputed from the centres on reading.
void WriteFrameCodebook(const Eigen::MatrixXd& centres, const ScoringScheme& scoring,
                        BlobWriter& w) {
  w.Count(centres.rows());
  w.Count(centres.cols());
  for (Eigen::Index c = 0; c < centres.rows(); ++c) {
    for (Eigen::Index b = 0; b < centres.cols(); ++b) w.F64(centres(c, b));
  }
  w.F64(scoring.gap);
}

// L1 distance between every two centres (rows), the histograms' own metric.
Eigen::MatrixXd FrameCodeDistances(const Eigen::MatrixXd& centres) {
  const Eigen::Index k = centres.rows();
  Eigen::MatrixXd distance = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = a + 1; b < k; ++b) {
      distance(a, b) = distance(b, a) = (centres.row(a) - centres.row(b)).lpNorm<1>();
    }
  }
  return distance;
}

// Reads what WriteFrameCodebook wrote, preceded by the two frame-code options, into `o`,
// `centres` and `scoring`.
absl::Status ReadFrameCodebook(BlobReader& r, MotionModelOptions* o, Eigen::MatrixXd* centres,
                               ScoringScheme* scoring) {
  GALLOP_RETURN_IF_ERROR(r.I32("options.frame_codes", &o->frame_codes));
  GALLOP_RETURN_IF_ERROR(r.F64("options.frame_code_gap_beta", &o->frame_code_gap_beta));
  GALLOP_RETURN_IF_ERROR(r.F64("options.frame_code_step_seconds", &o->frame_code_step_seconds));
  if (const std::string error = OptionsError(*o); !error.empty()) {
    return r.Invalid("options", error);
  }
  size_t k = 0;
  size_t bins = 0;
  GALLOP_RETURN_IF_ERROR(r.Count("frame_codes", 0, &k));
  // Each code takes 8 bytes per bin; bins >= 1 when there are codes.
  GALLOP_RETURN_IF_ERROR(r.Count("frame_codes.bins", 0, &bins));
  if (k > static_cast<size_t>(o->frame_codes)) {
    return r.Invalid("frame_codes", absl::StrCat(k, " codes, expected at most ", o->frame_codes));
  }
  if ((k == 0) != (bins == 0) || (o->frame_codes > 0 && k == 0)) {
    return r.Invalid("frame_codes", absl::StrCat(k, " codes of ", bins,
                                                 " bins for frame_codes = ", o->frame_codes));
  }
  if (k > 0 && bins > r.remaining() / 8 / k) {
    return r.Invalid("frame_codes", absl::StrCat(k, " x ", bins, " centres need more than the ",
                                                 r.remaining(), " bytes left"));
  }
  centres->resize(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(bins));
  for (size_t c = 0; c < k; ++c) {
    for (size_t b = 0; b < bins; ++b) {
      GALLOP_RETURN_IF_ERROR(r.Finite("frame_codes.centres", &(*centres)(c, b)));
    }
  }
  double gap = 0;
  GALLOP_RETURN_IF_ERROR(r.Finite("frame_codes.gap", &gap));
  if (gap < 0) return r.Invalid("frame_codes.gap", "negative gap cost");
  if (k > 0) {
    AffinityScoring(FrameCodeDistances(*centres), o->frame_code_gap_beta, scoring);
    scoring->gap = gap;
  }
  return absl::OkStatus();
}

}  // namespace

void MotionModel::ComputeScoring() {
  const int k = num_clusters();
  const int r = static_cast<int>(centres_.cols());
  Eigen::MatrixXd distance = Eigen::MatrixXd::Zero(k, k);
  for (int a = 0; a < k; ++a) {
    for (int b = a + 1; b < k; ++b) {
      double d2 = 0;
      for (int j = 0; j < r; ++j) {
        const double diff = centres_(a, j) - centres_(b, j);
        d2 += diff * diff;
      }
      distance(a, b) = distance(b, a) = std::sqrt(d2);
    }
  }
  stats_.mean_cluster_distance = AffinityScoring(distance, options_.gap_beta, &scoring_);
}

absl::Status MotionModel::TrainFrameCodebook(absl::Span<const Eigen::MatrixXd> histograms) {
  GALLOP_ASSIGN_OR_RETURN(const Eigen::MatrixXd points, StackRows(histograms));
  GALLOP_ASSIGN_OR_RETURN(KMeansResult codes,
                          KMeans(points, {},
                                 {options_.frame_codes, options_.kmeans_restarts,
                                  options_.kmeans_max_iterations, options_.seed}));
  // Number codes by first appearance among the rows, as the graph clusters are numbered.
  const Eigen::Index k = codes.centres.rows();
  std::vector<int> new_index(k, -1);
  int numbered = 0;
  for (int label : codes.labels) {
    if (new_index[label] < 0) new_index[label] = numbered++;
  }
  frame_centres_.resize(k, points.cols());
  for (Eigen::Index c = 0; c < k; ++c) frame_centres_.row(new_index[c]) = codes.centres.row(c);
  AffinityScoring(FrameCodeDistances(frame_centres_), options_.frame_code_gap_beta,
                  &frame_scoring_);
  return absl::OkStatus();
}

std::vector<int> MotionModel::FrameCodes(const Eigen::MatrixXd& histograms,
                                         double frame_rate) const {
  std::vector<int> codes;
  if (!has_frame_codes() || histograms.cols() != frame_centres_.cols()) return codes;
  const double step = options_.frame_code_step_seconds;
  if (step == 0) {
    codes.resize(histograms.rows());
    for (Eigen::Index r = 0; r < histograms.rows(); ++r) {
      codes[r] = NearestCentre(frame_centres_, histograms.row(r).transpose());
    }
    return codes;
  }
  if (!(frame_rate > 0) || !std::isfinite(frame_rate)) return codes;
  // Rows per code; below one row a row is repeated, at most 16 times (which bounds the sequence
  // whatever the step and rate). The position accumulates in rows, so the sampling of a clip at
  // twice the rate meets the same instants as its source's.
  const double rows_per_code = std::max(step * frame_rate, 1.0 / 16);
  const double rows = static_cast<double>(histograms.rows());
  for (double f = 0; f < rows; f += rows_per_code) {
    const Eigen::Index r = static_cast<Eigen::Index>(f);
    codes.push_back(NearestCentre(frame_centres_, histograms.row(r).transpose()));
  }
  return codes;
}

absl::StatusOr<MotionModel> MotionModel::Train(absl::Span<const Graph> graphs,
                                               const MotionModelOptions& options, GedCache* cache) {
  return Train(graphs, {}, options, cache);
}

absl::StatusOr<MotionModel> MotionModel::Train(absl::Span<const Graph> graphs,
                                               absl::Span<const Eigen::MatrixXd> histograms,
                                               const MotionModelOptions& options, GedCache* cache) {
  if (graphs.empty()) {
    return absl::InvalidArgumentError("motion model training set is empty: need >= 1 graph");
  }
  if (const std::string error = OptionsError(options); !error.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("motion model option ", error));
  }
  for (size_t i = 0; i < graphs.size(); ++i) {
    if (const std::string error = GraphError(graphs[i]); !error.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("training graph ", i, " ", error));
    }
  }
  if (cache != nullptr && cache->options() != options.ged) {
    return absl::InvalidArgumentError(
        "GedCache was built with GED options other than MotionModelOptions::ged");
  }
  std::unique_ptr<GedCache> local_cache;
  GedCache* ged = ChooseCache(cache, options.ged, local_cache);

  const int n = static_cast<int>(graphs.size());
  const bool with_kinds = options.ged.node_kind_cost;
  std::unordered_map<std::string, int> distinct_index;
  std::vector<int> distinct_of(n);
  std::vector<Graph> distinct;
  std::vector<double> multiplicity;
  for (int i = 0; i < n; ++i) {
    const auto [it, inserted] = distinct_index.emplace(CanonicalForm(graphs[i], with_kinds),
                                                       static_cast<int>(distinct.size()));
    if (inserted) {
      distinct.push_back(graphs[i]);
      multiplicity.push_back(0);
    }
    distinct_of[i] = it->second;
    multiplicity[it->second] += 1;
  }
  const int m = static_cast<int>(distinct.size());

  MotionModel model;
  model.options_ = options;
  TrainingStats& stats = model.stats_;
  stats.num_graphs = n;
  stats.num_distinct_graphs = m;

  // embedding(i, j) = d(distinct[i], P[j]).
  Eigen::MatrixXd embedding;
  if (!options.distinct_prototypes && n <= options.max_prototypes) {
    model.prototypes_.assign(graphs.begin(), graphs.end());
    const Eigen::MatrixXd between = ged->Matrix(distinct, distinct);
    embedding.resize(m, n);
    for (int j = 0; j < n; ++j) embedding.col(j) = between.col(distinct_of[j]);
  } else if (m <= options.max_prototypes) {
    model.prototypes_ = distinct;
    embedding = ged->Matrix(distinct, distinct);
  } else {
    stats.prototypes_capped = true;
    const int cap = options.max_prototypes;
    embedding.resize(m, cap);
    Eigen::VectorXd nearest = Eigen::VectorXd::Constant(m, std::numeric_limits<double>::infinity());
    // The selection needs m distances per prototype. Up to m = 2 cap the m (m - 1) / 2 pairs of
    // one symmetric matrix are no more work, and one parallel call balances far better than
    // `cap` sequential ones.
    const bool all_pairs = m <= 2 * cap;
    Eigen::MatrixXd between;
    if (all_pairs) between = ged->Matrix(distinct, distinct);
    int next = 0;
    int selected = 0;
    while (selected < cap) {
      model.prototypes_.push_back(distinct[next]);
      embedding.col(selected) =
          all_pairs ? between.col(next).eval()
                    : ged->Matrix(distinct, absl::MakeConstSpan(&distinct[next], 1)).col(0).eval();
      nearest = nearest.cwiseMin(embedding.col(selected));
      ++selected;
      next = 0;
      for (int i = 1; i < m; ++i) {
        if (nearest[i] > nearest[next]) next = i;
      }
      if (!(nearest[next] > 0)) break;  // every distinct graph is a prototype's isomorph
    }
    embedding.conservativeResize(m, selected);
    stats.prototype_radius = nearest.maxCoeff();
  }
  stats.num_prototypes = static_cast<int>(model.prototypes_.size());

  GALLOP_ASSIGN_OR_RETURN(
      model.pca_, FitPca(embedding, multiplicity, {options.pca_variance, options.pca_components}));
  stats.pca_components = model.pca_.components();
  stats.explained_variance = model.pca_.explained_variance();

  const int r = model.pca_.components();
  Eigen::MatrixXd projected(m, r);
  for (int i = 0; i < m; ++i) {
    projected.row(i) = model.pca_.Project(embedding.row(i).transpose()).transpose();
  }
  GALLOP_ASSIGN_OR_RETURN(KMeansResult clusters,
                          KMeans(projected, multiplicity,
                                 {options.num_clusters, options.kmeans_restarts,
                                  options.kmeans_max_iterations, options.seed}));
  const int k = clusters.k();

  // Number clusters by first appearance in the training order; clusters holding no training
  // graph keep their relative order at the end.
  std::vector<int> new_index(k, -1);
  int numbered = 0;
  for (int i = 0; i < n; ++i) {
    int& slot = new_index[clusters.labels[distinct_of[i]]];
    if (slot < 0) slot = numbered++;
  }
  for (int c = 0; c < k; ++c) {
    if (new_index[c] < 0) new_index[c] = numbered++;
  }
  model.centres_.resize(k, r);
  for (int c = 0; c < k; ++c) model.centres_.row(new_index[c]) = clusters.centres.row(c);

  // Labels go through NearestCluster, the path Label() takes, so the two always agree.
  std::vector<int> distinct_label(m);
  for (int i = 0; i < m; ++i) {
    distinct_label[i] = model.NearestCluster(projected.row(i).transpose());
  }
  model.training_labels_.resize(n);
  stats.cluster_sizes.assign(k, 0);
  for (int i = 0; i < n; ++i) {
    model.training_labels_[i] = distinct_label[distinct_of[i]];
    ++stats.cluster_sizes[model.training_labels_[i]];
  }

  stats.num_clusters_requested = options.num_clusters;
  stats.num_clusters = k;
  stats.num_distinct_points = clusters.num_distinct_points;
  stats.inertia = clusters.inertia;
  stats.best_restart = clusters.best_restart;
  stats.restart_inertia = std::move(clusters.restart_inertia);
  stats.iterations = std::move(clusters.iterations);
  model.ComputeScoring();
  if (options.frame_codes > 0) GALLOP_RETURN_IF_ERROR(model.TrainFrameCodebook(histograms));
  return model;
}

Eigen::VectorXd MotionModel::Embed(const Graph& g, GedCache* cache) const {
  std::unique_ptr<GedCache> local_cache;
  GedCache* ged = ChooseCache(cache, options_.ged, local_cache);
  // |P| rows, one column, so the distances are computed in parallel; d is symmetric.
  return ged->Matrix(prototypes_, absl::MakeConstSpan(&g, 1)).col(0);
}

int MotionModel::Label(const Graph& g, GedCache* cache) const {
  return NearestCluster(Project(Embed(g, cache)));
}

std::vector<int> MotionModel::Label(absl::Span<const Graph> graphs, GedCache* cache) const {
  std::vector<int> labels(graphs.size());
  if (graphs.empty()) return labels;
  std::unique_ptr<GedCache> local_cache;
  GedCache* ged = ChooseCache(cache, options_.ged, local_cache);
  std::unordered_map<std::string, int> distinct_index;
  std::vector<int> distinct_of(graphs.size());
  std::vector<Graph> distinct;
  for (size_t i = 0; i < graphs.size(); ++i) {
    const auto [it, inserted] = distinct_index.emplace(
        CanonicalForm(graphs[i], options_.ged.node_kind_cost), static_cast<int>(distinct.size()));
    if (inserted) distinct.push_back(graphs[i]);
    distinct_of[i] = it->second;
  }
  const Eigen::MatrixXd embedding = ged->Matrix(distinct, prototypes_);
  std::vector<int> distinct_label(distinct.size());
  for (size_t i = 0; i < distinct.size(); ++i) {
    distinct_label[i] = NearestCluster(Project(embedding.row(i).transpose()));
  }
  for (size_t i = 0; i < graphs.size(); ++i) labels[i] = distinct_label[distinct_of[i]];
  return labels;
}

std::string MotionModel::Serialize() const {
  BlobWriter w;
  w.Bytes(kMagic);
  w.U32(kFormatVersion);
  WriteOptions(options_, w);
  w.Count(prototypes_.size());
  for (const Graph& g : prototypes_) WriteGraph(g, w);
  const int d = pca_.dimension();
  const int r = pca_.components();
  w.Count(d);
  w.Count(r);
  for (int i = 0; i < d; ++i) w.F64(pca_.mean[i]);
  for (int i = 0; i < d; ++i) w.F64(pca_.eigenvalues[i]);
  for (int j = 0; j < r; ++j) {  // basis: column-major, d entries per component
    for (int i = 0; i < d; ++i) w.F64(pca_.basis(i, j));
  }
  const int k = num_clusters();
  w.Count(k);
  for (int c = 0; c < k; ++c) {  // centres: row-major, r entries per cluster
    for (int j = 0; j < r; ++j) w.F64(centres_(c, j));
  }
  for (int a = 0; a < k; ++a) {  // substitution: row-major K x K
    for (int b = 0; b < k; ++b) w.F64(scoring_.substitution(a, b));
  }
  w.F64(scoring_.gap);
  w.Count(training_labels_.size());
  for (int label : training_labels_) w.I32(label);
  WriteStats(stats_, w);
  w.I32(options_.frame_codes);
  w.F64(options_.frame_code_gap_beta);
  w.F64(options_.frame_code_step_seconds);
  WriteFrameCodebook(frame_centres_, frame_scoring_, w);
  w.U32(Crc32(w.data()));
  return w.Take();
}

absl::StatusOr<MotionModel> MotionModel::Deserialize(std::string_view blob) {
  BlobReader r(blob);
  std::string_view magic;
  GALLOP_RETURN_IF_ERROR(r.Bytes("magic", kMagic.size(), &magic));
  if (magic != kMagic) return r.Invalid("magic", "not a Gallop motion model (expected GLPMODEL)");
  uint32_t version = 0;
  GALLOP_RETURN_IF_ERROR(r.U32("version", &version));
  if (version < 1 || version > kFormatVersion) {
    return absl::DataLossError(absl::StrCat("model blob field version: format version ", version,
                                            " is not supported (this build reads 1 to ",
                                            kFormatVersion, ")"));
  }

  MotionModel model;
  GALLOP_RETURN_IF_ERROR(ReadOptions(r, &model.options_));

  size_t num_prototypes = 0;
  // A graph takes at least its two 4-byte counts.
  GALLOP_RETURN_IF_ERROR(r.Count("prototypes", 8, &num_prototypes));
  if (num_prototypes == 0) return r.Invalid("prototypes", "the model has no prototypes");
  model.prototypes_.resize(num_prototypes);
  for (size_t p = 0; p < num_prototypes; ++p) {
    GALLOP_RETURN_IF_ERROR(
        ReadGraph(r, absl::StrCat("prototypes[", p, "]"), &model.prototypes_[p]));
  }

  size_t d = 0;
  size_t rank = 0;
  GALLOP_RETURN_IF_ERROR(r.Count("pca.dimension", 16, &d));
  if (d != num_prototypes) {
    return r.Invalid("pca.dimension", absl::StrCat(d, " for ", num_prototypes, " prototypes"));
  }
  GALLOP_RETURN_IF_ERROR(r.Count("pca.components", 8 * d, &rank));
  if (rank < 1 || rank > d) {
    return r.Invalid("pca.components", absl::StrCat(rank, ", expected 1 to ", d));
  }
  PcaProjection& pca = model.pca_;
  pca.mean.resize(d);
  pca.eigenvalues.resize(d);
  pca.basis.resize(d, rank);
  GALLOP_RETURN_IF_ERROR(r.FiniteVector("pca.mean", d, pca.mean.data()));
  GALLOP_RETURN_IF_ERROR(r.FiniteVector("pca.eigenvalues", d, pca.eigenvalues.data()));
  if ((pca.eigenvalues.array() < 0).any()) return r.Invalid("pca.eigenvalues", "negative value");
  GALLOP_RETURN_IF_ERROR(r.FiniteVector("pca.basis", d * rank, pca.basis.data()));

  size_t k = 0;
  GALLOP_RETURN_IF_ERROR(r.Count("centres", 8 * rank, &k));
  if (k < 1 || k > static_cast<size_t>(model.options_.num_clusters)) {
    return r.Invalid("centres",
                     absl::StrCat(k, " clusters, expected 1 to ", model.options_.num_clusters));
  }
  // The count above only covers the k x rank centres; the k x k substitution matrix after them
  // must fit too before it is allocated (k <= 2^32 and rank <= 2^32, so k + rank cannot wrap).
  if (k + rank > r.remaining() / 8 / k) {
    return r.Invalid(
        "centres",
        absl::StrCat(k, " clusters need ", k, " x ", rank, " centres and a ", k, " x ", k,
                     " substitution matrix, more than the ", r.remaining(), " bytes left"));
  }
  model.centres_.resize(k, rank);
  for (size_t c = 0; c < k; ++c) {
    for (size_t j = 0; j < rank; ++j)
      GALLOP_RETURN_IF_ERROR(r.Finite("centres", &model.centres_(c, j)));
  }
  model.scoring_.substitution.resize(k, k);
  for (size_t a = 0; a < k; ++a) {
    for (size_t b = 0; b < k; ++b) {
      GALLOP_RETURN_IF_ERROR(r.Finite("scoring.substitution", &model.scoring_.substitution(a, b)));
    }
  }
  if (!(model.scoring_.substitution == model.scoring_.substitution.transpose())) {
    return r.Invalid("scoring.substitution", "matrix is not symmetric");
  }
  GALLOP_RETURN_IF_ERROR(r.Finite("scoring.gap", &model.scoring_.gap));
  if (model.scoring_.gap < 0) return r.Invalid("scoring.gap", "negative gap cost");

  size_t n = 0;
  GALLOP_RETURN_IF_ERROR(r.Count("training_labels", 4, &n));
  if (n == 0) return r.Invalid("training_labels", "no training graphs");
  model.training_labels_.resize(n);
  for (int& label : model.training_labels_) {
    GALLOP_RETURN_IF_ERROR(r.I32("training_labels", &label));
    if (label < 0 || label >= static_cast<int>(k)) {
      return r.Invalid("training_labels", absl::StrCat("label ", label, " of ", k, " clusters"));
    }
  }

  TrainingStats& stats = model.stats_;
  GALLOP_RETURN_IF_ERROR(ReadStats(r, &stats));
  if (stats.num_graphs != static_cast<int>(n) ||
      stats.num_prototypes != static_cast<int>(num_prototypes) ||
      stats.pca_components != static_cast<int>(rank) || stats.num_clusters != static_cast<int>(k) ||
      stats.cluster_sizes.size() != k) {
    return r.Invalid(
        "stats", absl::StrCat("counts (graphs ", stats.num_graphs, ", prototypes ",
                              stats.num_prototypes, ", components ", stats.pca_components,
                              ", clusters ", stats.num_clusters, ") disagree with the model (", n,
                              ", ", num_prototypes, ", ", rank, ", ", k, ")"));
  }
  if (version >= 2) {
    GALLOP_RETURN_IF_ERROR(
        ReadFrameCodebook(r, &model.options_, &model.frame_centres_, &model.frame_scoring_));
  }

  const size_t checked = r.offset();
  uint32_t stored_crc = 0;
  GALLOP_RETURN_IF_ERROR(r.U32("checksum", &stored_crc));
  const uint32_t crc = Crc32(blob.substr(0, checked));
  if (crc != stored_crc) {
    return absl::DataLossError(absl::StrCat("model blob field checksum: stored CRC-32 ",
                                            absl::Hex(stored_crc), ", computed ", absl::Hex(crc)));
  }
  if (r.remaining() != 0) {
    return absl::DataLossError(
        absl::StrCat("model blob has ", r.remaining(), " bytes after the checksum"));
  }
  return model;
}

absl::StatusOr<PairwiseLabels> LabelPair(absl::Span<const Graph> a, absl::Span<const Graph> b,
                                         const MotionModelOptions& options, GedCache* cache,
                                         absl::Span<const Eigen::MatrixXd> histograms) {
  std::vector<Graph> both(a.begin(), a.end());
  both.insert(both.end(), b.begin(), b.end());
  if (both.empty()) return absl::InvalidArgumentError("LabelPair got two empty graph sequences");
  MotionModelOptions pair_options = options;
  pair_options.max_prototypes = std::max(options.max_prototypes, static_cast<int>(both.size()));
  GALLOP_ASSIGN_OR_RETURN(MotionModel model,
                          MotionModel::Train(both, histograms, pair_options, cache));
  // Training labels are what Label() returns for these graphs, without recomputing distances.
  const std::vector<int>& labels = model.training_labels();
  PairwiseLabels result;
  result.a.assign(labels.begin(), labels.begin() + a.size());
  result.b.assign(labels.begin() + a.size(), labels.end());
  result.scoring = model.scoring();
  result.model = std::make_shared<const MotionModel>(std::move(model));
  return result;
}

}  // namespace gallop
