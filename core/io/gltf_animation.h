// Evaluation of one glTF animation clip over a gathered scene (gltf_scene.h): node TRS and morph
// weight channels sampled with STEP, LINEAR (slerp for rotations) or CUBICSPLINE interpolation,
// world matrices down the node hierarchy, morph targets, then linear blend skinning with joint
// matrices world(joint) * inverseBindMatrix (glTF 2.0 specification, "Animations" and "Skins").
#ifndef GALLOP_CORE_IO_GLTF_ANIMATION_H_
#define GALLOP_CORE_IO_GLTF_ANIMATION_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/gltf_scene.h"

namespace tinygltf {
class Model;
}

namespace gallop {

struct GltfFrames {
  // Seconds of each frame, increasing.
  std::vector<double> times;
  // times.size() * scene.num_vertices * 3, frame-major, as DeformingMesh stores them.
  std::vector<float> positions;
};

// Samples model.animations[animation] (checked to exist) at the sorted union of its samplers'
// keyframe times, or, with sample_rate > 0 (frames per second), at first + k / sample_rate for
// k = 0, 1, ... up to the last keyframe time. Outside a sampler's keyframes its first or last
// value holds. A mesh node that is skinned takes its vertices through its joints (its own
// transform is ignored, as the specification says); any other mesh node through its world matrix.
// Errors (INVALID_ARGUMENT naming "animations[a].channels[c]" or the sampler's field): an index
// out of range, an unknown path or interpolation, a matrix node with a TRS channel, weights of a
// node without morph targets, keyframe times that decrease, an output count that is not keyframes
// x values (x 3 for CUBICSPLINE), a clip without channels or with fewer than 2 sample times, and a
// sample_rate that is negative or not finite; RESOURCE_EXHAUSTED when the frames would need more
// than `max_coordinates` floats or 2^20 frames, or the keyframes read (once per channel) more.
absl::StatusOr<GltfFrames> EvaluateGltfAnimation(const tinygltf::Model& model,
                                                 const GltfScene& scene, int animation,
                                                 double sample_rate, int64_t max_coordinates,
                                                 absl::string_view source);

}  // namespace gallop

#endif  // GALLOP_CORE_IO_GLTF_ANIMATION_H_
