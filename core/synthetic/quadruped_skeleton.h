// Skeleton constants and unit helpers shared by the quadruped's source files: quadruped.cc
// (skeleton and animation), quadruped_gait.cc (pose curves) and quadruped_rig.cc (surface and
// skin). Internal to gallop_synthetic; quadruped.h is the interface.
#ifndef GALLOP_CORE_SYNTHETIC_QUADRUPED_SKELETON_H_
#define GALLOP_CORE_SYNTHETIC_QUADRUPED_SKELETON_H_

#include <array>
#include <numbers>

#include "core/synthetic/quadruped.h"

namespace gallop::synthetic::quadruped_internal {

inline double Rad(double degrees) { return degrees * std::numbers::pi / 180.0; }

// The index of `j` in per-joint arrays.
constexpr int J(Joint j) { return static_cast<int>(j); }

// Legs in the order hind-left, hind-right, front-left, front-right.
inline constexpr std::array<Joint, 4> kUpperJoint = {Joint::kHipLeft, Joint::kHipRight,
                                                     Joint::kShoulderLeft, Joint::kShoulderRight};
inline constexpr std::array<Joint, 4> kLowerJoint = {Joint::kKneeLeft, Joint::kKneeRight,
                                                     Joint::kElbowLeft, Joint::kElbowRight};

}  // namespace gallop::synthetic::quadruped_internal

#endif  // GALLOP_CORE_SYNTHETIC_QUADRUPED_SKELETON_H_
