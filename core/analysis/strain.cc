// Per-voxel strain, docs/method.md#strain (thesis section 3.2, after Sumner & Popovic's deformation
// gradient). The reference triangle is expressed in its own orthonormal in-plane frame (first
// edge along x), V2 = [[l1, p], [0, h]]; the deformed one enters only through its edge Gram
// matrix G = U2^T U2 (frame-free, no square root), so C2 = F2^T F2 = V2^-T G V2^-1 with
// F2 = U2 V2^-1. Its two eigenvalues (the in-plane ones; the unit-normal eigenvalue 1 of the 3-D
// construction is never formed) follow in closed form from a cancellation-free discriminant.
// Cost: one pass to precompute the rest pose's V2^-1, then O(M N) with no allocation per voxel
// and one sqrt + one division per voxel (three more per voxel for the previous pose, whose V2^-1
// changes every frame). Frames run in parallel and every sum is taken per frame, in frame
// order, so results do not depend on the thread count.
#include "core/analysis/strain.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

namespace gallop {
namespace {

// Edge Gram matrices [[a, b], [b, c]] of one frame's triangles (e1 = x1 - x0, e2 = x2 - x0:
// a = e1.e1, b = e1.e2, c = e2.e2) and d = |e1 x e2|^2 = (2 area)^2, taken from the cross
// product rather than a c - b^2 to stay accurate for thin triangles. Structure of arrays, so the
// strain of a whole frame is one vectorized Eigen expression. A degenerate triangle is flagged
// and its entries replaced by a unit right triangle's, which keeps that expression finite.
struct GramFrame {
  Eigen::ArrayXd a, b, c, d;
  std::vector<uint8_t> degenerate;
  explicit GramFrame(int n) : a(n), b(n), c(n), d(n), degenerate(static_cast<size_t>(n)) {}

  void SetDegenerate(int i) {
    a[i] = 1;
    b[i] = 0;
    c[i] = 1;
    d[i] = 1;
    degenerate[i] = 1;
  }
  // Triangle i's metric from its entries (an average of metrics, say), d = a c - b^2; degenerate
  // when d is not above min_d.
  void SetMetric(int i, double ai, double bi, double ci, double min_d) {
    const double di = ai * ci - bi * bi;
    if (!(di > 0) || di < min_d) {
      SetDegenerate(i);
      return;
    }
    a[i] = ai;
    b[i] = bi;
    c[i] = ci;
    d[i] = di;
    degenerate[i] = 0;
  }
};

// V2^-1 = [[r11, r12], [0, r22]] per triangle, V2 = [[l1, p], [0, h]], l1 = sqrt(a),
// p = b / l1, h = sqrt(d) / l1: the reference triangle in its own orthonormal in-plane frame.
struct ReferenceFrame {
  Eigen::ArrayXd r11, r12, r22;
  explicit ReferenceFrame(int n) : r11(n), r12(n), r22(n) {}
};

// The triangles and the (possibly filtered) positions strains are taken from, laid out as in
// DeformingMesh.
struct Geometry {
  const int32_t* triangles = nullptr;  // n x 3, row-major
  int num_triangles = 0;
  int num_vertices = 0;
  const float* positions = nullptr;  // frame-major, num_vertices * 3 per frame
};

// One frame's triangles. `min_d` = (2 * minimum area)^2; d == 0 is degenerate too, which
// catches min_d == 0 (a frame 0 without area).
void FillGram(const Geometry& mesh, int frame, double min_d, GramFrame* g) {
  const int32_t* tri = mesh.triangles;
  const float* base = mesh.positions + static_cast<size_t>(frame) * mesh.num_vertices * 3;
  const int n = mesh.num_triangles;
  // Raw pointers in locals: the uint8_t stores may alias anything, which would otherwise make the
  // compiler reload every container's data pointer after each one.
  double* const ga = g->a.data();
  double* const gb = g->b.data();
  double* const gc = g->c.data();
  double* const gd = g->d.data();
  uint8_t* const flag = g->degenerate.data();
  for (int i = 0; i < n; ++i) {
    const float* x0 = base + static_cast<size_t>(tri[3 * i]) * 3;
    const float* x1 = base + static_cast<size_t>(tri[3 * i + 1]) * 3;
    const float* x2 = base + static_cast<size_t>(tri[3 * i + 2]) * 3;
    const double e1[3] = {double{x1[0]} - x0[0], double{x1[1]} - x0[1], double{x1[2]} - x0[2]};
    const double e2[3] = {double{x2[0]} - x0[0], double{x2[1]} - x0[1], double{x2[2]} - x0[2]};
    const double cx = e1[1] * e2[2] - e1[2] * e2[1];
    const double cy = e1[2] * e2[0] - e1[0] * e2[2];
    const double cz = e1[0] * e2[1] - e1[1] * e2[0];
    const double d = cx * cx + cy * cy + cz * cz;
    const bool degenerate = d < min_d || d <= 0;
    ga[i] = degenerate ? 1 : e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2];
    gb[i] = degenerate ? 0 : e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2];
    gc[i] = degenerate ? 1 : e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2];
    gd[i] = degenerate ? 1 : d;
    flag[i] = degenerate;
  }
}

void FillReference(const GramFrame& g, ReferenceFrame* r) {
  r->r11 = g.a.rsqrt();
  r->r22 = (g.d.sqrt() * r->r11).inverse();
  r->r12 = -(g.b * r->r11) * r->r11 * r->r22;
}

