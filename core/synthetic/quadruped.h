// A procedural, deterministic quadruped skinned to a fixed 14-joint skeleton with linear blend
// skinning, animated by gait-phase joint-angle curves: the project's ground truth for "same
// motion, different shape". The surface is one closed, consistently oriented genus-0 triangle
// mesh: an elliptic capsule torso whose grid patches are cut out and replaced by swept tubes
// (legs with a knee, neck + head, tail) sharing the patch boundary as their first ring. Weights
// blend only across short zones around each joint, so the segments between joints move rigidly
// (zero strain) and deformation concentrates at the joints (Luo's thesis §3.2-3.3 relies on this
// contrast). Building a rig costs O(V); animating costs O(M V), frames in parallel.
#ifndef GALLOP_CORE_SYNTHETIC_QUADRUPED_H_
#define GALLOP_CORE_SYNTHETIC_QUADRUPED_H_

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/synthetic/skinning.h"
#include "core/types.h"

namespace gallop::synthetic {

enum class Motion { kWalk, kTrot, kGallop, kJump, kHeadNod, kStand };

// "walk", "trot", "gallop", "jump", "head-nod", "stand".
std::string_view MotionName(Motion motion);
// The inverse of MotionName; nullopt for any other string.
std::optional<Motion> MotionFromName(std::string_view name);
// Every motion, in enum order.
std::vector<Motion> AllMotions();
// Cycles per second a real animal of this kind would use (walk 1, trot 1.5, gallop 2, jump 0.6,
// head-nod 0.8, stand 1); used when QuadrupedOptions::cycles <= 0.
double NaturalCadenceHz(Motion motion);

// The skeleton every body shares. Hind legs: hip and knee; front legs: shoulder and elbow.
enum class Joint : int {
  kRoot,
  kSpineRear,
  kSpineFront,
  kNeck,
  kHead,
  kTail,
  kHipLeft,
  kKneeLeft,
  kHipRight,
  kKneeRight,
  kShoulderLeft,
  kElbowLeft,
  kShoulderRight,
  kElbowRight,
};
inline constexpr int kNumJoints = 14;
// "root", "spine-rear", ..., "elbow-right".
std::string_view JointName(Joint joint);
// Index of the parent joint; -1 for the root. Parents precede children in enum order.
int JointParent(int joint);

// Which part of the surface a vertex was built for (torso vertices include the rings the limbs
// are stitched to).
enum class BodyPart : int8_t {
  kTorso,
  kNeck,
  kHead,
  kTail,
  kHindLeftLeg,
  kHindRightLeg,
  kFrontLeftLeg,
  kFrontRightLeg,
};

// Proportions and resolution of one body. Lengths in metres (any unit works: the analysis is
// invariant to one uniform scale). Frame: x forward, y to the animal's left, z up, ground z = 0.
struct BodyShape {
  std::string name = "horse";
  // Length of the cylindrical part of the torso; each end adds a half-ellipsoid cap of depth
  // torso_radius. > 0.
  double torso_length = 1.0;
  // Vertical half-height of the torso cross-section. > 0.
  double torso_radius = 0.34;
  // Lateral half-width as a fraction of torso_radius, in (0.3, 2].
  double torso_width = 0.85;
  // Hip (and shoulder) joint height above the ground = length of a straight leg. > 0.
  double leg_length = 1.0;
  // Radius of the lower leg; the thigh starts at about 1.7 times this. > 0.
  double leg_radius = 0.055;
  // Knee (elbow) position as a fraction of leg_length below the hip, in [0.2, 0.8].
  double knee_fraction = 0.5;
  // Neck from its root joint inside the torso to the head joint. > 0.
  double neck_length = 0.8;
  // Neck radius at its base; it tapers to 0.6 times this at the head. > 0.
  double neck_radius = 0.17;
  // Neck elevation above the horizontal, degrees, in [10, 85].
  double neck_elevation_deg = 50;
  // Head joint to muzzle tip. > 0.
  double head_length = 0.55;
  // Largest head radius (the cranium). > 0.
  double head_radius = 0.12;
  // Head axis angle to the horizontal, degrees, in [-85, 30] (negative: muzzle down).
  double head_pitch_deg = -40;
  // Tail length outside the body, approximately (it leaves the rump straight, then droops). > 0.
  double tail_length = 0.6;
  // Tail radius. > 0.
  double tail_radius = 0.045;

