// Jointed tube generator; see tube.h. Bones form a chain from the base: bone k's transform is
// T_k = T_{k-1} * Rot(pivot_k, angle_k), so bending a lower joint carries every joint above it.
// Each vertex blends at most two neighbouring bones with a smoothstep weight over the blend zone
// of the joint between them (linear blend skinning, as Maya's smooth bind), so the joint region
// deforms while the rest of the tube moves rigidly. O(M V) time.
#include "core/synthetic/tube.h"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace gallop::synthetic {
namespace {

constexpr double kDegree = std::numbers::pi / 180;

double SmoothStep(double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  return x * x * (3 - 2 * x);
}

absl::Status Validate(const TubeOptions& o) {
  if (!(o.radius > 0) || !(o.length > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("tube: radius ", o.radius, " and length ", o.length, " must be > 0"));
  }
  if (o.rings < 2 || o.segments < 3) {
    return absl::InvalidArgumentError(absl::StrCat("tube: rings ", o.rings, " must be >= 2 and ",
                                                   "segments ", o.segments, " >= 3"));
  }
  if (o.num_frames < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("tube: num_frames ", o.num_frames, " must be >= 2"));
  }
  double previous_top = 0;
  for (size_t j = 0; j < o.joints.size(); ++j) {
    const TubeJoint& joint = o.joints[j];
    if (!(joint.blend_half_width > 0)) {
      return absl::InvalidArgumentError(absl::StrCat("tube: joint ", j, " blend_half_width ",
                                                     joint.blend_half_width, " must be > 0"));
    }
    const double bottom = joint.height - joint.blend_half_width;
    const double top = joint.height + joint.blend_half_width;
    if (!(bottom > previous_top) || !(top < o.length)) {
      return absl::InvalidArgumentError(
          absl::StrCat("tube: joint ", j, " blend zone [", bottom, ", ", top,
                       "] must lie inside (0, length) above the previous joint's zone (ending at ",
                       previous_top, ")"));
    }
    previous_top = top;
    for (size_t k = 1; k < joint.schedule.size(); ++k) {
      if (joint.schedule[k].frame <= joint.schedule[k - 1].frame) {
        return absl::InvalidArgumentError(absl::StrCat(
            "tube: joint ", j, " schedule key ", k, " (frame ", joint.schedule[k].frame,
            ") does not follow frame ", joint.schedule[k - 1].frame));
      }
    }
  }
  return absl::OkStatus();
}

DeformingMesh MustMake(const TubeOptions& options) {
  absl::StatusOr<DeformingMesh> mesh = MakeTube(options);
  assert(mesh.ok() && "preset tube options are valid");
  return *std::move(mesh);
}

}  // namespace

double ScheduledAngle(absl::Span<const BendKey> schedule, int frame) {
  if (schedule.empty()) return 0;
  if (frame <= schedule.front().frame) return schedule.front().angle_deg;
  if (frame >= schedule.back().frame) return schedule.back().angle_deg;
  size_t k = 1;
  while (schedule[k].frame < frame) ++k;
  const BendKey& a = schedule[k - 1];
  const BendKey& b = schedule[k];
  const double t = static_cast<double>(frame - a.frame) / (b.frame - a.frame);
  return a.angle_deg + t * (b.angle_deg - a.angle_deg);
}