// Each vertex's distinct edge neighbours (CSR), ascending.
void VertexNeighbours(const DeformingMesh& mesh, std::vector<int32_t>* offsets,
                      std::vector<int32_t>* neighbours) {
  const int v = mesh.num_vertices();
  const TriangleMatrix& t = mesh.triangles();
  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(static_cast<size_t>(t.rows()) * 6);
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int32_t a = t(i, k), b = t(i, (k + 1) % 3);
      pairs.emplace_back(a, b);
      pairs.emplace_back(b, a);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  offsets->assign(static_cast<size_t>(v) + 1, 0);
  neighbours->resize(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    ++(*offsets)[pairs[k].first + 1];
    (*neighbours)[k] = pairs[k].second;
  }
  for (int i = 0; i < v; ++i) (*offsets)[i + 1] += (*offsets)[i];
}

// GCC/Clang vector extension: eight floats, lowered to whatever vector unit the target has.
typedef float Float8 __attribute__((vector_size(32)));
// Frames smoothed together by SmoothedPositions: a row holds one vertex's coordinates in eight
// frames (three Float8), so one neighbour read streams 96 contiguous bytes; the filter works on
// two or three arrays of rows, 0.8 MB each for a ~10k-vertex mesh, about a core's L2 (2 MB here).
constexpr int kSmoothingBlockFrames = 8;
struct alignas(32) SmoothingRow {
  union {
    float v[3 * kSmoothingBlockFrames];
    Float8 p[3];
  };
};

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
// AVX2 / AVX-512 where the CPU has them, while the binary still runs on baseline x86-64. Every
// clone gives the same bits: the operations are lane-wise IEEE ones in the same order, and
// strain.cc is built without FMA contraction.
#define GALLOP_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define GALLOP_VECTOR_CLONES
#endif

// The mean of row i's neighbours in `x` (row i itself for an isolated vertex), in vector
// registers.
struct NeighbourMean {
  Float8 p0, p1, p2;
};
inline NeighbourMean MeanOfNeighbours(const SmoothingRow* x, const int32_t* offsets,
                                      const int32_t* neighbours, const float* inv_degree, int i) {
  const int32_t begin = offsets[i], end = offsets[i + 1];
  if (begin == end) return {x[i].p[0], x[i].p[1], x[i].p[2]};
  Float8 s0 = {}, s1 = {}, s2 = {};
  for (int32_t e = begin; e < end; ++e) {
    const SmoothingRow& n = x[neighbours[e]];
    s0 += n.p[0];
    s1 += n.p[1];
    s2 += n.p[2];
  }
  const float inv = inv_degree[i];
  return {s0 * inv, s1 * inv, s2 * inv};
}

// One Taubin half-step over a block: y = x + step (mean of neighbours - x).
GALLOP_VECTOR_CLONES
void TaubinHalfStep(const SmoothingRow* x, const int32_t* offsets, const int32_t* neighbours,
                    const float* inv_degree, int num_vertices, float step, SmoothingRow* y) {
  for (int i = 0; i < num_vertices; ++i) {
    const NeighbourMean m = MeanOfNeighbours(x, offsets, neighbours, inv_degree, i);
    const SmoothingRow& xi = x[i];
    SmoothingRow& yi = y[i];
    yi.p[0] = xi.p[0] + step * (m.p0 - xi.p[0]);
    yi.p[1] = xi.p[1] + step * (m.p1 - xi.p[1]);
    yi.p[2] = xi.p[2] + step * (m.p2 - xi.p[2]);
  }
}

// One step of the Chebyshev recurrence in A = -(mean of neighbours), the operator L - I whose
// spectrum is [-1, 1]: next = 2 A current - previous, computed in place of `previous`, then
// sum += c next. (Row i of `previous` is read only by row i, so the overwrite is safe.)
GALLOP_VECTOR_CLONES
void ChebyshevStep(const SmoothingRow* current, const int32_t* offsets, const int32_t* neighbours,
                   const float* inv_degree, int num_vertices, float c, SmoothingRow* previous,
                   SmoothingRow* sum) {
  for (int i = 0; i < num_vertices; ++i) {
    const NeighbourMean m = MeanOfNeighbours(current, offsets, neighbours, inv_degree, i);
    SmoothingRow& t = previous[i];
    SmoothingRow& y = sum[i];
    t.p[0] = -2.0f * m.p0 - t.p[0];
    t.p[1] = -2.0f * m.p1 - t.p[1];
    t.p[2] = -2.0f * m.p2 - t.p[2];
    y.p[0] += c * t.p[0];
    y.p[1] += c * t.p[1];
    y.p[2] += c * t.p[2];
  }
}

// Taubin's lambda|mu pair (StrainOptions::surface_smoothing_iterations).
constexpr double kTaubinLambda = 0.5;
constexpr double kTaubinMu = -0.53;

