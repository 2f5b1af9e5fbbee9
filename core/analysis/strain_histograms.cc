#include "core/analysis/strain_histograms.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/analysis/mesh_coarsening.h"
#include "core/analysis/strain.h"
#include "core/method_options.h"
#include "core/option_table.h"

namespace gallop {

absl::Status ValidateStrainHistogramOptions(const StrainHistogramOptions& options) {
  MethodOptions method;
  method.analysis.histograms = options;
  if (const std::string error = OptionGroupError(method, OptionGroup::kHistograms);
      !error.empty()) {
    return absl::InvalidArgumentError(error);
  }
  return absl::OkStatus();
}

int HistogramBin(float s_hat, int bins) {
  // s_hat is in [0, 1] (ComputeStrain guarantees it); the comparisons, written so that NaN fails
  // them, keep the index in range whatever the float holds: a rounding to 1 goes to the last bin.
  const float scaled = s_hat * static_cast<float>(bins);
  if (!(scaled >= 1)) return 0;
  if (!(scaled < static_cast<float>(bins))) return bins - 1;
  return static_cast<int>(scaled);
}

int FirstHistogramFrame(int num_frames, double lag_frames) {
  // A frame p < lag would be compared against frame 0, a shorter lag than the others get: its
  // strains are smaller, and in a clip cut from a longer one they differ from the longer one's.
  const double first = std::ceil(std::max(1.0, lag_frames));
  return static_cast<int>(std::min(first, static_cast<double>(std::max(1, num_frames - 1))));
}

namespace {

// Each triangle's share of frame p's surface area; every triangle 1/N when the frame has no area.
void AreaShares(const DeformingMesh& mesh, int p, std::vector<double>* share) {
  const Eigen::Map<const PositionMatrix> x = mesh.frame(p);
  const TriangleMatrix& t = mesh.triangles();
  double total = 0;
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    const Eigen::Vector3d a = x.row(t(i, 0)).cast<double>().transpose();
    const Eigen::Vector3d ab = x.row(t(i, 1)).cast<double>().transpose() - a;
    const Eigen::Vector3d ac = x.row(t(i, 2)).cast<double>().transpose() - a;
    (*share)[i] = ab.cross(ac).norm();
    total += (*share)[i];
  }
  if (!(total > 0) || !std::isfinite(total)) {
    std::fill(share->begin(), share->end(), 1.0 / static_cast<double>(t.rows()));
    return;
  }
  for (double& s : *share) s /= total;
}

}  // namespace

absl::StatusOr<Eigen::MatrixXd> ComputeStrainHistograms(const DeformingMesh& mesh,
                                                        double frame_rate,
                                                        const StrainHistogramOptions& options) {
  if (absl::Status s = ValidateStrainHistogramOptions(options); !s.ok()) return s;
  if (!(frame_rate > 0) || !std::isfinite(frame_rate)) {
    return absl::InvalidArgumentError(absl::StrCat("frame_rate = ", frame_rate, ", expected > 0"));
  }
  StrainOptions strain;
  strain.reference = ReferencePose::kPrevious;
  strain.surface_smoothing_iterations = options.surface_smoothing_iterations;
  strain.surface_smoothing_edge = options.surface_smoothing_edge;
  strain.noise_sigma_factor = options.noise_sigma_factor;
  strain.fixed_sigma = options.sigma;
  if (options.lag_seconds > 0)
    strain.previous_lag = std::max(1.0, options.lag_seconds * frame_rate);
  const std::optional<DeformingMesh> coarse = CoarsenedMesh(mesh, options.coarsen_edge);
  const DeformingMesh& analysed = coarse ? *coarse : mesh;
  const StrainField field = ComputeStrain(analysed, strain);
  const int m = static_cast<int>(field.normalized.rows());
  const int n = static_cast<int>(field.normalized.cols());
  const int bins = options.bins;
  const int first = FirstHistogramFrame(m, strain.previous_lag);
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(std::max(0, m - first), bins);
  if (n == 0) return h;
  std::vector<double> share(static_cast<size_t>(n), 1.0 / n);
  for (int p = first; p < m; ++p) {
    if (options.area_weighted) AreaShares(analysed, p, &share);
    const float* row = field.normalized.data() + static_cast<Eigen::Index>(p) * n;
    for (int i = 0; i < n; ++i) h(p - first, HistogramBin(row[i], bins)) += share[i];
  }
  return h;
}

