// The skinned tube of the glTF and FBX readers' tests: a glTF skin animation (gltf_builder.h)
// and the frames it must evaluate to, computed independently from its keyframes; and the
// comparison of two meshes' analyses.
#ifndef GALLOP_TESTS_CORE_IO_SKINNED_TUBE_H_
#define GALLOP_TESTS_CORE_IO_SKINNED_TUBE_H_

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "core/analysis_pipeline.h"
#include "core/types.h"
#include "tests/core/io/gltf_builder.h"
#include "tests/test_support.h"

namespace gallop::testing {

inline constexpr double kPi = std::numbers::pi;

// What the analysis pipeline outputs for a mesh, compared field by field.
inline void ExpectSameAnalysis(const DeformingMesh& a, const DeformingMesh& b) {
  const Analysis x = AnalyzeMesh(a);
  const Analysis y = AnalyzeMesh(b);
  EXPECT_EQ(x.temporal.boundaries, y.temporal.boundaries);
  ASSERT_EQ(x.spatiotemporal.segments.size(), y.spatiotemporal.segments.size());
  for (size_t k = 0; k < x.spatiotemporal.segments.size(); ++k) {
    EXPECT_EQ(x.spatiotemporal.segments[k].triangles, y.spatiotemporal.segments[k].triangles);
    EXPECT_EQ(x.spatiotemporal.segments[k].first_frame, y.spatiotemporal.segments[k].first_frame);
    EXPECT_EQ(x.spatiotemporal.segments[k].last_frame, y.spatiotemporal.segments[k].last_frame);
  }
  ASSERT_EQ(x.graph.key_frames.size(), y.graph.key_frames.size());
  for (size_t k = 0; k < x.graph.key_frames.size(); ++k) {
    EXPECT_EQ(x.graph.key_frames[k].first_frame, y.graph.key_frames[k].first_frame);
    EXPECT_EQ(x.graph.key_frames[k].graph, y.graph.key_frames[k].graph);
  }
}

// A tube along +y of `rings` rings: joint 0 at the origin drives the lower half, joint 1 (child
// of joint 0, at height h) the upper half, with a two-ring blend between.
struct SkinnedTube {
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  std::vector<uint16_t> joints;
  std::vector<float> weights;
  double joint_height = 0;
};

inline SkinnedTube MakeSkinnedTube() {
  constexpr int kRings = 16;
  constexpr int kSegments = 10;
  SkinnedTube t;
  t.joint_height = 4.0;
  for (int r = 0; r < kRings; ++r) {
    const double y = 8.0 * r / (kRings - 1);
    const double w1 = std::clamp((y - 3.5) / 1.0, 0.0, 1.0);
    for (int s = 0; s < kSegments; ++s) {
      const double a = 2 * kPi * s / kSegments;
      t.positions.insert(t.positions.end(), {static_cast<float>(std::cos(a)), static_cast<float>(y),
                                             static_cast<float>(std::sin(a))});
      t.joints.insert(t.joints.end(), {0, 1, 0, 0});
      t.weights.insert(t.weights.end(), {static_cast<float>(1 - w1), static_cast<float>(w1), 0, 0});
    }
  }
  for (int r = 0; r + 1 < kRings; ++r) {
    for (int s = 0; s < kSegments; ++s) {
      const uint32_t a = r * kSegments + s;
      const uint32_t b = r * kSegments + (s + 1) % kSegments;
      t.indices.insert(t.indices.end(), {a, b + kSegments, b, a, a + kSegments, b + kSegments});
    }
  }
  return t;
}

inline Eigen::Vector4f Quaternion(double angle) {  // about z, as glTF's x, y, z, w
  return Eigen::Vector4f(0, 0, static_cast<float>(std::sin(angle / 2)),
                         static_cast<float>(std::cos(angle / 2)));
}

// Rotation keyframes every 1/12 s and root translation keyframes every 1/8 s over one second:
// the frames are the 21 distinct times of both.
inline constexpr int kRotationKeys = 13;
inline constexpr int kTranslationKeys = 9;
inline double KeyAngle(int k) { return 1.2 * std::sin(kPi * k / (kRotationKeys - 1)); }
inline double KeyShift(int k) { return 0.5 * k / (kTranslationKeys - 1); }

inline GltfBuilder SkinFile(const SkinnedTube& tube) {
  GltfBuilder b;
  tinygltf::Node root;
  root.children = {1};
  b.AddRootNode(root);
  tinygltf::Node upper;
  upper.translation = {0, tube.joint_height, 0};
  b.model().nodes.push_back(upper);
  const int mesh_node = b.AddMeshNode(tube.positions, tube.indices);
  tinygltf::Primitive& primitive = b.model().meshes[0].primitives[0];
  primitive.attributes["JOINTS_0"] = b.AddJoints(tube.joints);
  primitive.attributes["WEIGHTS_0"] = b.AddFloats(tube.weights, TINYGLTF_TYPE_VEC4);
  tinygltf::Skin skin;
  skin.joints = {0, 1};
  std::vector<float> inverse_bind(32, 0.0f);
  for (int k = 0; k < 4; ++k) inverse_bind[5 * k] = inverse_bind[16 + 5 * k] = 1;
  inverse_bind[16 + 13] = static_cast<float>(-tube.joint_height);  // column-major translation y
  skin.inverseBindMatrices = b.AddFloats(inverse_bind, TINYGLTF_TYPE_MAT4);
  b.model().skins.push_back(skin);
  b.model().nodes[mesh_node].skin = 0;
  // A transform on the skinned mesh's own node, which skinning ignores.
  b.model().nodes[mesh_node].translation = {100, 0, 0};

  std::vector<float> times;
  std::vector<float> rotations;
  for (int k = 0; k < kRotationKeys; ++k) {
    times.push_back(static_cast<float>(k) / (kRotationKeys - 1));
    const Eigen::Vector4f q = Quaternion(KeyAngle(k));
    rotations.insert(rotations.end(), q.data(), q.data() + 4);
  }
  b.AddChannel(0, "wave", 1, "rotation", times, rotations);
  times.clear();
  std::vector<float> shifts;
  for (int k = 0; k < kTranslationKeys; ++k) {
    times.push_back(static_cast<float>(k) / (kTranslationKeys - 1));
    shifts.insert(shifts.end(), {static_cast<float>(KeyShift(k)), 0, 0});
  }
  b.AddChannel(0, "wave", 0, "translation", times, shifts);
  return b;
}

// The skinned tube at time t, computed here from the keyframes: the rotation angle is linear
// between keys (slerp about one axis), the shift too.
inline std::vector<float> ExpectedSkinnedFrame(const SkinnedTube& tube, double t) {
  const auto interpolate = [t](int keys, double (*value)(int)) {
    const double x = t * (keys - 1);
    const int k = std::min(static_cast<int>(std::floor(x)), keys - 2);
    return value(k) + (x - k) * (value(k + 1) - value(k));
  };
  const double angle = interpolate(kRotationKeys, KeyAngle);
  const double shift = interpolate(kTranslationKeys, KeyShift);
  const Eigen::Affine3d root(Eigen::Translation3d(shift, 0, 0));
  const Eigen::Affine3d upper = root * Eigen::Translation3d(0, tube.joint_height, 0) *
                                Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) *
                                Eigen::Translation3d(0, -tube.joint_height, 0);
  std::vector<float> out;
  for (size_t v = 0; v < tube.positions.size() / 3; ++v) {
    const Eigen::Vector3d x(tube.positions[3 * v], tube.positions[3 * v + 1],
                            tube.positions[3 * v + 2]);
    const Eigen::Vector3d y =
        tube.weights[4 * v] * (root * x) + tube.weights[4 * v + 1] * (upper * x);
    out.insert(out.end(),
               {static_cast<float>(y.x()), static_cast<float>(y.y()), static_cast<float>(y.z())});
  }
  return out;
}

inline DeformingMesh ExpectedSkinnedTube(const SkinnedTube& tube,
                                         const std::vector<double>& times) {
  std::vector<float> positions;
  for (double t : times) {
    const std::vector<float> frame = ExpectedSkinnedFrame(tube, t);
    positions.insert(positions.end(), frame.begin(), frame.end());
  }
  TriangleMatrix triangles(tube.indices.size() / 3, 3);
  for (size_t k = 0; k < tube.indices.size(); ++k) triangles(k / 3, k % 3) = tube.indices[k];
  absl::StatusOr<DeformingMesh> mesh = DeformingMesh::Create(
      std::move(triangles), static_cast<int>(tube.positions.size() / 3), positions, "expected");
  EXPECT_THAT(mesh, IsOk());
  return *std::move(mesh);
}

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_CORE_IO_SKINNED_TUBE_H_
