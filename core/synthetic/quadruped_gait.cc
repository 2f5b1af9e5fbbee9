// Gait curves of the quadruped: per-motion joint-angle functions of the gait phase, with the
// seeded amplitude and timing variation. See PoseAt in quadruped.h.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string_view>
#include <vector>

#include "core/synthetic/quadruped.h"
#include "core/synthetic/quadruped_skeleton.h"

namespace gallop::synthetic {
namespace {

using quadruped_internal::J;
using quadruped_internal::kLowerJoint;
using quadruped_internal::kUpperJoint;
using quadruped_internal::Rad;

double Frac(double x) { return x - std::floor(x); }

// splitmix64: a tiny, fully specified generator, so the variation is the same on every
// platform (std:: distributions are not).
uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double SignedUnit(uint64_t& state) {
  return 2.0 * static_cast<double>(SplitMix64(state) >> 11) * 0x1.0p-53 - 1.0;
}

struct Variation {
  std::array<double, kNumJoints> amplitude;
  std::array<double, 4> leg_shift;
  double root_amplitude = 1;
};

Variation MakeVariation(Motion motion, uint64_t seed) {
  Variation v;
  v.amplitude.fill(1.0);
  v.leg_shift.fill(0.0);
  if (seed == 0) return v;
  uint64_t state = seed ^ (0xD1B54A32D192ED03ull * (static_cast<uint64_t>(motion) + 1));
  for (double& a : v.amplitude) a = 1.0 + 0.05 * SignedUnit(state);
  for (double& s : v.leg_shift) s = 0.02 * SignedUnit(state);
  v.root_amplitude = 1.0 + 0.05 * SignedUnit(state);
  return v;
}

void SetPitch(SkeletonPose& pose, Joint joint, double radians) {
  pose.rotation[J(joint)] = Eigen::Vector3d(0, radians, 0);
}

// A symmetric swing: the upper joint swings the foot forward for half a cycle, and the lower
// joint folds the foot back while it swings forward (peak at mid-swing, leg phase 0).
struct Gait {
  std::array<double, 4> offset;  // leg phase offsets, cycles
  double swing_deg;
  double fold_deg;
};

void SwingLegs(const Gait& gait, double phase, const Variation& var, SkeletonPose& pose) {
  for (int leg = 0; leg < 4; ++leg) {
    const double a = 2 * std::numbers::pi * (phase + gait.offset[leg] + var.leg_shift[leg]);
    const double fold = std::max(0.0, std::cos(a));
    SetPitch(pose, kUpperJoint[leg], -Rad(gait.swing_deg) * std::sin(a));
    SetPitch(pose, kLowerJoint[leg], Rad(gait.fold_deg) * fold * fold);
  }
}

// Key phases of the jump (ascending, first 0 and last 1): rest, crouch, push-off, tucked in the
// air, reach to land, absorb, rest. Channels follow a periodic Catmull-Rom spline through the
// keys: C1, and joints keep moving through the keys rather than all stopping at once.
constexpr std::array<double, 7> kJumpKeys = {0.0, 0.2, 0.35, 0.55, 0.75, 0.88, 1.0};

double EvalKeys(const std::array<double, 7>& values, double phase) {
  constexpr int kLast = static_cast<int>(kJumpKeys.size()) - 1;  // key kLast is key 0 again
  const double p = Frac(phase);
  int k = 0;
  while (k + 1 < kLast && p >= kJumpKeys[k + 1]) ++k;
  // Finite-difference slope at key i, wrapping around the cycle.
  auto slope = [&](int i) {
    const int prev = i == 0 ? kLast - 1 : i - 1;
    const int next = i == kLast ? 1 : i + 1;
    const double t_prev = i == 0 ? kJumpKeys[prev] - 1 : kJumpKeys[prev];
    const double t_next = i == kLast ? kJumpKeys[next] + 1 : kJumpKeys[next];
    return (values[next] - values[prev]) / (t_next - t_prev);
  };
  const double h = kJumpKeys[k + 1] - kJumpKeys[k];
  const double t = (p - kJumpKeys[k]) / h;
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * values[k] + (t3 - 2 * t2 + t) * h * slope(k) +
         (-2 * t3 + 3 * t2) * values[k + 1] + (t3 - t2) * h * slope(k + 1);
}

// Jump channels at kJumpKeys, degrees (root height: leg lengths).
constexpr std::array<double, 7> kJumpHindHip = {0, -25, 30, -20, 10, -10, 0};
constexpr std::array<double, 7> kJumpHindKnee = {0, 45, 0, 70, 20, 25, 0};
constexpr std::array<double, 7> kJumpShoulder = {0, -15, -35, -30, -25, 5, 0};
constexpr std::array<double, 7> kJumpElbow = {0, 30, 20, 100, 0, 15, 0};
constexpr std::array<double, 7> kJumpSpine = {0, 5, -8, 8, -4, 3, 0};
constexpr std::array<double, 7> kJumpNeck = {0, -10, -15, 5, -10, 5, 0};
constexpr std::array<double, 7> kJumpHead = {0, 0, -5, 5, 0, 0, 0};
constexpr std::array<double, 7> kJumpTail = {0, 0, 15, 20, 10, 0, 0};
constexpr std::array<double, 7> kJumpRootHeight = {0, -0.12, 0.15, 0.45, 0.10, -0.08, 0};
constexpr std::array<double, 7> kJumpRootPitch = {0, 0, -12, 0, 12, 3, 0};

}  // namespace

std::string_view MotionName(Motion motion) {
  switch (motion) {
    case Motion::kWalk:
      return "walk";
    case Motion::kTrot:
      return "trot";
    case Motion::kGallop:
      return "gallop";
    case Motion::kJump:
      return "jump";
    case Motion::kHeadNod:
      return "head-nod";
    case Motion::kStand:
      return "stand";
  }
  return "unknown";
}

std::optional<Motion> MotionFromName(std::string_view name) {
  for (Motion m : AllMotions()) {
    if (MotionName(m) == name) return m;
  }
  return std::nullopt;
}

std::vector<Motion> AllMotions() {
  return {Motion::kWalk, Motion::kTrot,    Motion::kGallop,
          Motion::kJump, Motion::kHeadNod, Motion::kStand};
}

double NaturalCadenceHz(Motion motion) {
  switch (motion) {
    case Motion::kWalk:
      return 1.0;
    case Motion::kTrot:
      return 1.5;
    case Motion::kGallop:
      return 2.0;
    case Motion::kJump:
      return 0.6;
    case Motion::kHeadNod:
      return 0.8;
    case Motion::kStand:
      return 1.0;
  }
  return 1.0;
}

SkeletonPose PoseAt(Motion motion, double phase, uint64_t seed) {
  SkeletonPose pose;
  const Variation var = MakeVariation(motion, seed);
  const double p = Frac(phase);
  const double w = 2 * std::numbers::pi * p;
  switch (motion) {
    case Motion::kWalk:
      // Four-beat lateral sequence: hind left, front left, hind right, front right.
      SwingLegs({{0.0, 0.5, 0.75, 0.25}, 20, 30}, p, var, pose);
      SetPitch(pose, Joint::kNeck, Rad(4) * std::sin(2 * w));
      pose.rotation[J(Joint::kTail)] = Eigen::Vector3d(0, 0, Rad(5) * std::sin(w));
      pose.root_translation.z() = 0.01 * std::cos(2 * w);
      break;
    case Motion::kTrot:
      // Diagonal pairs in phase: hind left with front right, hind right with front left.
      SwingLegs({{0.0, 0.5, 0.5, 0.0}, 25, 45}, p, var, pose);
      SetPitch(pose, Joint::kNeck, Rad(3) * std::sin(2 * w + 0.5));
      pose.rotation[J(Joint::kTail)] = Eigen::Vector3d(0, Rad(6) * std::sin(2 * w), 0);
      pose.root_translation.z() = 0.025 * std::cos(2 * w);
      break;
    case Motion::kGallop:
      // Transverse gallop: the hind pair then the front pair, each nearly in phase; the spine
      // rounds while the legs gather under the body and the neck counters it.
      SwingLegs({{0.1, 0.0, 0.55, 0.45}, 35, 55}, p, var, pose);
      SetPitch(pose, Joint::kSpineFront, Rad(8) * std::sin(w));
      SetPitch(pose, Joint::kSpineRear, -Rad(8) * std::sin(w));
      SetPitch(pose, Joint::kNeck, -Rad(12) * std::sin(w));
      SetPitch(pose, Joint::kHead, Rad(6) * std::sin(w - 0.8));
      SetPitch(pose, Joint::kTail, Rad(15) * std::sin(w + 1.0));
      SetPitch(pose, Joint::kRoot, Rad(5) * std::cos(w));
      pose.root_translation.z() = 0.06 * std::sin(w + 0.6);
      break;
    case Motion::kJump: {
      for (int leg = 0; leg < 4; ++leg) {
        const double q = p + var.leg_shift[leg];
        const bool hind = leg < 2;
        SetPitch(pose, kUpperJoint[leg], Rad(EvalKeys(hind ? kJumpHindHip : kJumpShoulder, q)));
        SetPitch(pose, kLowerJoint[leg], Rad(EvalKeys(hind ? kJumpHindKnee : kJumpElbow, q)));
      }
      SetPitch(pose, Joint::kSpineFront, Rad(EvalKeys(kJumpSpine, p)));
      SetPitch(pose, Joint::kSpineRear, -Rad(EvalKeys(kJumpSpine, p)));
      SetPitch(pose, Joint::kNeck, Rad(EvalKeys(kJumpNeck, p)));
      SetPitch(pose, Joint::kHead, Rad(EvalKeys(kJumpHead, p)));
      SetPitch(pose, Joint::kTail, Rad(EvalKeys(kJumpTail, p)));
      SetPitch(pose, Joint::kRoot, Rad(EvalKeys(kJumpRootPitch, p)));
      pose.root_translation.z() = EvalKeys(kJumpRootHeight, p);
      break;
    }
    case Motion::kHeadNod:
      SetPitch(pose, Joint::kNeck, Rad(18) * std::sin(w));
      SetPitch(pose, Joint::kHead, Rad(14) * std::sin(w - 0.5 * std::numbers::pi));
      break;
    case Motion::kStand:
      break;
  }
  for (int j = 0; j < kNumJoints; ++j) pose.rotation[j] *= var.amplitude[j];
  pose.root_translation *= var.root_amplitude;
  return pose;
}

}  // namespace gallop::synthetic