  // Resolution. Vertices around the torso: even, >= 8.
  int torso_segments = 32;
  // Ring intervals along the cylindrical part of the torso, >= 2.
  int torso_rings = 20;
  // Rings on each torso end cap, >= 1.
  int cap_rings = 6;
  // Rings along each leg (exit to hoof), >= 3.
  int leg_rings = 14;
  // Rings along the neck and along the head, >= 2 each.
  int neck_rings = 10;
  int head_rings = 8;
  // Rings along the tail, >= 2.
  int tail_rings = 7;
};

// At least five bodies with different proportions and different resolutions, hence different
// vertex and triangle counts (1.5k to 6k triangles): "pony", "horse", "greyhound", "dachshund",
// "giraffe", in that order.
std::vector<BodyShape> StandardBodies();
// The standard body of that name; nullopt when there is none.
std::optional<BodyShape> FindStandardBody(std::string_view name);

// A pose of the shared skeleton, independent of any body.
struct SkeletonPose {
  // Per joint (indexed by Joint), its local rotation as a rotation vector (unit axis times angle
  // in radians) in the body frame, applied about the joint's bind position after its parent's
  // transform. Positive rotation about +y swings a leg backward, pitches the head down and
  // lifts the tail.
  std::array<Eigen::Vector3d, kNumJoints> rotation;
  // Root translation in leg lengths (so the same pose moves every body alike), body frame.
  Eigen::Vector3d root_translation = Eigen::Vector3d::Zero();

  SkeletonPose() {
    for (Eigen::Vector3d& r : rotation) r.setZero();
  }
};

// The pose of `motion` at gait phase `phase` (cycles; only its fractional part matters, so the
// curves are 1-periodic). Depends on nothing but its arguments: every body gets the same joint
// angles. seed 0 gives the canonical curves; any other seed scales each joint's amplitude by a
// deterministic factor in [0.95, 1.05] and shifts each leg's timing by up to +-0.02 cycles.
// kStand is the rest pose (all zero) and kHeadNod moves only kNeck and kHead, for every seed.
SkeletonPose PoseAt(Motion motion, double phase, uint64_t seed = 1);

// The bind-pose surface of one body, its skeleton and its skin.
struct QuadrupedRig {
  std::string body;
  // N x 3, outward (counter-clockwise seen from outside); one closed edge-connected component.
  TriangleMatrix triangles;
  // V bind positions, ground at z = 0.
  std::vector<Eigen::Vector3d> bind_positions;
  // V skins; a vertex with a single influence moves rigidly with that joint.
  std::vector<SkinInfluences> skin;
  // V part labels.
  std::vector<BodyPart> part;
  // Bind position of each joint (indexed by Joint). Bind orientations are the identity.
  std::array<Eigen::Vector3d, kNumJoints> joint_positions;
  // Length unit of SkeletonPose::root_translation (= BodyShape::leg_length).
  double leg_length = 1;
};

// Builds the rig. INVALID_ARGUMENT (message names the body and the field) for a field outside
// its documented range, or proportions for which limb attachment patches would touch.
absl::StatusOr<QuadrupedRig> BuildQuadrupedRig(const BodyShape& body);

// The skinning transform of each joint (world pose times inverse bind pose) for `pose`. Pure.
std::array<Eigen::Affine3d, kNumJoints> SkinningTransforms(const QuadrupedRig& rig,
                                                           const SkeletonPose& pose);

struct QuadrupedOptions {
  // Number of frames, >= 2.
  int frames = 60;
  // Frames per second, > 0. Only used when cycles <= 0.
  double frame_rate = 30;
  // Gait cycles over the clip (frame f is at phase `phase + cycles * f / frames`, so an integer
  // count loops seamlessly). <= 0: frames / frame_rate * NaturalCadenceHz(motion).
  double cycles = 2;
  // Variation seed passed to PoseAt (0 = canonical curves). Default 1.
  uint64_t seed = 1;
  // Gait phase of frame 0, in cycles. Default 0.
  double phase = 0;
  // Forward root travel per cycle, in leg lengths. 0 (default) animates in place; travel is a
  // rigid translation of the whole body and does not change any strain.
  double travel = 0;
};

// Gait phase (cycles, not reduced) of `frame` under `options` for `motion`.
double FramePhase(Motion motion, const QuadrupedOptions& options, int frame);

// options.frames frames of the rig posed by PoseAt(motion, FramePhase(...), options.seed), plus
// the travel. Deterministic: the same rig and options give bit-identical positions (frames are
// computed in parallel but independently). Source "synthetic:<body>-<motion>".
// INVALID_ARGUMENT for options outside their ranges.
absl::StatusOr<DeformingMesh> AnimateQuadruped(const QuadrupedRig& rig, Motion motion,
                                               const QuadrupedOptions& options = {});

// BuildQuadrupedRig + AnimateQuadruped.
absl::StatusOr<DeformingMesh> GenerateQuadruped(const BodyShape& body, Motion motion,
                                                const QuadrupedOptions& options = {});

}  // namespace gallop::synthetic

#endif  // GALLOP_CORE_SYNTHETIC_QUADRUPED_H_
