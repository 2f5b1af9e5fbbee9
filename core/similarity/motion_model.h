// The cluster model of key-frame graphs (docs/method.md#cluster-model, thesis section 5.4.1):
// graphs are embedded as their edit distances to a prototype set P (Riesen & Bunke 2009), reduced
// by PCA and clustered by K-means; a graph's label is its nearest centre, and the centres give the
// Smith-Waterman scoring (affinity theta_kl = mean(D) - D_kl, gap beta * mean(D)). Training costs
// O(m |P|) graph edit distances for m distinct graphs (cached by canonical form), plus
// O(m |P|^2 + |P|^3) for PCA; labelling a graph costs |P| distances and O(|P| r + K r).
#ifndef GALLOP_CORE_SIMILARITY_MOTION_MODEL_H_
#define GALLOP_CORE_SIMILARITY_MOTION_MODEL_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/graph.h"
#include "core/similarity/alignment.h"
#include "core/similarity/graph_edit_distance.h"
#include "core/similarity/kmeans.h"
#include "core/similarity/pca.h"

namespace gallop {

struct MotionModelOptions {
  // Number of clusters K >= 1, i.e. the label alphabet size. Default 8 (thesis: 5-8). Clamped to
  // the number of distinct embedded training graphs (TrainingStats::num_clusters says how many
  // were used).
  int num_clusters = 8;
  // Fraction of the embedding variance, in (0, 1], the PCA components must explain when
  // pca_components is 0. Default 0.95 (thesis). Higher keeps more dimensions.
  double pca_variance = 0.95;
  // Fixed number of PCA components r >= 0; 0 = choose r by pca_variance. Clamped to |P|.
  // Default 0.
  int pca_components = 0;
  // Largest prototype set |P| >= 1. When the training set has more distinct graphs, P is a
  // k-centres (farthest-point) selection of this many; otherwise P is all of them. Each new graph
  // then costs |P| edit distances to label. Default 200.
  int max_prototypes = 200;
  // Independent k-means++ seedings >= 1; the lowest inertia wins (ties: lower restart). Default 10.
  int kmeans_restarts = 10;
  // Lloyd iterations per restart >= 1 (stops earlier on convergence). Default 100.
  int kmeans_max_iterations = 100;
  // Seed of the k-means generators. Default 1234; the same seed and graphs give the same model.
  uint64_t seed = 1234;
  // Gap cost factor beta >= 0: the alignment gap is beta * mean(D). Default 1/6 (thesis).
  double gap_beta = 1.0 / 6;
  // When true (default), P holds each graph once up to isomorphism. When false and the training
  // set has at most max_prototypes graphs, P is every training graph in input order, duplicates
  // included: the thesis' literal embedding V_i = (d(g_i, g_1), ..., d(g_i, g_n)), in which a
  // recurring graph weighs more in the PCA.
  bool distinct_prototypes = true;
  // Graph edit distance used for the embedding (costs, exact/beam). Node kinds count in the
  // isomorphism test exactly when ged.node_kind_cost is set.
  GedOptions ged;
  // Size >= 0 of the frame codebook (docs/method.md#frame-codes): K-means centres (same seed,
  // restarts and iterations as the graph clusters) over the per-frame strain-histogram rows of
  // the training animations, so each animation's frames become a code sequence aligned by
  // Smith-Waterman. 0 (default) = no codebook, the thesis' model. Clamped to the distinct rows.
  int frame_codes = 0;
  // Gap cost factor >= 0 of the frame-code alignment: each unmatched code costs this times the
  // mean centre distance. Default 0.08, as GraphsMethod's gap_beta.
  double frame_code_gap_beta = 0.08;
  // Seconds >= 0 between two codes of a sequence: the codes of rows 0, s r, 2 s r, ... (rounded
  // down; s = this, r = the animation's frame rate), so a clip played at another rate, with its
  // rate known, gives the sequence of its source. 0 (default) = one code per row.
  double frame_code_step_seconds = 0;