// Chebyshev coefficients c_0..c_d of the Taubin filter's transfer function over the spectrum of
// L = I - (mean of neighbours), i.e. of f(t) = ((1 - lambda k) (1 - mu k))^iterations with
// k = t + 1 in [0, 2], truncated where the coefficients left out sum to at most kTolerance (which
// bounds the error of the whole filter against the exact one, relative to the positions). The
// transfer function is nearly a Gaussian in k of width ~1/sqrt(iterations), so d grows like
// sqrt(iterations) while the Taubin loop costs 2 iterations Laplacians (d = 35 for 120).
// Empty when that would not be cheaper than the loop.
std::vector<double> TaubinChebyshevCoefficients(int iterations) {
  constexpr double kTolerance = 1e-7;  // below float rounding of the positions themselves
  const int exact_degree = 2 * iterations;
  const int nodes = std::max(64, 2 * exact_degree + 2);
  // c_j = (2 / nodes) sum_q f(x_q) T_j(x_q) over the Chebyshev nodes x_q = cos(theta_q), T_j by
  // its three-term recurrence: one cosine per node rather than one per node and degree.
  std::vector<double> c(static_cast<size_t>(exact_degree) + 1, 0.0);
  for (int q = 0; q < nodes; ++q) {
    const double x = std::cos(std::numbers::pi * (q + 0.5) / nodes);
    const double k = x + 1;
    const double f = std::pow((1 - kTaubinLambda * k) * (1 - kTaubinMu * k), iterations);
    double previous = 1, current = x;
    c[0] += f;
    c[1] += f * x;  // iterations >= 1, so exact_degree >= 2
    for (int j = 2; j <= exact_degree; ++j) {
      const double next = 2 * x * current - previous;
      previous = current;
      current = next;
      c[j] += f * current;
    }
  }
  for (double& cj : c) cj *= 2.0 / nodes;
  c[0] /= 2;
  double tail = 0;
  int degree = exact_degree;
  while (degree > 0 && tail + std::abs(c[degree]) <= kTolerance) tail += std::abs(c[degree--]);
  // The recurrence costs one Laplacian per degree plus a little more memory traffic.
  if (degree + 1 >= exact_degree) return {};
  c.resize(static_cast<size_t>(degree) + 1);
  return c;
}

// The surface filter of StrainOptions applied to a copy of mesh's positions times `scale`. The
// filter is the
// same linear map for every frame, so frames are smoothed together in blocks (see
// kSmoothingBlockFrames). Many iterations are applied as the Chebyshev expansion of the same
// filter (TaubinChebyshevCoefficients), a few as the Taubin loop itself. Single precision is
// enough: the input positions are floats (Draco-quantised ones at that), and both forms damp
// rounding errors rather than letting them build up.
std::vector<float> SmoothedPositions(const DeformingMesh& mesh, const StrainOptions& options,
                                     float scale) {
  const int m = mesh.num_frames();
  const int v = mesh.num_vertices();
  const size_t stride = static_cast<size_t>(v) * 3;
  std::vector<float> out = mesh.positions();
  if (scale != 1) {
    for (float& x : out) x *= scale;
  }
  if (options.surface_smoothing_iterations <= 0) return out;
  std::vector<int32_t> offsets, neighbours;
  VertexNeighbours(mesh, &offsets, &neighbours);
  std::vector<float> inv_degree(static_cast<size_t>(v));
  for (int i = 0; i < v; ++i) {
    const int degree = offsets[i + 1] - offsets[i];
    inv_degree[i] = degree == 0 ? 0.0f : 1.0f / static_cast<float>(degree);
  }
  const std::vector<double> chebyshev =
      TaubinChebyshevCoefficients(options.surface_smoothing_iterations);
  const int blocks = (m + kSmoothingBlockFrames - 1) / kSmoothingBlockFrames;
#pragma omp parallel
  {
    std::vector<SmoothingRow> x(static_cast<size_t>(v)), y(static_cast<size_t>(v));
    std::vector<SmoothingRow> sum(chebyshev.empty() ? 0 : static_cast<size_t>(v));
#pragma omp for schedule(static)
    for (int b = 0; b < blocks; ++b) {
      const int first = b * kSmoothingBlockFrames;
      const int frames = std::min(kSmoothingBlockFrames, m - first);
      for (int i = 0; i < v; ++i) {
        float* row = x[i].v;
        for (int f = 0; f < kSmoothingBlockFrames; ++f) {
          // Padding columns of the last block are smoothed along as zeros and then dropped.
          const float* src = f < frames ? out.data() + (first + f) * stride + 3 * i : nullptr;
          for (int k = 0; k < 3; ++k) row[3 * f + k] = src ? src[k] : 0.0f;
        }
      }
      const SmoothingRow* result = nullptr;
      if (chebyshev.empty()) {
        for (int it = 0; it < 2 * options.surface_smoothing_iterations; ++it) {
          TaubinHalfStep(x.data(), offsets.data(), neighbours.data(), inv_degree.data(), v,
                         static_cast<float>(it % 2 == 0 ? kTaubinLambda : kTaubinMu), y.data());
          std::swap(x, y);
        }
        result = x.data();
      } else {
        // T_0 = x, T_1 = A x; then T_{j+1} = 2 A T_j - T_{j-1}, with x holding T_{j-1} and y
        // holding T_j (swapped after each step).
        const float c0 = static_cast<float>(chebyshev[0]);
        for (int i = 0; i < v; ++i) {
          for (int k = 0; k < 3; ++k) sum[i].p[k] = c0 * x[i].p[k];
        }
        if (chebyshev.size() > 1) {
          const float c1 = static_cast<float>(chebyshev[1]);
          for (int i = 0; i < v; ++i) {
            const NeighbourMean mean =
                MeanOfNeighbours(x.data(), offsets.data(), neighbours.data(), inv_degree.data(), i);
            y[i].p[0] = -mean.p0;
            y[i].p[1] = -mean.p1;
            y[i].p[2] = -mean.p2;
            for (int k = 0; k < 3; ++k) sum[i].p[k] += c1 * y[i].p[k];
          }
        }
        for (size_t j = 2; j < chebyshev.size(); ++j) {
          ChebyshevStep(y.data(), offsets.data(), neighbours.data(), inv_degree.data(), v,
                        static_cast<float>(chebyshev[j]), x.data(), sum.data());
          std::swap(x, y);
        }
        result = sum.data();
      }
      for (int f = 0; f < frames; ++f) {
        float* frame = out.data() + (first + f) * stride;
        for (int i = 0; i < v; ++i) {
          for (int k = 0; k < 3; ++k) frame[3 * i + k] = result[i].v[3 * f + k];
        }
      }
    }
  }
  return out;
}