HistogramMatcher::HistogramMatcher(const Eigen::MatrixXd& query)
    : rows_(query.rows()), bins_(query.cols()), query_(static_cast<size_t>(query.size())) {
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      query_.data(), rows_, bins_) = query;
  if (rows_ > 0) {
    query_lower_.resize(static_cast<size_t>(bins_));
    query_upper_.resize(static_cast<size_t>(bins_));
    for (Eigen::Index b = 0; b < bins_; ++b) {
      query_lower_[static_cast<size_t>(b)] = query.col(b).minCoeff();
      query_upper_[static_cast<size_t>(b)] = query.col(b).maxCoeff();
    }
  }
}

// Why AffinityBound and the envelope's early stop are admissible. Let P be the path the DTW
// reports, with query rows i = 0 .. n - 1 and candidate rows j = 0 .. m - 1. P starts in row 0 and
// ends in row n - 1, and each step goes to the next row, the next column or both, so P holds one
// cell entering each row (n cells) plus one per horizontal step, h <= m - 1 of them (every
// horizontal step takes a column): L = n + h cells. A cell (i, j) costs |q_i - c_j|_1 >= e_i =
// EnvelopeDistance(q_i), since c_j lies inside the envelope, so P's total cost is at least
// S + h e_min (S = sum_i e_i, e_min = min_i e_i) and its mean at least (S + h e_min) / (n + h);
// that moves from S / n towards e_min <= S / n as h grows, so it is smallest at h = m - 1:
// mean >= (S + (m - 1) e_min) / (n + m - 1), and the affinity 1 - mean / 2 is at most one minus
// half of it. During the DTW, at the end of row i P's prefix ends in a cell of row i whose
// accumulated cost is at least that row's minimum r_i, and its cells below row i are at least one
// per row, so its total is at least r_i + sum_{i' > i} e_i' and its mean at least that over the
// longest path n + m - 1. The two sides round differently (the DTW adds along the path, the bound
// per row), so the bound gives up a relative 1e-9, far above either's rounding and far below any
// difference that matters.
constexpr double kBoundMargin = 1 - 1e-9;

void HistogramMatcher::FillFloors(const HistogramEnvelope& envelope) {
  floor_.resize(static_cast<size_t>(rows_));
  for (Eigen::Index i = 0; i < rows_; ++i) {
    floor_[static_cast<size_t>(i)] = EnvelopeDistance(query_.data() + i * bins_, envelope);
  }
}

double HistogramMatcher::AffinityBound(const HistogramEnvelope& envelope) {
  const Eigen::Index n = rows_;
  const Eigen::Index m = envelope.rows;
  if (n == 0 || m == 0 || envelope.bins != bins_) return 0;  // MeanCost's 2: affinity 0
  FillFloors(envelope);
  double sum = 0;
  double least = std::numeric_limits<double>::infinity();
  for (const double e : floor_) {
    sum += e;
    least = std::min(least, e);
  }
  const double mean =
      (sum + static_cast<double>(m - 1) * least) / static_cast<double>(n + m - 1) * kBoundMargin;
  if (!(mean >= 0)) return 1;  // a NaN somewhere: no bound
  return std::clamp(1 - mean / 2, 0.0, 1.0);
}

double HistogramMatcher::CoarseAffinityBound(const HistogramEnvelope& envelope) const {
  const Eigen::Index n = rows_;
  const Eigen::Index m = envelope.rows;
  if (n == 0 || m == 0 || envelope.bins != bins_) return 0;
  // Each term is at most the same bin's term of EnvelopeDistance for every query row (the row's
  // share lies in the query's range), added in the same order: g <= e_i for every i, so the mean
  // bound above is at least g.
  double g = 0;
  for (Eigen::Index b = 0; b < bins_; ++b) {
    const double lower = envelope.lower(b);
    const double upper = envelope.upper(b);
    const double q_lower = query_lower_[static_cast<size_t>(b)];
    const double q_upper = query_upper_[static_cast<size_t>(b)];
    g += q_upper < lower ? lower - q_upper : (q_lower > upper ? q_lower - upper : 0.0);
  }
  const double mean = g * kBoundMargin;
  if (!(mean >= 0)) return 1;  // a NaN somewhere: no bound
  return std::clamp(1 - mean / 2, 0.0, 1.0);
}