  bool operator==(const MotionModelOptions&) const = default;
};

// What Train did, as data (faiss ClusteringIterationStats in spirit). Stored in the model blob.
struct TrainingStats {
  // Training graphs given, and distinct ones up to isomorphism (CanonicalForm).
  int num_graphs = 0;
  int num_distinct_graphs = 0;
  // |P|, and whether the k-centres selection ran because the distinct graphs exceeded the cap.
  int num_prototypes = 0;
  bool prototypes_capped = false;
  // Largest edit distance of a distinct training graph to its nearest prototype (0 if not
  // capped): how well P covers the training set.
  double prototype_radius = 0;
  // PCA components r and the fraction of the embedding variance they explain.
  int pca_components = 0;
  double explained_variance = 0;
  // K asked for, K used (<= distinct embedded graphs), and that distinct count.
  int num_clusters_requested = 0;
  int num_clusters = 0;
  int num_distinct_points = 0;
  // K-means: final inertia (sum over training graphs of the squared distance to the centre, in
  // PCA units), the restart it came from, each restart's inertia, every assignment step.
  double inertia = 0;
  int best_restart = 0;
  std::vector<double> restart_inertia;
  std::vector<KMeansIterationStats> iterations;
  // Training graphs per cluster (K entries).
  std::vector<int> cluster_sizes;
  // mean(D) over all K^2 centre distances, in PCA units.
  double mean_cluster_distance = 0;
  bool operator==(const TrainingStats&) const = default;
};

// A trained model: prototypes, PCA projection, centres and the alignment scoring derived from
// them. Immutable after Train/Deserialize; const methods are thread-safe (GedCache is).
class MotionModel {
 public:
  // Version written by Serialize; Deserialize reads versions 1..kFormatVersion.
  // Version 2 appended the frame codebook; a version-1 blob reads as a model without one.
  static constexpr uint32_t kFormatVersion = 2;

  // Fits P, the PCA and K-means on `graphs` (key-frame graphs, any order; duplicates weigh as
  // often as they occur). Clusters are numbered by first appearance: label 0 is the cluster of
  // graphs[0], and so on; clusters no training graph falls in come last. `cache` is optional and
  // borrowed for the call; it may be shared with Label and across models, and must have been
  // built with options.ged.
  // Errors: INVALID_ARGUMENT for an empty graph set, a malformed graph (kinds/sizes length,
  // edges not sorted/unique/u < v < num_nodes), options outside their documented ranges, or a
  // cache built with other GED options.
  static absl::StatusOr<MotionModel> Train(absl::Span<const Graph> graphs,
                                           const MotionModelOptions& options = {},
                                           GedCache* cache = nullptr);
  // The same, and when options.frame_codes > 0 the frame codebook over every row of
  // `histograms` (one matrix per training animation, frames x bins, as
  // ComputeStrainHistograms returns; animations without rows may be 0 x 0). Additional errors:
  // INVALID_ARGUMENT when frame_codes > 0 and there is no row, the matrices' bin counts differ,
  // or an entry is not finite (naming the animation).
  static absl::StatusOr<MotionModel> Train(absl::Span<const Graph> graphs,
                                           absl::Span<const Eigen::MatrixXd> histograms,
                                           const MotionModelOptions& options,
                                           GedCache* cache = nullptr);

  // Label in [0, num_clusters()) of a well-formed graph: embed against P, project, nearest centre
  // (ties: lowest index). No refit. `cache` is used when it was built with this model's GED
  // options and ignored otherwise, so it can never change a label; it speeds up repeated graphs.
  int Label(const Graph& g, GedCache* cache = nullptr) const;
  // Labels of many graphs, computing each distinct graph's distances once (in parallel).
  std::vector<int> Label(absl::Span<const Graph> graphs, GedCache* cache = nullptr) const;

  // The embedding of `g`: its |P| edit distances to the prototypes, in prototype order.
  Eigen::VectorXd Embed(const Graph& g, GedCache* cache = nullptr) const;
  // The PCA coordinates (r entries) of an embedding (|P| entries).
  Eigen::VectorXd Project(const Eigen::VectorXd& embedding) const {
    return pca_.Project(embedding);
  }
  // Nearest centre of PCA coordinates (r entries); ties go to the lowest index.
  int NearestCluster(const Eigen::VectorXd& projected) const {
    return NearestCentre(centres_, projected);
  }