absl::StatusOr<DeformingMesh> MakeTube(const TubeOptions& options) {
  if (absl::Status s = Validate(options); !s.ok()) return s;
  const int rings = options.rings;
  const int segs = options.segments;
  const int num_joints = static_cast<int>(options.joints.size());

  std::vector<Eigen::Vector3d> rest;
  rest.reserve(static_cast<size_t>(rings) * segs + 2);
  for (int r = 0; r < rings; ++r) {
    const double z = options.length * r / (rings - 1);
    for (int k = 0; k < segs; ++k) {
      const double phi = 2 * std::numbers::pi * k / segs;
      rest.emplace_back(options.radius * std::cos(phi), options.radius * std::sin(phi), z);
    }
  }
  if (options.capped) {
    rest.emplace_back(0, 0, 0);
    rest.emplace_back(0, 0, options.length);
  }
  const int num_vertices = static_cast<int>(rest.size());

  const int ring_triangles = 2 * (rings - 1) * segs;
  TriangleMatrix triangles(ring_triangles + (options.capped ? 2 * segs : 0), 3);
  auto id = [segs](int r, int k) { return r * segs + (k % segs); };
  for (int r = 0; r + 1 < rings; ++r) {
    for (int k = 0; k < segs; ++k) {
      const int t = 2 * (r * segs + k);
      triangles.row(t) << id(r, k), id(r, k + 1), id(r + 1, k + 1);
      triangles.row(t + 1) << id(r, k), id(r + 1, k + 1), id(r + 1, k);
    }
  }
  if (options.capped) {
    const int bottom = rings * segs, top = bottom + 1;
    for (int k = 0; k < segs; ++k) {
      triangles.row(ring_triangles + k) << bottom, id(0, k + 1), id(0, k);
      triangles.row(ring_triangles + segs + k) << top, id(rings - 1, k), id(rings - 1, k + 1);
    }
  }

  // Per vertex: the lower of its (at most two) bones and the weight of the bone above it.
  std::vector<int> lower_bone(static_cast<size_t>(num_vertices), 0);
  std::vector<double> upper_weight(static_cast<size_t>(num_vertices), 0);
  for (int v = 0; v < num_vertices; ++v) {
    const double z = rest[v].z();
    int bone = 0;
    double w = 0;
    for (int j = 0; j < num_joints; ++j) {
      const TubeJoint& joint = options.joints[j];
      const double s =
          SmoothStep((z - (joint.height - joint.blend_half_width)) / (2 * joint.blend_half_width));
      if (s >= 1) {
        bone = j + 1;  // fully above joint j
        w = 0;
      } else if (s > 0) {
        bone = j;
        w = s;
      }
    }
    lower_bone[v] = bone;
    upper_weight[v] = w;
  }

  std::vector<float> positions(static_cast<size_t>(options.num_frames) * num_vertices * 3);
  std::vector<Eigen::Affine3d> bones(static_cast<size_t>(num_joints) + 1);
  for (int f = 0; f < options.num_frames; ++f) {
    bones[0] = Eigen::Affine3d::Identity();
    for (int j = 0; j < num_joints; ++j) {
      const TubeJoint& joint = options.joints[j];
      const double angle = ScheduledAngle(joint.schedule, f) * kDegree;
      const double dir = joint.direction_deg * kDegree;
      // Rotating +z toward (cos dir, sin dir, 0) is a rotation about z x direction.
      const Eigen::Vector3d axis(-std::sin(dir), std::cos(dir), 0);
      const Eigen::Vector3d pivot(0, 0, joint.height);
      Eigen::Affine3d local = Eigen::Affine3d::Identity();
      local.translate(pivot).rotate(Eigen::AngleAxisd(angle, axis));
      local.translate(-pivot);
      bones[j + 1] = bones[j] * local;
    }
    float* out = positions.data() + static_cast<size_t>(f) * num_vertices * 3;
    for (int v = 0; v < num_vertices; ++v) {
      const int b = lower_bone[v];
      const double w = upper_weight[v];
      Eigen::Vector3d p = bones[b] * rest[v];
      if (w > 0) p = (1 - w) * p + w * (bones[b + 1] * rest[v]);
      for (int c = 0; c < 3; ++c) out[3 * v + c] = static_cast<float>(p[c]);
    }
  }
  return DeformingMesh::Create(std::move(triangles), num_vertices, std::move(positions),
                               "synthetic tube");
}

TubeOptions Figure520TubeOptions() {
  TubeOptions o;
  TubeJoint joint;
  joint.height = 6;
  joint.schedule = {{0, 0}, {10, 0}, {25, 90}, {35, 90}, {50, 0}};
  o.joints = {joint};
  return o;
}

DeformingMesh Figure520Tube() { return MustMake(Figure520TubeOptions()); }

TubeOptions Figure522TubeOptions() {
  TubeOptions o;
  TubeJoint lower;
  lower.height = 4;
  lower.schedule = {{0, 0}, {25, 0}, {40, 90}};
  TubeJoint upper;
  upper.height = 8;
  upper.schedule = {{0, 0}, {10, 0}, {40, 90}};
  o.joints = {lower, upper};
  return o;
}

DeformingMesh Figure522Tube() { return MustMake(Figure522TubeOptions()); }

}  // namespace gallop::synthetic