std::optional<double> HistogramMatcher::MeanCost(const Eigen::MatrixXd& c, double at_least,
                                                 const HistogramEnvelope* envelope) {
  const Eigen::Index n = rows_;
  const Eigen::Index m = c.rows();
  if (n == 0 || m == 0 || c.cols() != bins_) return 2.0;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // rest[i]: a lower bound of the cost P adds below row i (see above); null without an envelope.
  const double* rest = nullptr;
  if (at_least > 0 && envelope != nullptr && envelope->rows == m && envelope->bins == bins_) {
    FillFloors(*envelope);
    double below = 0;
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      const double e = floor_[static_cast<size_t>(i)];
      floor_[static_cast<size_t>(i)] = below * kBoundMargin;
      below += e;
    }
    if (below >= 0) rest = floor_.data();  // not when a NaN got in
  }
  for (int r = 0; r < 2; ++r) {
    cost_[r].resize(static_cast<size_t>(m));
    length_[r].resize(static_cast<size_t>(m));
  }
  distance_.resize(static_cast<size_t>(m));
  const Eigen::Index bins = bins_;
  const double longest_path = static_cast<double>(n + m - 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    // The L1 distances of query row i to every candidate row, bin by bin down the candidate's
    // contiguous columns: each sum still adds its bins in order 0, 1, ..., as a sum over one
    // row would (so the costs are the same to the last bit), but the additions of different
    // candidate rows are independent and vectorise; blocks of kBlock candidate rows keep their
    // sums in registers across the bins.
    double* distance = distance_.data();
    const double* q = query_.data() + i * bins;
    constexpr Eigen::Index kBlock = 8;
    Eigen::Index j = 0;
    for (; j + kBlock <= m; j += kBlock) {
      double sum[kBlock];
      for (Eigen::Index k = 0; k < kBlock; ++k) sum[k] = std::abs(q[0] - c.data()[j + k]);
      for (Eigen::Index b = 1; b < bins; ++b) {
        const double* column = c.data() + b * m + j;
        for (Eigen::Index k = 0; k < kBlock; ++k) sum[k] += std::abs(q[b] - column[k]);
      }
      for (Eigen::Index k = 0; k < kBlock; ++k) distance[j + k] = sum[k];
    }
    for (; j < m; ++j) {
      double sum = std::abs(q[0] - c.data()[j]);
      for (Eigen::Index b = 1; b < bins; ++b) sum += std::abs(q[b] - c.data()[b * m + j]);
      distance[j] = sum;
    }
    double* cost = cost_[i % 2].data();
    int* length = length_[i % 2].data();
    const double* up_cost = cost_[(i + 1) % 2].data();
    const int* up_length = length_[(i + 1) % 2].data();
    double row_min = kInf;
    if (i == 0) {
      for (Eigen::Index j = 0; j < m; ++j) {
        cost[j] = distance[j];  // a path may start in any column of the first row
        length[j] = 1;
        row_min = std::min(row_min, cost[j]);
      }
    } else {
      cost[0] = distance[0] + up_cost[0];  // only from above
      length[0] = up_length[0] + 1;
      row_min = cost[0];
      for (Eigen::Index j = 1; j < m; ++j) {
        const double up = up_cost[j];
        const double diag = up_cost[j - 1];
        const double left = cost[j - 1];
        // AccumulateDtw's value and TraceWarpingPath's choice (diagonal, then up, then left),
        // as selects rather than branches: the choice follows the data and would mispredict.
        cost[j] = distance[j] + std::min(up, std::min(diag, left));
        const bool from_diag = diag <= up && diag <= left;
        const int up_or_left = up <= left ? up_length[j] : length[j - 1];
        length[j] = (from_diag ? up_length[j - 1] : up_or_left) + 1;
        row_min = std::min(row_min, cost[j]);
      }
    }
    // Every path crosses each row and costs only grow: the cheapest cell bounds the final cost.
    const double reached = rest != nullptr ? row_min + rest[i] : row_min;
    if (at_least > 0 && 1 + -(reached / longest_path) / 2 < at_least) return std::nullopt;
  }
  // The first minimum of the last row, as minCoeff picks it.
  const double* last = cost_[(n - 1) % 2].data();
  Eigen::Index end = 0;
  for (Eigen::Index j = 1; j < m; ++j) {
    if (last[j] < last[end]) end = j;
  }
  return last[end] / static_cast<double>(length_[(n - 1) % 2][end]);
}

double HistogramMatcher::Similarity(const Eigen::MatrixXd& c) { return -*MeanCost(c, 0, nullptr); }

std::optional<double> HistogramMatcher::Affinity(const Eigen::MatrixXd& c, double at_least,
                                                 const HistogramEnvelope* envelope) {
  const std::optional<double> cost = MeanCost(c, at_least, envelope);
  if (!cost) return std::nullopt;
  return 1 + -*cost / 2;
}

double HistogramSimilarity(const Eigen::MatrixXd& q, const Eigen::MatrixXd& c) {
  return HistogramMatcher(q).Similarity(c);
}

double HistogramAffinity(const Eigen::MatrixXd& q, const Eigen::MatrixXd& c) {
  return 1 + HistogramSimilarity(q, c) / 2;
}

}  // namespace gallop
