// A deterministic jointed tube: a triangulated cylinder bent at one or more joints by linear blend
// ("smooth") skinning, each joint following a piecewise-linear bend-angle schedule over frames.
// It reproduces the thesis' synthetic 'bending-cylinder' animations (Figures 3-11, 5-6, 5-20,
// 5-21 and 5-22) for tests and demos. Cost O(M V) to generate.
#ifndef GALLOP_CORE_SYNTHETIC_TUBE_H_
#define GALLOP_CORE_SYNTHETIC_TUBE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/types.h"

namespace gallop::synthetic {

// One key of a bend-angle schedule: at `frame` the joint is bent by `angle_deg` degrees.
struct BendKey {
  int frame = 0;
  double angle_deg = 0;
};

struct TubeJoint {
  // Position of the joint along the tube axis, in (0, length) (the tube's units).
  double height = 6;
  // Skinning weights blend from the bone below to the bone above (smoothstep) over
  // [height - blend_half_width, height + blend_half_width]; > 0. Default 1.5.
  double blend_half_width = 1.5;
  // Azimuth of the bending plane, in degrees about the axis: 0 bends the tip toward +x, 90
  // toward +y.
  double direction_deg = 0;
  // Keys with strictly ascending frames; the angle is linear between keys and held before the
  // first and after the last. Empty: the joint never bends.
  std::vector<BendKey> schedule;
};

struct TubeOptions {
  // Tube radius and length (along +z from z = 0), > 0. Defaults 1 and 12.
  double radius = 1;
  double length = 12;
  // Vertex rings along the axis (>= 2) and vertices per ring (>= 3). Defaults give 3136 triangles.
  int rings = 49;
  int segments = 32;
  // Close both ends with a triangle fan around a centre vertex. Default true.
  bool capped = true;
  // Frames to generate, >= 2. Default 60.
  int num_frames = 60;
  // Joints by ascending height; their blend zones must lie inside (0, length) and be disjoint.
  // The bone below the first joint stays fixed; joint k rotates every bone above it.
  std::vector<TubeJoint> joints;
};

// The angle (degrees) of `schedule` at `frame`, as described at TubeJoint::schedule.
double ScheduledAngle(absl::Span<const BendKey> schedule, int frame);

// The animation `options` describe. Triangles are counter-clockwise seen from outside: ring
// quads (r, k) give triangles 2 (r S + k) and 2 (r S + k) + 1, then the bottom cap fan, then the
// top one. INVALID_ARGUMENT naming the field when options are out of range.
absl::StatusOr<DeformingMesh> MakeTube(const TubeOptions& options);

// Figure 5-20 / 3-11: 60 frames; still (0-10), one middle joint bends to 90 degrees (10-25),
// holds (25-35), unbends (35-50), rests (50-59).
TubeOptions Figure520TubeOptions();
DeformingMesh Figure520Tube();

// Figure 5-22: 60 frames; the upper joint bends from frame 10, the lower one joins at frame 25,
// both reach 90 degrees at frame 40 and stop; the tube then holds still to the end.
TubeOptions Figure522TubeOptions();
DeformingMesh Figure522Tube();

}  // namespace gallop::synthetic

#endif  // GALLOP_CORE_SYNTHETIC_TUBE_H_