// Gram matrices of a frame, optionally low-pass filtered over time. Filtering the edge Gram
// matrices (each triangle's metric) rather than the positions keeps a rigidly moving triangle's
// filtered metric constant, so it still reads zero strain; averaged positions of a rotating part
// would shrink it. Frames where a triangle is degenerate are left out of its average.
class GramSource {
 public:
  int num_frames() const { return num_frames_; }

  GramSource(const Geometry& geometry, int num_frames, double sigma, double min_d)
      : geometry_(geometry), num_frames_(num_frames), min_d_(min_d) {
    if (sigma > 0) {
      const int radius = std::max(1, static_cast<int>(std::ceil(3 * sigma)));
      for (int d = 0; d <= radius; ++d)
        weights_.push_back(std::exp(-0.5 * d * d / (sigma * sigma)));
    }
  }

  // Gaussian weight by frame distance (radius + 1 entries); empty without a filter.
  const std::vector<double>& weights() const { return weights_; }

  // Fills `g` for `frame`; `scratch` (same size) is clobbered.
  void Fill(int frame, GramFrame* g, GramFrame* scratch) const {
    if (weights_.empty()) {
      FillGram(geometry_, frame, min_d_, g);
      return;
    }
    const int n = geometry_.num_triangles;
    const int radius = static_cast<int>(weights_.size()) - 1;
    g->a.setZero();
    g->b.setZero();
    g->c.setZero();
    g->d.setZero();  // the weight sums until the end
    std::fill(g->degenerate.begin(), g->degenerate.end(), 0);
    const int lo = std::max(0, frame - radius), hi = std::min(num_frames_ - 1, frame + radius);
    for (int q = lo; q <= hi; ++q) {
      FillGram(geometry_, q, min_d_, scratch);
      const double w = weights_[std::abs(q - frame)];
      for (int i = 0; i < n; ++i) {
        if (scratch->degenerate[i]) {
          if (q == frame) g->degenerate[i] = 1;
          continue;
        }
        g->a[i] += w * scratch->a[i];
        g->b[i] += w * scratch->b[i];
        g->c[i] += w * scratch->c[i];
        g->d[i] += w;
      }
    }
    for (int i = 0; i < n; ++i) {
      const double total = g->d[i];
      if (g->degenerate[i] || !(total > 0)) {
        g->SetDegenerate(i);
      } else {
        g->SetMetric(i, g->a[i] / total, g->b[i] / total, g->c[i] / total, min_d_);
      }
    }
  }

 private:
  const Geometry& geometry_;
  const int num_frames_;
  const double min_d_;
  std::vector<double> weights_;  // Gaussian weight by frame distance; empty = no filter
};

// The metrics at time t (in frames, clamped to frame 0): frame floor(t) and frame floor(t) + 1
// interpolated linearly. A convex combination of the same triangle's positive definite metrics
// is positive definite, and equal for a rigidly moving triangle. `scratch` and `scratch2` are
// clobbered.
void FillLagged(const GramSource& source, double t, GramFrame* g, GramFrame* scratch,
                GramFrame* scratch2) {
  t = std::max(0.0, t);
  const int lo = static_cast<int>(std::floor(t));
  const double w = t - lo;
  source.Fill(lo, g, scratch2);
  if (w < 1e-9 || lo + 1 >= source.num_frames()) return;
  source.Fill(lo + 1, scratch, scratch2);
  const int n = static_cast<int>(g->a.size());
  for (int i = 0; i < n; ++i) {
    if (g->degenerate[i] || scratch->degenerate[i]) {
      g->SetDegenerate(i);
      continue;
    }
    g->a[i] = (1 - w) * g->a[i] + w * scratch->a[i];
    g->b[i] = (1 - w) * g->b[i] + w * scratch->b[i];
    g->c[i] = (1 - w) * g->c[i] + w * scratch->c[i];
    g->d[i] = g->a[i] * g->c[i] - g->b[i] * g->b[i];
  }
}

// Each triangle's metric averaged over the frames where it is not degenerate (RestPose::
// kMeanMetric); a triangle degenerate in every frame is flagged degenerate. Each thread sums its
// own triangles over all frames in frame order, so the result does not depend on the thread
// count.
void FillMeanGram(const Geometry& geometry, int num_frames, double sigma, double min_d,
                  GramFrame* mean) {
  const int n = geometry.num_triangles;
#pragma omp parallel
  {
    const int threads = omp_get_num_threads();
    const int t = omp_get_thread_num();
    const int begin = static_cast<int>(static_cast<int64_t>(n) * t / threads);
    const int end = static_cast<int>(static_cast<int64_t>(n) * (t + 1) / threads);
    Geometry part = geometry;
    part.triangles = geometry.triangles + static_cast<size_t>(begin) * 3;
    part.num_triangles = end - begin;
    const GramSource source(part, num_frames, sigma, min_d);
    GramFrame g(part.num_triangles), scratch(part.num_triangles);
    Eigen::ArrayXd a = Eigen::ArrayXd::Zero(part.num_triangles), b = a, c = a, count = a;
    for (int p = 0; p < num_frames; ++p) {
      source.Fill(p, &g, &scratch);
      for (int i = 0; i < part.num_triangles; ++i) {
        if (g.degenerate[i]) continue;
        a[i] += g.a[i];
        b[i] += g.b[i];
        c[i] += g.c[i];
        count[i] += 1;
      }
    }
    for (int i = 0; i < part.num_triangles; ++i) {
      // A mean of positive definite metrics is positive definite; only rounding can say no.
      if (count[i] == 0) {
        mean->SetDegenerate(begin + i);
      } else {
        mean->SetMetric(begin + i, a[i] / count[i], b[i] / count[i], c[i] / count[i], min_d);
      }
    }
  }
}

