#include "core/analysis/strain_histograms.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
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
  const StrainField field = ComputeStrain(mesh, strain);
  const int m = static_cast<int>(field.normalized.rows());
  const int n = static_cast<int>(field.normalized.cols());
  const int bins = options.bins;
  const int first = FirstHistogramFrame(m, strain.previous_lag);
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(std::max(0, m - first), bins);
  if (n == 0) return h;
  const double share = 1.0 / n;
  for (int p = first; p < m; ++p) {
    const float* row = field.normalized.data() + static_cast<Eigen::Index>(p) * n;
    for (int i = 0; i < n; ++i) h(p - first, HistogramBin(row[i], bins)) += share;
  }
  return h;
}

HistogramMatcher::HistogramMatcher(const Eigen::MatrixXd& query)
    : rows_(query.rows()), bins_(query.cols()), query_(static_cast<size_t>(query.size())) {
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      query_.data(), rows_, bins_) = query;
}

std::optional<double> HistogramMatcher::MeanCost(const Eigen::MatrixXd& c, double at_least) {
  const Eigen::Index n = rows_;
  const Eigen::Index m = c.rows();
  if (n == 0 || m == 0 || c.cols() != bins_) return 2.0;
  constexpr double kInf = std::numeric_limits<double>::infinity();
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
    if (at_least > 0 && 1 + -(row_min / longest_path) / 2 < at_least) return std::nullopt;
  }
  // The first minimum of the last row, as minCoeff picks it.
  const double* last = cost_[(n - 1) % 2].data();
  Eigen::Index end = 0;
  for (Eigen::Index j = 1; j < m; ++j) {
    if (last[j] < last[end]) end = j;
  }
  return last[end] / static_cast<double>(length_[(n - 1) % 2][end]);
}

double HistogramMatcher::Similarity(const Eigen::MatrixXd& c) { return -*MeanCost(c, 0); }

std::optional<double> HistogramMatcher::Affinity(const Eigen::MatrixXd& c, double at_least) {
  const std::optional<double> cost = MeanCost(c, at_least);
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