  // Substitution matrix theta (K x K, symmetric, theta_kk = mean(D) the row maximum) and gap
  // beta * mean(D) for AlignSmithWaterman. With K = 1 both are 0 and every alignment scores 0.
  const ScoringScheme& scoring() const { return scoring_; }
  int num_clusters() const { return static_cast<int>(centres_.rows()); }
  const std::vector<Graph>& prototypes() const { return prototypes_; }
  const PcaProjection& pca() const { return pca_; }
  // K x r, one centre per row, in PCA coordinates.
  const Eigen::MatrixXd& centres() const { return centres_; }
  // Label of each training graph, in training order (equal to Label() of that graph).
  const std::vector<int>& training_labels() const { return training_labels_; }
  const MotionModelOptions& options() const { return options_; }
  const TrainingStats& stats() const { return stats_; }

  // Whether the model has a frame codebook (trained with frame_codes > 0).
  bool has_frame_codes() const { return frame_centres_.rows() > 0; }
  // The code sequence of `histograms` (frames x bins) of an animation at `frame_rate` (> 0, in
  // frames per second): the nearest codebook centre (Euclidean, ties to the lowest index) of
  // each row, or of the row at every frame_code_step_seconds (a row is repeated at most 16
  // times when the step is shorter than a frame). Empty without a codebook, when the
  // bin count is not the codebook's, or (with a step) for a frame rate that is not > 0.
  // O(rows x codes x bins).
  std::vector<int> FrameCodes(const Eigen::MatrixXd& histograms, double frame_rate) const;
  // Codes x bins, one centre per row (0 x 0 without a codebook); code c is the centre of the
  // c-th distinct training row to fall in a new cluster (numbered by first appearance).
  const Eigen::MatrixXd& frame_centres() const { return frame_centres_; }
  // Substitution mean(D) - D_kl over the centres' L1 distances D and gap
  // frame_code_gap_beta * mean(D), as scoring() is for the graph clusters: the diagonal is each
  // row's maximum, so rho over codes has the properties it has over graph labels, and the mean
  // entry is 0, so unrelated frames score below 0 on average and the alignment stays local.
  const ScoringScheme& frame_scoring() const { return frame_scoring_; }

  // A platform-independent blob of everything above (format version kFormatVersion): explicit
  // little-endian integers and IEEE-754 doubles, ending in a CRC-32. Deserialize(Serialize())
  // gives a model whose Serialize() is byte-identical and whose labels are equal.
  std::string Serialize() const;
  // Errors: DATA_LOSS naming the field for a bad magic, an unsupported format version (with the
  // version found), a truncated or over-long blob, an out-of-range or inconsistent value, or a
  // checksum mismatch.
  static absl::StatusOr<MotionModel> Deserialize(std::string_view blob);

 private:
  MotionModel() = default;
  // Cluster distance matrix -> theta and gap; fills stats_.mean_cluster_distance.
  void ComputeScoring();
  // K-means over every histogram row -> frame_centres_ and frame_scoring_ (Train's errors).
  absl::Status TrainFrameCodebook(absl::Span<const Eigen::MatrixXd> histograms);

  MotionModelOptions options_;
  std::vector<Graph> prototypes_;
  PcaProjection pca_;
  Eigen::MatrixXd centres_;
  ScoringScheme scoring_;
  std::vector<int> training_labels_;
  TrainingStats stats_;
  Eigen::MatrixXd frame_centres_;
  ScoringScheme frame_scoring_;
};

// Labels of two graph sequences under the thesis' pairwise protocol: a model trained on a and b
// together (their order: a then b), P uncapped (every distinct graph of the two), then each
// sequence labelled. Equal sequences get equal labels.
struct PairwiseLabels {
  std::vector<int> a, b;
  ScoringScheme scoring;
  // The model of the pair, for its frame codebook (HistogramChannel).
  std::shared_ptr<const MotionModel> model;
};

// With options.frame_codes > 0 the pair's frame codebook is trained on `histograms` (the two
// animations' strain histograms). Errors: as MotionModel::Train (INVALID_ARGUMENT when a and b
// are both empty).
absl::StatusOr<PairwiseLabels> LabelPair(absl::Span<const Graph> a, absl::Span<const Graph> b,
                                         const MotionModelOptions& options = {},
                                         GedCache* cache = nullptr,
                                         absl::Span<const Eigen::MatrixXd> histograms = {});

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_MOTION_MODEL_H_
