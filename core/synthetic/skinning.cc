// Linear blend skinning; see skinning.h. One pass over the vertices per frame, O(V).
#include "core/synthetic/skinning.h"

#include <cassert>
#include <cstddef>

namespace gallop::synthetic {

void SkinInfluences::Add(int j, double w) {
  if (!(w > 0)) return;
  for (int i = 0; i < count; ++i) {
    if (joint[i] == j) {
      weight[i] += w;
      return;
    }
  }
  if (count < kMaxInfluences) {
    joint[count] = static_cast<int16_t>(j);
    weight[count] = w;
    ++count;
    return;
  }
  int smallest = 0;
  for (int i = 1; i < count; ++i) {
    if (weight[i] < weight[smallest]) smallest = i;
  }
  if (w > weight[smallest]) {
    joint[smallest] = static_cast<int16_t>(j);
    weight[smallest] = w;
  }
}

void SkinInfluences::Normalize() {
  assert(count > 0);  // a vertex nothing moves would silently stay at the origin
  double sum = 0;
  for (int i = 0; i < count; ++i) sum += weight[i];
  for (int i = 0; i < count; ++i) weight[i] /= sum;
}

double SkinInfluences::WeightOf(int j) const {
  for (int i = 0; i < count; ++i) {
    if (joint[i] == j) return weight[i];
  }
  return 0;
}

void SkinVertices(absl::Span<const Eigen::Vector3d> bind, absl::Span<const SkinInfluences> skin,
                  absl::Span<const Eigen::Affine3d> transforms, absl::Span<float> out) {
  assert(skin.size() == bind.size());
  assert(out.size() == 3 * bind.size());
  // Row-major 3 x 4 copies of the transforms: the loop below is plain arithmetic on contiguous
  // doubles, as fast in an unoptimised sanitizer build as Eigen is in an optimised one.
  constexpr int kMaxJoints = 64;
  assert(transforms.size() <= static_cast<size_t>(kMaxJoints));
  double m[kMaxJoints][12];
  for (size_t j = 0; j < transforms.size(); ++j) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) m[j][4 * r + c] = transforms[j].matrix()(r, c);
    }
  }
  for (size_t v = 0; v < bind.size(); ++v) {
    const SkinInfluences& s = skin[v];
    const double x = bind[v].x(), y = bind[v].y(), z = bind[v].z();
    double p[3];
    if (s.count == 1) {
      // A single influence is applied without the weight product, so vertices of a rigid part
      // are exactly the rigid image of their bind position.
      assert(s.joint[0] >= 0 && static_cast<size_t>(s.joint[0]) < transforms.size());
      const double* a = m[s.joint[0]];
      for (int r = 0; r < 3; ++r)
        p[r] = a[4 * r] * x + a[4 * r + 1] * y + a[4 * r + 2] * z + a[4 * r + 3];
    } else {
      p[0] = p[1] = p[2] = 0;
      for (int i = 0; i < s.count; ++i) {
        assert(s.joint[i] >= 0 && static_cast<size_t>(s.joint[i]) < transforms.size());
        const double* a = m[s.joint[i]];
        const double w = s.weight[i];
        for (int r = 0; r < 3; ++r) {
          p[r] += w * (a[4 * r] * x + a[4 * r + 1] * y + a[4 * r + 2] * z + a[4 * r + 3]);
        }
      }
    }
    for (int r = 0; r < 3; ++r) out[3 * v + r] = static_cast<float>(p[r]);
  }
}

}  // namespace gallop::synthetic
