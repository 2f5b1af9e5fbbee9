// The quadruped's skeleton and animation: joint names and parents, skinning transforms, and the
// frames of a rig posed along a gait. The rig is built in quadruped_rig.cc, the poses come from
// quadruped_gait.cc and the standard bodies from quadruped_bodies.cc. Each frame is one O(V)
// skinning pass.
#include "core/synthetic/quadruped.h"

#include <array>
#include <cassert>
#include <cmath>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "core/synthetic/quadruped_skeleton.h"

namespace gallop::synthetic {
namespace {

using quadruped_internal::J;

constexpr std::array<int, kNumJoints> kParents = {
    -1,                        // root
    J(Joint::kRoot),           // spine-rear
    J(Joint::kRoot),           // spine-front
    J(Joint::kSpineFront),     // neck
    J(Joint::kNeck),           // head
    J(Joint::kSpineRear),      // tail
    J(Joint::kSpineRear),      // hip-left
    J(Joint::kHipLeft),        // knee-left
    J(Joint::kSpineRear),      // hip-right
    J(Joint::kHipRight),       // knee-right
    J(Joint::kSpineFront),     // shoulder-left
    J(Joint::kShoulderLeft),   // elbow-left
    J(Joint::kSpineFront),     // shoulder-right
    J(Joint::kShoulderRight),  // elbow-right
};

absl::Status ValidateOptions(const QuadrupedOptions& o) {
  if (o.frames < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("quadruped options: frames is ", o.frames, ", expected >= 2"));
  }
  if (!(o.frame_rate > 0) || !std::isfinite(o.frame_rate)) {
    return absl::InvalidArgumentError(absl::StrCat("quadruped options: frame_rate is ",
                                                   o.frame_rate, ", expected a finite value > 0"));
  }
  if (!std::isfinite(o.cycles) || !std::isfinite(o.phase) || !std::isfinite(o.travel)) {
    return absl::InvalidArgumentError("quadruped options: cycles, phase and travel must be finite");
  }
  return absl::OkStatus();
}

}  // namespace

std::string_view JointName(Joint joint) {
  static constexpr std::array<std::string_view, kNumJoints> kNames = {
      "root",          "spine-rear", "spine-front",    "neck",       "head",
      "tail",          "hip-left",   "knee-left",      "hip-right",  "knee-right",
      "shoulder-left", "elbow-left", "shoulder-right", "elbow-right"};
  return kNames[J(joint)];
}

int JointParent(int joint) {
  assert(joint >= 0 && joint < kNumJoints);
  return kParents[joint];
}

std::array<Eigen::Affine3d, kNumJoints> SkinningTransforms(const QuadrupedRig& rig,
                                                           const SkeletonPose& pose) {
  std::array<Eigen::Affine3d, kNumJoints> world;
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector3d& r = pose.rotation[j];
    const double angle = r.norm();
    // Bind orientations are the identity, so the skinning transform is the rotation about the
    // joint's bind position composed with the parent's. A zero angle gives exactly the
    // identity, which keeps still parts bit-identical across frames.
    Eigen::Affine3d local = Eigen::Affine3d::Identity();
    if (angle > 0) {
      const Eigen::Matrix3d rot = Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
      local.linear() = rot;
      local.translation() = rig.joint_positions[j] - rot * rig.joint_positions[j];
    }
    if (kParents[j] < 0) {
      Eigen::Affine3d shift = Eigen::Affine3d::Identity();
      shift.translation() = rig.leg_length * pose.root_translation;
      world[j] = shift * local;
    } else {
      world[j] = world[kParents[j]] * local;
    }
  }
  return world;
}

double FramePhase(Motion motion, const QuadrupedOptions& options, int frame) {
  const double cycles = options.cycles > 0
                            ? options.cycles
                            : options.frames / options.frame_rate * NaturalCadenceHz(motion);
  return options.phase + cycles * frame / options.frames;
}

absl::StatusOr<DeformingMesh> AnimateQuadruped(const QuadrupedRig& rig, Motion motion,
                                               const QuadrupedOptions& options) {
  GALLOP_RETURN_IF_ERROR(ValidateOptions(options));
  const int num_vertices = static_cast<int>(rig.bind_positions.size());
  const size_t frame_floats = static_cast<size_t>(num_vertices) * 3;
  std::vector<float> positions(frame_floats * options.frames);
  // A frame is a few microseconds of work; threads only pay off for long or dense clips.
  const bool parallel = static_cast<int64_t>(options.frames) * num_vertices >= (int64_t{1} << 20);
#pragma omp parallel for schedule(static) if (parallel)
  for (int f = 0; f < options.frames; ++f) {
    const double phase = FramePhase(motion, options, f);
    SkeletonPose pose = PoseAt(motion, phase, options.seed);
    pose.root_translation.x() += options.travel * (phase - options.phase);
    const std::array<Eigen::Affine3d, kNumJoints> transforms = SkinningTransforms(rig, pose);
    SkinVertices(rig.bind_positions, rig.skin, transforms,
                 absl::MakeSpan(positions.data() + f * frame_floats, frame_floats));
  }
  return DeformingMesh::Create(
      rig.triangles, num_vertices, std::move(positions),
      absl::StrCat("synthetic:", rig.body, "-", std::string(MotionName(motion))));
}

absl::StatusOr<DeformingMesh> GenerateQuadruped(const BodyShape& body, Motion motion,
                                                const QuadrupedOptions& options) {
  GALLOP_RETURN_IF_ERROR(ValidateOptions(options));
  GALLOP_ASSIGN_OR_RETURN(QuadrupedRig rig, BuildQuadrupedRig(body));
  return AnimateQuadruped(rig, motion, options);
}

}  // namespace gallop::synthetic