struct FrameStats {
  int64_t degenerate = 0;  // voxels
  double sum = 0;          // of the stored raw strains
};

// Raw strains of the current frame `u` against the reference `v_gram` / `v` into out[0, n);
// flags the degenerate voxels' triangles in `triangle_degenerate`.
FrameStats FrameStrain(const GramFrame& u, const GramFrame& v_gram, const ReferenceFrame& v,
                       Eigen::ArrayXd* scratch, float* out, uint8_t* triangle_degenerate) {
  // C2 = V2^-T G V2^-1 with G = [[a, b], [b, c]]; w = (G V2^-1)(0, 1).
  const auto w = u.a * v.r12 + u.b * v.r22;
  const auto c11 = u.a * v.r11 * v.r11;
  const auto c12 = v.r11 * w;
  const auto c22 = v.r12 * w + v.r22 * (u.b * v.r12 + u.c * v.r22);
  // ((c11 - c22) / 2)^2 + c12^2 equals (tr/2)^2 - det without its cancellation, so a rigid
  // triangle reads O(epsilon) instead of O(sqrt(epsilon)).
  const auto half_diff = 0.5 * (c11 - c22);
  const auto lambda_max = 0.5 * (c11 + c22) + (half_diff.square() + c12.square()).sqrt();
  const auto det = u.d * (v.r11 * v.r22).square();
  // 1 / lambda_min = lambda_max / det avoids the cancellation in tr/2 - r under large stretch.
  *scratch = lambda_max + lambda_max / det - 2;
  const double* s = scratch->data();
  const int n = static_cast<int>(u.a.size());
  const double *ua = u.a.data(), *ub = u.b.data(), *uc = u.c.data();
  const double *va = v_gram.a.data(), *vb = v_gram.b.data(), *vc = v_gram.c.data();
  const uint8_t* u_flag = u.degenerate.data();
  const uint8_t* v_flag = v_gram.degenerate.data();
  constexpr double kMax = std::numeric_limits<float>::max();
  FrameStats stats;
  for (int i = 0; i < n; ++i) {
    if (u_flag[i] | v_flag[i]) {
      out[i] = 0;
      ++stats.degenerate;
      // Several frames may flag one triangle at once; the store is idempotent.
      std::atomic_ref<uint8_t>(triangle_degenerate[i]).store(1, std::memory_order_relaxed);
    } else if (ua[i] == va[i] && ub[i] == vb[i] && uc[i] == vc[i]) {
      out[i] = 0;  // an unchanged Gram matrix means C2 = I: exactly 0, not rounding
    } else if (std::isnan(s[i])) {
      // inf - inf of a triangle too thin for double arithmetic: degenerate in effect.
      out[i] = 0;
      ++stats.degenerate;
      std::atomic_ref<uint8_t>(triangle_degenerate[i]).store(1, std::memory_order_relaxed);
    } else {
      // Extreme (but non-degenerate) area ratios must not become inf when stored as float.
      out[i] = static_cast<float>(std::clamp(s[i], 0.0, kMax));
      stats.sum += out[i];
    }
  }
  return stats;
}

// 1 - exp(-x) for x >= 0 to float accuracy. Float exp is several times faster than double expm1
// and the output is float; the series covers small x, where 1 - expf(-x) would cancel.
inline float OneMinusExpNeg(float x) {
  if (x < 1e-2f) return x * (1 - 0.5f * x * (1 - x * (1.0f / 3)));
  return 1 - std::exp(-x);
}

// Fills field->normalized and field->sigma from field->raw, whose entries sum to `total`. The
// normalised value is taken of max(0, raw - field->noise_floor); sigma of raw itself.
void ApplyNormalization(StrainNormalization normalization, double total, StrainField* field) {
  field->options.normalization = normalization;
  const Eigen::Index rows = field->raw.rows();
  const Eigen::Index cols = field->raw.cols();
  field->normalized.resize(rows, cols);
  const double count = static_cast<double>(rows) * static_cast<double>(cols);
  field->sigma = count > 0 ? 2 * total / count : 0;
  if (field->sigma > 0 && field->options.fixed_sigma > 0) field->sigma = field->options.fixed_sigma;
  if (field->sigma > 0) field->sigma = std::max(field->sigma, field->sigma_floor);
  // A sigma so small that 1 / (2 sigma^2) overflows (strains of rounding noise, below 1e-154),
  // or one that overflowed, would turn 0 x inf into NaN: such strains normalise to 0.
  const double inv_two_sigma2 = 1 / (2 * field->sigma * field->sigma);
  if (!(field->sigma > 0) || !std::isfinite(field->sigma) || !std::isfinite(inv_two_sigma2)) {
    field->sigma = 0;
    field->normalized.setZero();
    return;
  }
  const double floor = field->noise_floor;
#pragma omp parallel for schedule(static)
  for (Eigen::Index p = 0; p < rows; ++p) {
    const float* in = field->raw.data() + p * cols;
    float* out = field->normalized.data() + p * cols;
    switch (normalization) {
      case StrainNormalization::kGaussian:
        for (Eigen::Index i = 0; i < cols; ++i) {
          const double s = std::max(0.0, in[i] - floor);
          out[i] = OneMinusExpNeg(static_cast<float>(s * s * inv_two_sigma2));
        }
        break;
      case StrainNormalization::kThesisPrinted:
        for (Eigen::Index i = 0; i < cols; ++i) {
          out[i] = std::exp(static_cast<float>(-std::max(0.0, in[i] - floor) * inv_two_sigma2));
        }
        break;
      case StrainNormalization::kNone:
        for (Eigen::Index i = 0; i < cols; ++i) {
          out[i] = static_cast<float>(std::max(0.0, in[i] - floor));
        }
        break;
    }
  }
}

