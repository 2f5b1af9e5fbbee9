// Linear blend skinning (Magnenat-Thalmann et al. 1988; the "skeletal subspace deformation" of
// Lewis et al., SIGGRAPH 2000): each deformed vertex is the weight-blended image of its bind
// position under the skinning transforms of the joints that influence it,
// v' = sum_j w_j M_j v with M_j = world_j * inverse(bind_world_j). A vertex whose influences all
// share one transform moves rigidly with it. Cost O(V * kMaxInfluences) per frame.
#ifndef GALLOP_CORE_SYNTHETIC_SKINNING_H_
#define GALLOP_CORE_SYNTHETIC_SKINNING_H_

#include <Eigen/Geometry>
#include <array>
#include <cstdint>

#include "absl/types/span.h"

namespace gallop::synthetic {

// Up to this many joints influence one vertex.
inline constexpr int kMaxInfluences = 4;

// The joints influencing one vertex. Slots [0, count) are used, weights are > 0 and sum to 1
// (to rounding); the rest hold joint 0 with weight 0.
struct SkinInfluences {
  std::array<int16_t, kMaxInfluences> joint = {0, 0, 0, 0};
  std::array<double, kMaxInfluences> weight = {0, 0, 0, 0};
  int count = 0;

  // Adds `w` to joint `j` (merging with an existing slot); w <= 0 is ignored. When all slots are
  // taken the smallest weight is replaced if `w` is larger. Call Normalize() afterwards.
  void Add(int j, double w);
  // Rescales the used weights to sum to 1. Requires count > 0 (asserted).
  void Normalize();
  // Weight of joint `j` (0 when it does not influence the vertex).
  double WeightOf(int j) const;
};

// Writes the skinned positions of `bind` (one per vertex) into `out` as x, y, z floats, vertex
// after vertex: out.size() == 3 * bind.size() and skin.size() == bind.size() (asserted). Every
// joint index in `skin` must index `transforms`, which holds at most 64 joints (asserted).
// Thread-safe: pure function of its arguments.
void SkinVertices(absl::Span<const Eigen::Vector3d> bind, absl::Span<const SkinInfluences> skin,
                  absl::Span<const Eigen::Affine3d> transforms, absl::Span<float> out);

}  // namespace gallop::synthetic

#endif  // GALLOP_CORE_SYNTHETIC_SKINNING_H_