// A power of two that brings the largest coordinate magnitude of `positions` into
// [2^-kScaleExponent, 2^kScaleExponent], or 1 when it already is there (or every coordinate is
// 0). Strain is scale-invariant and scaling by a power of two is exact, so this changes only the
// range the arithmetic works in: coordinates near FLT_MAX would overflow the smoothing's float
// sums and the Gram matrices' squares, denormal ones would underflow the Gram determinants, and
// either turns strains into inf - inf.
constexpr int kScaleExponent = 16;
float WorkingScale(const std::vector<float>& positions) {
  float largest = 0;
  for (float x : positions) largest = std::max(largest, std::abs(x));
  if (largest == 0) return 1;
  int exponent = 0;
  std::frexp(largest, &exponent);  // largest = f 2^exponent, f in [0.5, 1)
  if (std::abs(exponent) <= kScaleExponent) return 1;
  return std::ldexp(1.0f, -exponent);
}

// Geometry with the surface filter applied; `storage` keeps the filtered positions alive.
Geometry FilteredGeometry(const DeformingMesh& mesh, const StrainOptions& requested,
                          std::vector<float>* storage) {
  StrainOptions options = requested;
  options.surface_smoothing_iterations = SurfaceSmoothingIterations(mesh, requested);
  Geometry geometry;
  geometry.triangles = mesh.triangles().data();
  geometry.num_triangles = mesh.num_triangles();
  geometry.num_vertices = mesh.num_vertices();
  const float scale = WorkingScale(mesh.positions());
  if (options.surface_smoothing_iterations > 0 || scale != 1) {
    *storage = SmoothedPositions(mesh, options, scale);
    geometry.positions = storage->data();
  } else {
    geometry.positions = mesh.positions().data();
  }
  return geometry;
}

// (2 * area)^2 below which a triangle is degenerate (StrainOptions::degenerate_area_ratio).
double MinGramDeterminant(const Geometry& geometry, double ratio) {
  const int n = geometry.num_triangles;
  GramFrame first(n);
  FillGram(geometry, 0, -1, &first);  // min_d < 0: nothing is flagged yet
  double area_sum = 0;
  for (int i = 0; i < n; ++i) area_sum += first.degenerate[i] ? 0 : 0.5 * std::sqrt(first.d[i]);
  const double min_area = ratio * area_sum / n;
  return 4 * min_area * min_area;
}

// Triangles StrainOptions::noise_sigma_factor's noise estimate samples at least.
constexpr int kNoiseSampleTriangles = 4096;

// ChooseTemporalSmoothing's spatial gate (see there).
constexpr int kGateSmoothingIterations = 20;
constexpr double kGateRatio = 2;

struct NoiseEstimate {
  double mean_strain = 0;      // mean strain of frame p against p - 1, p >= 2
  double noise_to_signal = 0;  // N / S, +infinity when R <= r
  double noise_strain = 0;     // the part of mean_strain due to noise: N / (S + N) of it
};

// The noise estimate of ChooseTemporalSmoothing (strain.h) under `source`'s filter.
NoiseEstimate EstimateNoise(const Geometry& geometry, const GramSource& source) {
  const int n = geometry.num_triangles;
  const int m = source.num_frames();
  NoiseEstimate e;
  if (m < 3) return e;
  // r: the ratio of the standard deviations of filtered white noise differenced over two and
  // over one frame, sqrt((1 - c(2)) / (1 - c(1))) for the filter's autocorrelation c.
  double r = 1;
  const std::vector<double>& w = source.weights();
  if (!w.empty()) {
    const int radius = static_cast<int>(w.size()) - 1;
    auto weight = [&](int k) { return std::abs(k) <= radius ? w[std::abs(k)] : 0.0; };
    auto autocorrelation = [&](int d) {
      double sum = 0;
      for (int k = -radius; k <= radius; ++k) sum += weight(k) * weight(k + d);
      return sum;
    };
    const double c0 = autocorrelation(0);
    r = std::sqrt((1 - autocorrelation(2) / c0) / (1 - autocorrelation(1) / c0));
  }
  std::vector<double> lag1(static_cast<size_t>(m), 0), lag2(static_cast<size_t>(m), 0);
#pragma omp parallel
  {
    // Each thread takes one contiguous run of frames and rolls a window of the last three
    // frames' metrics and the last two references through it, so each frame is filled once
    // (plus two at the start of the run) instead of three times.
    const int threads = omp_get_num_threads();
    const int first =
        2 + static_cast<int>(static_cast<int64_t>(m - 2) * omp_get_thread_num() / threads);
    const int end =
        2 + static_cast<int>(static_cast<int64_t>(m - 2) * (omp_get_thread_num() + 1) / threads);
    if (first < end) {
      GramFrame g0(n), g1(n), g2(n), gram_scratch(n);
      ReferenceFrame r1(n), r2(n);
      Eigen::ArrayXd scratch(n);
      std::vector<float> out(static_cast<size_t>(n));
      std::vector<uint8_t> flags(static_cast<size_t>(n), 0);
      source.Fill(first - 2, &g2, &gram_scratch);
      FillReference(g2, &r2);
      source.Fill(first - 1, &g1, &gram_scratch);
      FillReference(g1, &r1);
      for (int p = first; p < end; ++p) {
        source.Fill(p, &g0, &gram_scratch);
        lag1[p] = FrameStrain(g0, g1, r1, &scratch, out.data(), flags.data()).sum;
        lag2[p] = FrameStrain(g0, g2, r2, &scratch, out.data(), flags.data()).sum;
        // Slide: p - 1 becomes p - 2, p becomes p - 1.
        std::swap(g2, g1);
        std::swap(r2, r1);
        std::swap(g1, g0);
        FillReference(g1, &r1);
      }
    }
  }
  double sum1 = 0, sum2 = 0;  // in frame order: independent of the thread count
  for (int p = 2; p < m; ++p) {
    sum1 += lag1[p];
    sum2 += lag2[p];
  }
  e.mean_strain = sum1 / (static_cast<double>(m - 2) * n);
  if (!(sum1 > 0)) return e;
  const double ratio = sum2 / sum1;
  // R = (2 S + r N) / (S + N); clamped to the model's range [r, 2].
  const double clamped = std::clamp(ratio, r, 2.0);
  e.noise_to_signal =
      clamped > r ? (2 - clamped) / (clamped - r) : std::numeric_limits<double>::infinity();
  e.noise_strain = e.mean_strain * (2 - clamped) / (2 - r);
  return e;
}

}  // namespace

double RelativeMeanEdge(const DeformingMesh& mesh) {
  const auto x = mesh.frame(0);
  const TriangleMatrix& t = mesh.triangles();
  double edges = 0;
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      edges += (x.row(t(i, k)) - x.row(t(i, (k + 1) % 3))).cast<double>().norm();
    }
  }
  const double diagonal = (x.colwise().maxCoeff() - x.colwise().minCoeff()).cast<double>().norm();
  if (!(diagonal > 0) || t.rows() == 0) return 0;
  return edges / (3.0 * static_cast<double>(t.rows())) / diagonal;
}

int SurfaceSmoothingIterations(const DeformingMesh& mesh, const StrainOptions& options) {
  const int base = options.surface_smoothing_iterations;
  if (base <= 0 || !(options.surface_smoothing_edge > 0)) return base;
  const double edge = RelativeMeanEdge(mesh);
  if (!(edge > 0) || edge >= options.surface_smoothing_edge) return base;
  const double ratio = options.surface_smoothing_edge / edge;
  const double scaled = std::round(base * ratio * ratio);
  return static_cast<int>(
      std::min<double>(std::max<double>(base, scaled), kMaxSurfaceSmoothingIterations));
}

double ChooseTemporalSmoothing(const DeformingMesh& mesh, const StrainOptions& options) {
  if (mesh.num_frames() < 3) return 0;
  std::vector<float> storage;
  const Geometry geometry = FilteredGeometry(mesh, options, &storage);
  const double min_d = MinGramDeterminant(geometry, options.degenerate_area_ratio);
  {
    // The spatial gate: vertex noise is white over the surface, deformation smooth, so the
    // surface filter removes most of the strain of a noisy animation and little of a clean one.
    // The temporal test alone would take a fast motion sampled coarsely (its strain against two
    // frames back is well below twice that against one) for noise.
    StrainOptions smooth = options;
    smooth.surface_smoothing_iterations =
        std::max(options.surface_smoothing_iterations, kGateSmoothingIterations);
    std::vector<float> smooth_storage;
    const Geometry smoothed = FilteredGeometry(mesh, smooth, &smooth_storage);
    StrainOptions plain = options;
    plain.surface_smoothing_iterations = 0;
    std::vector<float> plain_storage;
    const Geometry raw = FilteredGeometry(mesh, plain, &plain_storage);
    const int m = mesh.num_frames();
    const double raw_mean = EstimateNoise(raw, GramSource(raw, m, 0, min_d)).mean_strain;
    const double smooth_mean =
        EstimateNoise(smoothed, GramSource(smoothed, m, 0, min_d)).mean_strain;
    if (!(raw_mean > kGateRatio * smooth_mean)) return 0;
  }
  constexpr double kLadder[] = {0, 0.5, 1, 1.5, 2, 3, 4};
  for (double sigma : kLadder) {
    const NoiseEstimate e =
        EstimateNoise(geometry, GramSource(geometry, mesh.num_frames(), sigma, min_d));
    if (!(e.mean_strain > 0)) return 0;
    if (e.noise_to_signal <= options.auto_smoothing_noise) return sigma;
  }
  return kLadder[std::size(kLadder) - 1];
}

void NormalizeStrain(StrainNormalization normalization, StrainField* field) {
  const Eigen::Index rows = field->raw.rows();
  const Eigen::Index cols = field->raw.cols();
  // Per-row sums in row order keep the mean independent of the thread count.
  std::vector<double> row_sum(static_cast<size_t>(rows), 0.0);
#pragma omp parallel for schedule(static)
  for (Eigen::Index p = 0; p < rows; ++p) {
    double sum = 0;
    const float* row = field->raw.data() + p * cols;
    for (Eigen::Index i = 0; i < cols; ++i) sum += row[i];
    row_sum[static_cast<size_t>(p)] = sum;
  }
  double total = 0;
  for (double s : row_sum) total += s;
  ApplyNormalization(normalization, total, field);
}

StrainField ComputeStrain(const DeformingMesh& mesh, const StrainOptions& options) {
  const int m = mesh.num_frames();
  const int n = mesh.num_triangles();
  assert(options.rest_frame >= 0 && options.rest_frame < m && "rest_frame outside [0, M)");
  StrainField field;
  field.options = options;
  field.raw.resize(m, n);

  std::vector<float> filtered_positions;
  const Geometry geometry = FilteredGeometry(mesh, options, &filtered_positions);
  const double min_d = MinGramDeterminant(geometry, options.degenerate_area_ratio);
  field.degenerate_area = 0.5 * std::sqrt(min_d);

  const double sigma = options.auto_smoothing_noise > 0 ? ChooseTemporalSmoothing(mesh, options)
                                                        : options.temporal_smoothing_frames;
  field.temporal_smoothing_frames = sigma;
  const GramSource source(geometry, m, sigma, min_d);
  const bool rest = options.reference == ReferencePose::kRest;
  assert(options.previous_lag > 0 && std::isfinite(options.previous_lag) && "previous_lag not > 0");
  const double lag = options.previous_lag;
  const bool unit_lag = lag == 1;  // then each frame's Gram matrices serve the next frame too
  GramFrame rest_gram(rest ? n : 0);
  ReferenceFrame rest_reference(rest ? n : 0);
  if (rest) {
    if (options.rest_pose == RestPose::kFrame) {
      GramFrame scratch(n);
      source.Fill(options.rest_frame, &rest_gram, &scratch);
      field.rest_frame = options.rest_frame;
    } else {
      FillMeanGram(geometry, m, sigma, min_d, &rest_gram);
    }
    FillReference(rest_gram, &rest_reference);
  }

  std::vector<FrameStats> frame_stats(static_cast<size_t>(m));
  std::vector<uint8_t> triangle_degenerate(static_cast<size_t>(n), 0);
  // Each thread takes a contiguous run of frames, so under the previous pose with a lag of 1 every
  // frame's Gram matrices are computed once and then serve as the next frame's reference.
  const auto strain_pass = [&] {
#pragma omp parallel
    {
      const int threads = omp_get_num_threads();
      const int t = omp_get_thread_num();
      const int begin = static_cast<int>(static_cast<int64_t>(m) * t / threads);
      const int end = static_cast<int>(static_cast<int64_t>(m) * (t + 1) / threads);
      GramFrame current(n), previous(rest ? 0 : n), gram_scratch(n);
      ReferenceFrame reference(rest ? 0 : n);
      Eigen::ArrayXd scratch(n);
      for (int p = begin; p < end; ++p) {
        float* out = field.raw.data() + static_cast<Eigen::Index>(p) * n;
        if (!rest && p == 0) {  // no reference: 0 by definition, and not counted as degenerate
          std::fill(out, out + n, 0.0f);
          source.Fill(0, &previous, &gram_scratch);
          continue;
        }
        if (!rest && (p == begin || !unit_lag)) {
          FillLagged(source, p - lag, &previous, &current, &gram_scratch);
        }
        source.Fill(p, &current, &gram_scratch);
        if (rest) {
          frame_stats[static_cast<size_t>(p)] = FrameStrain(
              current, rest_gram, rest_reference, &scratch, out, triangle_degenerate.data());
        } else {
          FillReference(previous, &reference);
          frame_stats[static_cast<size_t>(p)] =
              FrameStrain(current, previous, reference, &scratch, out, triangle_degenerate.data());
          std::swap(current, previous);
        }
      }
    }
  };
  strain_pass();
  if (rest && options.rest_pose == RestPose::kClosestToMean) {
    int closest = 0;
    for (int p = 1; p < m; ++p) {
      if (frame_stats[p].sum < frame_stats[closest].sum) closest = p;
    }
    GramFrame scratch(n);
    source.Fill(closest, &rest_gram, &scratch);
    FillReference(rest_gram, &rest_reference);
    field.rest_frame = closest;
    std::fill(triangle_degenerate.begin(), triangle_degenerate.end(), 0);
    strain_pass();
  }
  double total = 0;  // in frame order: independent of the thread count
  for (const FrameStats& f : frame_stats) {
    field.degenerate_voxels += f.degenerate;
    total += f.sum;
  }
  for (uint8_t d : triangle_degenerate) field.degenerate_triangles += d;
  if (options.noise_floor > 0) {
    // The signal part is estimated without the temporal filter, where the estimate is well
    // conditioned (r = 1; a strong filter makes noise accumulate almost like deformation); the
    // filter barely changes slow deformation, so what the filtered mean has beyond it is noise.
    const NoiseEstimate unfiltered = EstimateNoise(geometry, GramSource(geometry, m, 0, min_d));
    const double signal = unfiltered.mean_strain - unfiltered.noise_strain;
    const double mean =
        sigma > 0 ? EstimateNoise(geometry, source).mean_strain : unfiltered.mean_strain;
    field.noise_floor = options.noise_floor * std::max(0.0, mean - signal);
  }
  if (options.noise_sigma_factor > 0) {
    // Estimated on the surface-filtered positions the strains come from, without the temporal
    // filter, where the estimate is well conditioned (see noise_floor). The estimate is a ratio
    // of means over the triangles: every k-th of them (at least kNoiseSampleTriangles) gives it
    // to a fraction of a percent at a quarter of the cost on a 17k-triangle mesh.
    const int stride = std::max(1, n / kNoiseSampleTriangles);
    std::vector<int32_t> sample;
    sample.reserve(static_cast<size_t>(n / stride + 1) * 3);
    for (int i = 0; i < n; i += stride) {
      sample.insert(sample.end(), geometry.triangles + 3 * i, geometry.triangles + 3 * i + 3);
    }
    Geometry sampled = geometry;
    sampled.triangles = sample.data();
    sampled.num_triangles = static_cast<int>(sample.size() / 3);
    const NoiseEstimate e = EstimateNoise(sampled, GramSource(sampled, m, 0, min_d));
    field.sigma_floor = options.noise_sigma_factor * 2 * e.noise_strain;
  }
  ApplyNormalization(options.normalization, total, &field);
  return field;
}

}  // namespace gallop
