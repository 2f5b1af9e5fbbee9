// Rig construction of the quadruped: capsule torso grid, limb tubes stitched into cut-out grid
// patches, LBS weights blended over short zones around each joint. See BuildQuadrupedRig in
// quadruped.h. O(V + N).
#include <algorithm>
#include <cassert>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/status_macros.h"
#include "core/synthetic/quadruped.h"
#include "core/synthetic/quadruped_skeleton.h"

namespace gallop::synthetic {
namespace {

using quadruped_internal::J;
using quadruped_internal::kLowerJoint;
using quadruped_internal::kUpperJoint;
using quadruped_internal::Rad;

double Smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}
int Mod(int a, int n) { return ((a % n) + n) % n; }

constexpr std::array<BodyPart, 4> kLegPart = {BodyPart::kHindLeftLeg, BodyPart::kHindRightLeg,
                                              BodyPart::kFrontLeftLeg, BodyPart::kFrontRightLeg};
constexpr std::array<const char*, 4> kLegName = {"hind left leg", "hind right leg",
                                                 "front left leg", "front right leg"};

// The torso: rings along x (rear pole to front pole), vertex j of a ring at angle 2 pi j / S
// from straight down, turning towards +y (counter-clockwise about +x).
struct TorsoGrid {
  int segments = 0;
  int rings = 0;
  double half_length = 0;
  double cap_depth = 0;
  double ry = 0, rz = 0, z_axis = 0;
  std::vector<double> x, scale;

  int Vertex(int k, int j) const { return k * segments + Mod(j, segments); }
  int RearPole() const { return rings * segments; }
  int FrontPole() const { return rings * segments + 1; }
  double Angle(int j) const { return 2 * std::numbers::pi * j / segments; }
  Eigen::Vector3d RingPoint(int k, int j) const {
    const double a = Angle(j);
    return {x[k], ry * scale[k] * std::sin(a), z_axis - rz * scale[k] * std::cos(a)};
  }
  double ScaleAt(double px) const {
    const double u = (std::abs(px) - half_length) / cap_depth;
    if (u <= 0) return 1;
    if (u >= 1) return 0;
    return std::sqrt(1 - u * u);
  }
  bool Inside(const Eigen::Vector3d& p) const {
    const double s = ScaleAt(p.x());
    if (s <= 0) return false;
    const double y = p.y() / (ry * s), z = (p.z() - z_axis) / (rz * s);
    return y * y + z * z < 1;
  }
  // Angle of (y, z) in the ring parametrisation, in (-pi, pi].
  double AngleOf(const Eigen::Vector3d& p) const {
    return std::atan2(p.y() / ry, -(p.z() - z_axis) / rz);
  }
};

// A densely sampled planar centreline in the x-z plane (every limb of the body lies in a plane
// parallel to it), parametrised by arc length and extended linearly past both ends.
class Centerline {
 public:
  void Append(const Eigen::Vector3d& p) {
    if (!points_.empty()) {
      const double d = (p - points_.back()).norm();
      if (d <= 0) return;
      s_.push_back(s_.back() + d);
    } else {
      s_.push_back(0);
    }
    points_.push_back(p);
  }
  void AppendLine(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int samples) {
    for (int i = 0; i <= samples; ++i) Append(a + (b - a) * (static_cast<double>(i) / samples));
  }
  // The quadratic Bezier a-c-b over its parameter range [t0, t1].
  void AppendBezier(const Eigen::Vector3d& a, const Eigen::Vector3d& c, const Eigen::Vector3d& b,
                    double t0, double t1, int samples) {
    for (int i = 0; i <= samples; ++i) {
      const double t = t0 + (t1 - t0) * i / samples;
      Append((1 - t) * (1 - t) * a + 2 * (1 - t) * t * c + t * t * b);
    }
  }
  double length() const { return s_.back(); }

  Eigen::Vector3d Point(double s) const {
    const size_t n = points_.size();
    if (s <= 0) return points_[0] + s * (points_[1] - points_[0]).normalized();
    if (s >= s_.back()) {
      return points_[n - 1] + (s - s_.back()) * (points_[n - 1] - points_[n - 2]).normalized();
    }
    const size_t i = std::upper_bound(s_.begin(), s_.end(), s) - s_.begin();  // s_[i-1] <= s
    const double t = (s - s_[i - 1]) / (s_[i] - s_[i - 1]);
    return points_[i - 1] + t * (points_[i] - points_[i - 1]);
  }
  Eigen::Vector3d Tangent(double s) const {
    const double h = 1e-4 * s_.back();
    return (Point(s + h) - Point(s - h)).normalized();
  }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> s_;
};

struct Patch {
  int k0 = 0, k1 = 0, j0 = 0, j1 = 0;  // quads k in [k0, k1), j in [j0, j1) (mod segments)
};

// Blend zone of one joint along a tube: its weight rises from 0 at center - half_width to 1 at
// center + half_width.
struct Blend {
  int joint;
  double center;
  double half_width;
};

struct TubeSpec {
  std::string name;
  const Centerline* line = nullptr;
  double s_exit = 0;                     // where the centreline leaves the torso
  std::vector<double> ring_s;            // rings after the stitched one, ascending
  std::function<double(double)> radius;  // radius at arc length s
  bool round_cap = false;                // else a flat sole
  SkinInfluences parent;                 // torso skin where the tube leaves it
  std::vector<Blend> blends;             // in chain order, non-overlapping
  std::function<BodyPart(double)> part;
};

double PiecewiseLinear(const std::vector<std::pair<double, double>>& keys, double s) {
  if (s <= keys.front().first) return keys.front().second;
  for (size_t i = 1; i < keys.size(); ++i) {
    if (s <= keys[i].first) {
      const double t = (s - keys[i - 1].first) / (keys[i].first - keys[i - 1].first);
      return keys[i - 1].second + t * (keys[i].second - keys[i - 1].second);
    }
  }
  return keys.back().second;
}

// The largest of `rings` at or before s; rings.front() when none is.
double LastRingBefore(const std::vector<double>& rings, double s) {
  double best = rings.front();
  for (double r : rings) {
    if (r <= s) best = std::max(best, r);
  }
  return best;
}

std::vector<double> Linspace(double a, double b, int n) {
  std::vector<double> out(n);
  for (int i = 0; i < n; ++i) out[i] = a + (b - a) * i / (n - 1);
  return out;
}

class RigBuilder {
 public:
  RigBuilder(const BodyShape& body, TorsoGrid grid) : body_(body), grid_(std::move(grid)) {}

  // Builds the whole rig into `rig`, once per builder. INVALID_ARGUMENT (naming the body) for
  // proportions whose limbs cannot be attached to the torso grid.
  absl::Status Build(QuadrupedRig& rig);

 private:
  // A limb where it leaves the torso: its centreline, its radius there, the arc length at which
  // the centreline crosses the torso surface and the grid patch the limb's tube replaces.
  struct Attachment {
    std::string name;
    const Centerline* line;
    double radius;
    double s_exit = 0;
    Patch patch;
  };
  // Indices into attachments_: the four legs (in leg order), then these.
  static constexpr int kNeckAttachment = 4;
  static constexpr int kTailAttachment = 5;

  int AddVertex(const Eigen::Vector3d& p, const SkinInfluences& skin, BodyPart part) {
    positions_.push_back(p);
    skin_.push_back(skin);
    part_.push_back(part);
    return static_cast<int>(positions_.size()) - 1;
  }
  // Quad a-b-c-d as two triangles; outward when a->b runs counter-clockwise about the local
  // axis and b->c along it.
  void AddQuad(int a, int b, int c, int d) {
    triangles_.push_back({a, b, c});
    triangles_.push_back({a, c, d});
  }
  absl::Status Error(absl::string_view what) const {
    return absl::InvalidArgumentError(absl::StrCat("body '", body_.name, "': ", what));
  }

  SkinInfluences TorsoSkin(double x) const {
    SkinInfluences s;
    const double front = Smoothstep((x + spine_half_width_) / (2 * spine_half_width_));
    s.Add(J(Joint::kSpineRear), 1 - front);
    s.Add(J(Joint::kSpineFront), front);
    s.Normalize();
    return s;
  }
  SkinInfluences TubeSkin(const TubeSpec& tube, double s) const;

  absl::StatusOr<double> ExitArcLength(const Centerline& line, absl::string_view name) const;
  absl::StatusOr<Patch> FootprintPatch(const Eigen::Vector3d& exit, const Eigen::Vector3d& axis,
                                       double radius, absl::string_view name) const;
  std::vector<int> PatchLoop(const Patch& patch) const;
  absl::Status AddTube(const TubeSpec& tube, std::vector<int> loop);

  // The steps of Build, in order.

  // Adds every torso grid vertex and the two poles, skins still unset; vertices of the patches
  // cut out later stay until ExtractRig drops them.
  void AddTorsoVertices();
  // Sets the root, spine, hip, knee, shoulder and elbow joints and the legs' centrelines.
  void PlaceSpineAndLegs(std::array<Eigen::Vector3d, kNumJoints>& joints);
  // Sets the neck and head joints and the neck-and-head centreline.
  void PlaceNeck(std::array<Eigen::Vector3d, kNumJoints>& joints);
  // Sets the tail joint and the tail centreline; fails when the tail's root lies outside the
  // torso.
  absl::Status PlaceTail(std::array<Eigen::Vector3d, kNumJoints>& joints);
  // Finds where each limb leaves the torso and the grid patch it replaces (attachments_,
  // removed_quad_). Fails when patches share a vertex, since the surface would pinch there.
  // Returns how far from x = 0 the torso is clear of patches (0 when one spans x = 0).
  absl::StatusOr<double> CutAttachmentPatches();
  // Chooses the spine blend width from that clearance and skins the torso vertices.
  void SkinTorso(double x_margin);
  // Adds the torso's quads, except the removed ones, and the fans around both poles.
  void AddTorsoSurface();
  // A tube's spec for attachment `a` with its name, centreline, exit and parent skin set.
  TubeSpec TubeLeaving(const Attachment& a) const;
  // The arc length of a tube's first ring: just past the farthest vertex of `loop` along the
  // axis.
  double FirstRingArcLength(const Attachment& a, const std::vector<int>& loop) const;
  // Sweeps each limb's tube from the boundary of its patch, legs first, then the neck, then the
  // tail; fails when a limb's proportions leave no room for its blends.
  absl::Status AddLimbTubes();
  // The tubes of AddLimbTubes, each starting at first ring arc length s0. Leg `leg`: hip
  // (shoulder) and knee (elbow) blends, a flat sole.
  absl::StatusOr<TubeSpec> LegTube(int leg, double s0) const;
  // The neck and the head: neck and head blends, a round muzzle.
  absl::StatusOr<TubeSpec> NeckTube(double s0) const;
  // The tail: one blend, a round tip.
  absl::StatusOr<TubeSpec> TailTube(double s0) const;
  // Moves the vertices some triangle uses (in their order), their skins and parts and the
  // renumbered triangles into `rig`.
  void ExtractRig(QuadrupedRig& rig) const;

  const BodyShape& body_;
  TorsoGrid grid_;
  double spine_half_width_ = 1;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<SkinInfluences> skin_;
  std::vector<BodyPart> part_;
  std::vector<std::array<int, 3>> triangles_;

  // Limb centrelines, in the body frame.
  std::array<Centerline, 4> leg_lines_;
  Centerline neck_line_;
  Centerline tail_line_;
  // Arc length of the head joint along neck_line_, and the neck's radius there.
  double head_s_ = 0;
  double neck_top_radius_ = 0;
  std::vector<Attachment> attachments_;
  // Per torso quad (indexed like its first grid vertex): 1 when a patch covers it.
  std::vector<char> removed_quad_;
};

SkinInfluences RigBuilder::TubeSkin(const TubeSpec& tube, double s) const {
  SkinInfluences out;
  double carry = 1;  // weight not yet handed to a joint closer to the torso
  for (size_t m = 0; m <= tube.blends.size(); ++m) {
    const double next = m < tube.blends.size()
                            ? Smoothstep((s - tube.blends[m].center + tube.blends[m].half_width) /
                                         (2 * tube.blends[m].half_width))
                            : 0.0;
    const double keep = carry * (1 - next);
    if (m == 0) {
      for (int i = 0; i < tube.parent.count; ++i) {
        out.Add(tube.parent.joint[i], keep * tube.parent.weight[i]);
      }
    } else {
      out.Add(tube.blends[m - 1].joint, keep);
    }
    carry *= next;
  }
  out.Normalize();
  return out;
}

absl::StatusOr<double> RigBuilder::ExitArcLength(const Centerline& line,
                                                 absl::string_view name) const {
  if (!grid_.Inside(line.Point(0))) {
    return Error(absl::StrCat("the root joint of the ", name, " lies outside the torso"));
  }
  const int steps = 2000;
  double lo = 0, hi = -1;
  for (int i = 1; i <= steps; ++i) {
    const double s = line.length() * i / steps;
    if (!grid_.Inside(line.Point(s))) {
      hi = s;
      break;
    }
    lo = s;
  }
  if (hi < 0) return Error(absl::StrCat("the ", name, " ends inside the torso"));
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (grid_.Inside(line.Point(mid)) ? lo : hi) = mid;
  }
  return hi;
}

// The grid patch covered by a tube of `radius` leaving the torso at `exit` along `axis`: the
// circle of that radius around the axis is projected along the axis onto the torso surface and
// its x and angle ranges are rounded to whole grid quads (at least 2 x 2).
absl::StatusOr<Patch> RigBuilder::FootprintPatch(const Eigen::Vector3d& exit,
                                                 const Eigen::Vector3d& axis, double radius,
                                                 absl::string_view name) const {
  const Eigen::Vector3d e1(0, 1, 0);
  const Eigen::Vector3d e2 = axis.cross(e1);
  const double center_angle = grid_.AngleOf(exit);
  const double reach = 4 * (grid_.rz + grid_.ry + grid_.cap_depth);
  double x_min = exit.x(), x_max = exit.x(), a_min = 0, a_max = 0;
  for (int m = 0; m < 32; ++m) {
    const double t = 2 * std::numbers::pi * m / 32;
    const Eigen::Vector3d q = exit + radius * (std::cos(t) * e1 + std::sin(t) * e2);
    // Bracket the surface crossing of the line q + u * axis, inside at lo, outside at hi.
    double lo = 0, hi = 0;
    const double step = 0.05 * radius;
    if (grid_.Inside(q)) {
      while (grid_.Inside(q + hi * axis)) {
        hi += step;
        if (hi > reach) return Error(absl::StrCat("cannot place the ", name));
      }
      lo = hi - step;
    } else {
      while (!grid_.Inside(q + lo * axis)) {
        lo -= step;
        if (lo < -reach)
          return Error(absl::StrCat("the ", name, " reaches past the side of the torso"));
      }
      hi = lo + step;
    }
    for (int it = 0; it < 50; ++it) {
      const double mid = 0.5 * (lo + hi);
      (grid_.Inside(q + mid * axis) ? lo : hi) = mid;
    }
    const Eigen::Vector3d p = q + hi * axis;
    x_min = std::min(x_min, p.x());
    x_max = std::max(x_max, p.x());
    const double da = std::remainder(grid_.AngleOf(p) - center_angle, 2 * std::numbers::pi);
    a_min = std::min(a_min, da);
    a_max = std::max(a_max, da);
  }
  auto nearest_ring = [&](double x) {
    int best = 0;
    for (int k = 1; k < grid_.rings; ++k) {
      if (std::abs(grid_.x[k] - x) < std::abs(grid_.x[best] - x)) best = k;
    }
    return best;
  };
  Patch patch;
  patch.k0 = nearest_ring(x_min);
  patch.k1 = nearest_ring(x_max);
  while (patch.k1 - patch.k0 < 2) {
    // Grow towards the side the footprint reaches further past its ring.
    if (grid_.x[patch.k0] - x_min > x_max - grid_.x[patch.k1] && patch.k0 > 0) {
      --patch.k0;
    } else {
      ++patch.k1;
    }
  }
  const double da = 2 * std::numbers::pi / grid_.segments;
  patch.j0 = static_cast<int>(std::lround((center_angle + a_min) / da));
  patch.j1 = static_cast<int>(std::lround((center_angle + a_max) / da));
  while (patch.j1 - patch.j0 < 2) {
    if (center_angle + a_min - patch.j0 * da < patch.j1 * da - center_angle - a_max) {
      --patch.j0;
    } else {
      ++patch.j1;
    }
  }
  // The pole fans stay intact and the patch must stay star-shaped around the tube axis.
  if (patch.k0 < 0 || patch.k1 > grid_.rings - 1 || patch.j1 - patch.j0 > grid_.segments / 2 - 1) {
    return Error(absl::StrCat("the ", name, " is too thick for the torso grid"));
  }
  return patch;
}

std::vector<int> RigBuilder::PatchLoop(const Patch& p) const {
  std::vector<int> loop;
  for (int j = p.j0; j < p.j1; ++j) loop.push_back(grid_.Vertex(p.k0, j));
  for (int k = p.k0; k < p.k1; ++k) loop.push_back(grid_.Vertex(k, p.j1));
  for (int j = p.j1; j > p.j0; --j) loop.push_back(grid_.Vertex(p.k1, j));
  for (int k = p.k1; k > p.k0; --k) loop.push_back(grid_.Vertex(k, p.j0));
  return loop;
}

// Sweeps rings along the centreline starting from `loop` (the boundary of a removed patch). The
// ring angles start at the loop vertices' angles about the axis and relax to uniform spacing,
// so ring vertex k stays beside loop vertex k and no quad twists.
absl::Status RigBuilder::AddTube(const TubeSpec& tube, std::vector<int> loop) {
  const int n = static_cast<int>(loop.size());
  const Eigen::Vector3d e1(0, 1, 0);
  const Eigen::Vector3d t0 = tube.line->Tangent(tube.s_exit);
  const Eigen::Vector3d e2 = t0.cross(e1);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int v : loop) centroid += positions_[v];
  centroid /= n;
  std::vector<double> angle(n);
  double area = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d a = positions_[loop[k]] - centroid;
    const Eigen::Vector3d b = positions_[loop[(k + 1) % n]] - centroid;
    area += a.dot(e1) * b.dot(e2) - a.dot(e2) * b.dot(e1);
  }
  if (area < 0) std::reverse(loop.begin(), loop.end());
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d a = positions_[loop[k]] - centroid;
    angle[k] = std::atan2(a.dot(e2), a.dot(e1));
    if (k > 0) {
      angle[k] =
          angle[0] + std::fmod(angle[k] - angle[0] + 4 * std::numbers::pi, 2 * std::numbers::pi);
      if (!(angle[k] > angle[k - 1])) {
        return absl::InternalError(absl::StrCat("body '", body_.name, "': the attachment of the ",
                                                tube.name, " is not star-shaped"));
      }
    }
  }

  std::vector<int> previous = loop;
  std::vector<int> ring(n);
  const int num_rings = static_cast<int>(tube.ring_s.size());
  for (int i = 0; i < num_rings; ++i) {
    const double s = tube.ring_s[i];
    const double lambda = std::min(1.0, (i + 1) / 2.0);
    const Eigen::Vector3d c = tube.line->Point(s);
    const Eigen::Vector3d t = tube.line->Tangent(s);
    assert(std::abs(t.y()) < 1e-9);  // centrelines are planar in x-z, so e1 is normal to t
    const Eigen::Vector3d f2 = t.cross(e1);
    const double r = tube.radius(s);
    const SkinInfluences skin = TubeSkin(tube, s);
    const BodyPart part = tube.part(s);
    for (int k = 0; k < n; ++k) {
      const double a = (1 - lambda) * angle[k] + lambda * (angle[0] + 2 * std::numbers::pi * k / n);
      ring[k] = AddVertex(c + r * (std::cos(a) * e1 + std::sin(a) * f2), skin, part);
    }
    for (int k = 0; k < n; ++k) {
      const int k1 = (k + 1) % n;
      AddQuad(previous[k], previous[k1], ring[k1], ring[k]);
    }
    previous = ring;
  }

  // End cap: rings shrinking on a quarter ellipse (round) or an inner ring in the end plane (flat
  // sole), closed by a pole.
  const double s_end = tube.ring_s.back();
  const double r_end = tube.radius(s_end);
  const Eigen::Vector3d t_end = tube.line->Tangent(s_end);
  const Eigen::Vector3d f2_end = t_end.cross(e1);
  const SkinInfluences skin = TubeSkin(tube, s_end);
  const BodyPart part = tube.part(s_end);
  std::vector<std::pair<double, double>> cap;  // (offset along t, radius)
  if (tube.round_cap) {
    cap = {{0.5 * r_end, 0.85 * r_end}, {0.85 * r_end, 0.5 * r_end}};
  } else {
    cap = {{0.0, 0.55 * r_end}};
  }
  for (const auto& [offset, radius] : cap) {
    const Eigen::Vector3d c = tube.line->Point(s_end) + offset * t_end;
    for (int k = 0; k < n; ++k) {
      const double a = angle[0] + 2 * std::numbers::pi * k / n;
      ring[k] = AddVertex(c + radius * (std::cos(a) * e1 + std::sin(a) * f2_end), skin, part);
    }
    for (int k = 0; k < n; ++k) {
      const int k1 = (k + 1) % n;
      AddQuad(previous[k], previous[k1], ring[k1], ring[k]);
    }
    previous = ring;
  }
  const double pole_offset = tube.round_cap ? r_end : 0.0;
  const int pole = AddVertex(tube.line->Point(s_end) + pole_offset * t_end, skin, part);
  for (int k = 0; k < n; ++k) triangles_.push_back({previous[k], previous[(k + 1) % n], pole});
  return absl::OkStatus();
}

absl::Status RigBuilder::Build(QuadrupedRig& rig) {
  AddTorsoVertices();
  PlaceSpineAndLegs(rig.joint_positions);
  PlaceNeck(rig.joint_positions);
  GALLOP_RETURN_IF_ERROR(PlaceTail(rig.joint_positions));
  GALLOP_ASSIGN_OR_RETURN(const double x_margin, CutAttachmentPatches());
  SkinTorso(x_margin);
  AddTorsoSurface();
  GALLOP_RETURN_IF_ERROR(AddLimbTubes());
  ExtractRig(rig);
  return absl::OkStatus();
}

void RigBuilder::AddTorsoVertices() {
  const TorsoGrid& g = grid_;
  for (int k = 0; k < g.rings; ++k) {
    for (int j = 0; j < g.segments; ++j) AddVertex(g.RingPoint(k, j), {}, BodyPart::kTorso);
  }
  AddVertex({-g.half_length - g.cap_depth, 0, g.z_axis}, {}, BodyPart::kTorso);
  AddVertex({g.half_length + g.cap_depth, 0, g.z_axis}, {}, BodyPart::kTorso);
}

void RigBuilder::PlaceSpineAndLegs(std::array<Eigen::Vector3d, kNumJoints>& jp) {
  const BodyShape& b = body_;
  const TorsoGrid& g = grid_;
  const Eigen::Vector3d center(0, 0, g.z_axis);
  jp[J(Joint::kRoot)] = jp[J(Joint::kSpineRear)] = jp[J(Joint::kSpineFront)] = center;
  const double leg_y = 0.55 * g.ry;
  const double hind_x = -g.half_length + 0.1 * b.torso_radius;
  const double front_x = g.half_length - 0.1 * b.torso_radius;
  for (int leg = 0; leg < 4; ++leg) {
    const double x = leg < 2 ? hind_x : front_x;
    const double y = leg % 2 == 0 ? leg_y : -leg_y;
    jp[J(kUpperJoint[leg])] = {x, y, b.leg_length};
    jp[J(kLowerJoint[leg])] = {x, y, b.leg_length * (1 - b.knee_fraction)};
    leg_lines_[leg].AppendLine(jp[J(kUpperJoint[leg])], {x, y, 0}, 1);
  }
}

void RigBuilder::PlaceNeck(std::array<Eigen::Vector3d, kNumJoints>& jp) {
  const BodyShape& b = body_;
  const TorsoGrid& g = grid_;
  const Eigen::Vector3d neck_dir(std::cos(Rad(b.neck_elevation_deg)), 0,
                                 std::sin(Rad(b.neck_elevation_deg)));
  const Eigen::Vector3d head_dir(std::cos(Rad(b.head_pitch_deg)), 0,
                                 std::sin(Rad(b.head_pitch_deg)));
  const Eigen::Vector3d neck_root(g.half_length - 0.25 * b.torso_radius, 0, g.z_axis + 0.5 * g.rz);
  const Eigen::Vector3d corner = neck_root + b.neck_length * neck_dir;
  neck_top_radius_ = 0.6 * b.neck_radius;
  // The neck-to-head corner is rounded over `bend` on each side so that rings do not fold.
  const double bend = std::min({1.5 * neck_top_radius_, 0.4 * b.neck_length, 0.4 * b.head_length});
  const Eigen::Vector3d bend_in = corner - bend * neck_dir, bend_out = corner + bend * head_dir;
  neck_line_.AppendLine(neck_root, bend_in, 64);
  neck_line_.AppendBezier(bend_in, corner, bend_out, 0.0, 0.5, 32);
  head_s_ = neck_line_.length();
  neck_line_.AppendBezier(bend_in, corner, bend_out, 0.5, 1.0, 32);
  neck_line_.AppendLine(bend_out, corner + b.head_length * head_dir, 64);
  jp[J(Joint::kNeck)] = neck_root;
  jp[J(Joint::kHead)] = neck_line_.Point(head_s_);
}

// The tail leaves the rump straight, then droops: the straight lead keeps its attachment patch
// facing the tail axis.
absl::Status RigBuilder::PlaceTail(std::array<Eigen::Vector3d, kNumJoints>& jp) {
  const BodyShape& b = body_;
  const TorsoGrid& g = grid_;
  const double tail_elevation = Rad(45);
  const Eigen::Vector3d tail_root(-g.half_length - 0.6 * g.cap_depth * std::cos(tail_elevation), 0,
                                  g.z_axis + 0.6 * g.rz * std::sin(tail_elevation));
  const Eigen::Vector3d tail_out(-std::cos(Rad(35)), 0, std::sin(Rad(35)));
  const Eigen::Vector3d tail_down = Eigen::Vector3d(-0.3, 0, -1).normalized();
  Centerline tail_probe;
  tail_probe.AppendLine(tail_root, tail_root + 4 * (g.rz + g.cap_depth) * tail_out, 1);
  GALLOP_ASSIGN_OR_RETURN(const double tail_inside, ExitArcLength(tail_probe, "tail"));
  const Eigen::Vector3d tail_lead = tail_root + (tail_inside + 0.15 * b.tail_length) * tail_out;
  const Eigen::Vector3d tail_control = tail_lead + 0.3 * b.tail_length * tail_out;
  tail_line_.AppendLine(tail_root, tail_lead, 16);
  tail_line_.AppendBezier(tail_lead, tail_control, tail_control + 0.55 * b.tail_length * tail_down,
                          0.0, 1.0, 128);
  jp[J(Joint::kTail)] = tail_root;
  return absl::OkStatus();
}

absl::StatusOr<double> RigBuilder::CutAttachmentPatches() {
  const BodyShape& b = body_;
  const TorsoGrid& g = grid_;
  std::vector<Attachment>& att = attachments_;
  for (int leg = 0; leg < 4; ++leg) {
    att.push_back({kLegName[leg], &leg_lines_[leg], (leg < 2 ? 1.8 : 1.6) * b.leg_radius, 0, {}});
  }
  att.push_back({"neck", &neck_line_, b.neck_radius, 0, {}});
  att.push_back({"tail", &tail_line_, 1.3 * b.tail_radius, 0, {}});
  std::vector<int> owner(positions_.size(), -1);
  removed_quad_.assign(static_cast<size_t>(g.rings) * g.segments, 0);
  double x_margin = g.half_length;
  for (size_t a = 0; a < att.size(); ++a) {
    GALLOP_ASSIGN_OR_RETURN(att[a].s_exit, ExitArcLength(*att[a].line, att[a].name));
    GALLOP_ASSIGN_OR_RETURN(att[a].patch, FootprintPatch(att[a].line->Point(att[a].s_exit),
                                                         att[a].line->Tangent(att[a].s_exit),
                                                         att[a].radius, att[a].name));
    const Patch& p = att[a].patch;
    for (int k = p.k0; k <= p.k1; ++k) {
      for (int j = p.j0; j <= p.j1; ++j) {
        int& o = owner[g.Vertex(k, j)];
        if (o >= 0) {
          return Error(absl::StrCat("the attachments of the ", att[o].name, " and the ",
                                    att[a].name, " touch"));
        }
        o = static_cast<int>(a);
        if (k < p.k1 && j < p.j1) removed_quad_[g.Vertex(k, j)] = 1;
      }
    }
    x_margin = g.x[p.k0] * g.x[p.k1] <= 0
                   ? 0.0
                   : std::min({x_margin, std::abs(g.x[p.k0]), std::abs(g.x[p.k1])});
  }
  return x_margin;
}

// The spine bends over the middle of the torso, clear of every attachment when it can be.
void RigBuilder::SkinTorso(double x_margin) {
  const TorsoGrid& g = grid_;
  const double ring_step = 2 * g.half_length / body_.torso_rings;
  spine_half_width_ =
      std::max(0.1 * g.half_length, std::min(0.3 * g.half_length, x_margin - ring_step));
  for (int v = 0; v < g.rings * g.segments; ++v) skin_[v] = TorsoSkin(positions_[v].x());
  skin_[g.RearPole()] = TorsoSkin(positions_[g.RearPole()].x());
  skin_[g.FrontPole()] = TorsoSkin(positions_[g.FrontPole()].x());
}

void RigBuilder::AddTorsoSurface() {
  const TorsoGrid& g = grid_;
  for (int k = 0; k + 1 < g.rings; ++k) {
    for (int j = 0; j < g.segments; ++j) {
      if (removed_quad_[g.Vertex(k, j)]) continue;
      AddQuad(g.Vertex(k, j), g.Vertex(k, j + 1), g.Vertex(k + 1, j + 1), g.Vertex(k + 1, j));
    }
  }
  for (int j = 0; j < g.segments; ++j) {
    triangles_.push_back({g.RearPole(), g.Vertex(0, j + 1), g.Vertex(0, j)});
    triangles_.push_back({g.Vertex(g.rings - 1, j), g.Vertex(g.rings - 1, j + 1), g.FrontPole()});
  }
}

TubeSpec RigBuilder::TubeLeaving(const Attachment& a) const {
  TubeSpec tube;
  tube.name = a.name;
  tube.line = a.line;
  tube.s_exit = a.s_exit;
  tube.parent = TorsoSkin(a.line->Point(a.s_exit).x());
  return tube;
}

double RigBuilder::FirstRingArcLength(const Attachment& a, const std::vector<int>& loop) const {
  const Eigen::Vector3d c = a.line->Point(a.s_exit);
  const Eigen::Vector3d t = a.line->Tangent(a.s_exit);
  double reach = 0;
  for (int v : loop) reach = std::max(reach, (positions_[v] - c).dot(t));
  return a.s_exit + reach + 0.3 * a.radius;
}

absl::Status RigBuilder::AddLimbTubes() {
  for (int i = 0; i < static_cast<int>(attachments_.size()); ++i) {
    std::vector<int> loop = PatchLoop(attachments_[i].patch);
    const double s0 = FirstRingArcLength(attachments_[i], loop);
    GALLOP_ASSIGN_OR_RETURN(const TubeSpec tube, i == kNeckAttachment   ? NeckTube(s0)
                                                 : i == kTailAttachment ? TailTube(s0)
                                                                        : LegTube(i, s0));
    GALLOP_RETURN_IF_ERROR(AddTube(tube, std::move(loop)));
  }
  return absl::OkStatus();
}

absl::StatusOr<TubeSpec> RigBuilder::LegTube(int leg, double s0) const {
  const BodyShape& b = body_;
  const Attachment& a = attachments_[leg];
  TubeSpec tube = TubeLeaving(a);
  const double knee = b.knee_fraction * b.leg_length;
  const double lr = b.leg_radius, len = b.leg_length;
  if (s0 >= knee) return Error(absl::StrCat("the ", a.name, " starts below its knee"));
  tube.ring_s = Linspace(s0, len, b.leg_rings);
  const double step = (len - s0) / (b.leg_rings - 1);
  const std::vector<std::pair<double, double>> keys = {{s0, a.radius},
                                                       {knee, 1.15 * lr},
                                                       {knee + 0.3 * (len - knee), 0.8 * lr},
                                                       {0.9 * len, 0.85 * lr},
                                                       {len, 1.05 * lr}};
  tube.radius = [keys](double s) { return PiecewiseLinear(keys, s); };
  const double h_knee = std::max(1.2 * lr, step);
  // The hip blend ends before the last ring clear of the knee blend, so the thigh keeps a ring
  // that only the hip moves; short thighs get a narrower hip blend.
  const double thigh = LastRingBefore(tube.ring_s, knee - h_knee - 1e-6 * len);
  const double h_hip = std::min(std::max(0.5 * a.radius, step), 0.49 * (thigh - s0));
  if (!(h_hip > 0.2 * step)) {
    return Error(absl::StrCat("the knee of the ", a.name, " is too close to the torso"));
  }
  tube.blends = {{J(kUpperJoint[leg]), s0 + h_hip, h_hip}, {J(kLowerJoint[leg]), knee, h_knee}};
  const BodyPart part = kLegPart[leg];
  tube.part = [part](double) { return part; };
  return tube;
}

absl::StatusOr<TubeSpec> RigBuilder::NeckTube(double s0) const {
  const BodyShape& b = body_;
  const Attachment& a = attachments_[kNeckAttachment];
  TubeSpec tube = TubeLeaving(a);
  const double head_s = head_s_;
  const double s_end = neck_line_.length();
  if (s0 >= head_s) return Error("the neck is shorter than the torso is deep");
  tube.ring_s = Linspace(s0, head_s, b.neck_rings + 1);
  tube.ring_s.pop_back();
  for (double s : Linspace(head_s, s_end, b.head_rings)) tube.ring_s.push_back(s);
  const std::vector<std::pair<double, double>> keys = {
      {s0, b.neck_radius},
      {head_s, neck_top_radius_},
      {head_s + 0.3 * (s_end - head_s), b.head_radius},
      {s_end, 0.6 * b.head_radius}};
  tube.radius = [keys](double s) { return PiecewiseLinear(keys, s); };
  tube.round_cap = true;
  const double neck_step = (head_s - s0) / b.neck_rings;
  const double h_head =
      std::max({0.8 * neck_top_radius_, neck_step, (s_end - head_s) / (b.head_rings - 1)});
  // As for the thigh: one ring of the neck moves with the neck joint alone.
  const double rigid = LastRingBefore(tube.ring_s, head_s - h_head - 1e-6 * b.neck_length);
  const double h_neck = std::min(std::max(0.4 * b.neck_radius, neck_step), 0.49 * (rigid - s0));
  if (!(h_neck > 0.2 * neck_step)) return Error("the neck is too short for its width");
  tube.blends = {{J(Joint::kNeck), s0 + h_neck, h_neck}, {J(Joint::kHead), head_s, h_head}};
  tube.part = [head_s](double s) { return s < head_s ? BodyPart::kNeck : BodyPart::kHead; };
  return tube;
}

absl::StatusOr<TubeSpec> RigBuilder::TailTube(double s0) const {
  const BodyShape& b = body_;
  const Attachment& a = attachments_[kTailAttachment];
  TubeSpec tube = TubeLeaving(a);
  const double s_end = tail_line_.length();
  if (s0 >= s_end) return Error("the tail ends inside the torso");
  tube.ring_s = Linspace(s0, s_end, b.tail_rings);
  const std::vector<std::pair<double, double>> keys = {{s0, a.radius},
                                                       {s_end, 0.6 * b.tail_radius}};
  tube.radius = [keys](double s) { return PiecewiseLinear(keys, s); };
  tube.round_cap = true;
  const double h_tail = std::max(b.tail_radius, (s_end - s0) / (b.tail_rings - 1));
  tube.blends = {{J(Joint::kTail), s0 + h_tail, h_tail}};
  tube.part = [](double) { return BodyPart::kTail; };
  return tube;
}

void RigBuilder::ExtractRig(QuadrupedRig& rig) const {
  std::vector<int> remap(positions_.size(), -1);
  for (const auto& t : triangles_) {
    for (int v : t) remap[v] = 0;
  }
  int next = 0;
  for (int& r : remap) {
    if (r == 0) r = next++;
  }
  rig.bind_positions.resize(next);
  rig.skin.resize(next);
  rig.part.resize(next);
  for (size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] < 0) continue;
    rig.bind_positions[remap[v]] = positions_[v];
    rig.skin[remap[v]] = skin_[v];
    rig.part[remap[v]] = part_[v];
  }
  rig.triangles.resize(static_cast<Eigen::Index>(triangles_.size()), 3);
  for (size_t t = 0; t < triangles_.size(); ++t) {
    for (int c = 0; c < 3; ++c) rig.triangles(t, c) = remap[triangles_[t][c]];
  }
  rig.body = body_.name;
  rig.leg_length = body_.leg_length;
}

absl::Status ValidateBody(const BodyShape& b) {
  auto error = [&](absl::string_view field, double value, absl::string_view expected) {
    return absl::InvalidArgumentError(
        absl::StrCat("body '", b.name, "': ", field, " is ", value, ", expected ", expected));
  };
  const std::pair<const char*, double> positive[] = {
      {"torso_length", b.torso_length}, {"torso_radius", b.torso_radius},
      {"leg_length", b.leg_length},     {"leg_radius", b.leg_radius},
      {"neck_length", b.neck_length},   {"neck_radius", b.neck_radius},
      {"head_length", b.head_length},   {"head_radius", b.head_radius},
      {"tail_length", b.tail_length},   {"tail_radius", b.tail_radius}};
  for (const auto& [field, value] : positive) {
    if (!(value > 0) || !std::isfinite(value)) return error(field, value, "a finite value > 0");
  }
  if (!(b.torso_width > 0.3 && b.torso_width <= 2)) {
    return error("torso_width", b.torso_width, "a value in (0.3, 2]");
  }
  if (!(b.knee_fraction >= 0.2 && b.knee_fraction <= 0.8)) {
    return error("knee_fraction", b.knee_fraction, "a value in [0.2, 0.8]");
  }
  if (!(b.neck_elevation_deg >= 10 && b.neck_elevation_deg <= 85)) {
    return error("neck_elevation_deg", b.neck_elevation_deg, "a value in [10, 85]");
  }
  if (!(b.head_pitch_deg >= -85 && b.head_pitch_deg <= 30)) {
    return error("head_pitch_deg", b.head_pitch_deg, "a value in [-85, 30]");
  }
  if (b.torso_segments < 8 || b.torso_segments % 2 != 0) {
    return error("torso_segments", b.torso_segments, "an even number >= 8");
  }
  const std::pair<const char*, std::pair<int, int>> counts[] = {
      {"torso_rings", {b.torso_rings, 2}}, {"cap_rings", {b.cap_rings, 1}},
      {"leg_rings", {b.leg_rings, 3}},     {"neck_rings", {b.neck_rings, 2}},
      {"head_rings", {b.head_rings, 2}},   {"tail_rings", {b.tail_rings, 2}}};
  for (const auto& [field, value] : counts) {
    if (value.first < value.second || value.first > 1000) {
      return error(field, value.first, absl::StrCat("a count in [", value.second, ", 1000]"));
    }
  }
  return absl::OkStatus();
}

TorsoGrid MakeTorsoGrid(const BodyShape& b) {
  TorsoGrid g;
  g.segments = b.torso_segments;
  g.half_length = 0.5 * b.torso_length;
  g.cap_depth = b.torso_radius;
  g.rz = b.torso_radius;
  g.ry = b.torso_width * b.torso_radius;
  // The hip joints sit at leg_length, half the torso's half-height below its axis.
  g.z_axis = b.leg_length + 0.5 * b.torso_radius;
  // Cap rings at even polar angles from the pole, so cap quads keep a sane aspect ratio.
  for (int c = 1; c <= b.cap_rings; ++c) {
    const double polar = 0.5 * std::numbers::pi * c / (b.cap_rings + 1);
    g.x.push_back(-g.half_length - g.cap_depth * std::cos(polar));
    g.scale.push_back(std::sin(polar));
  }
  for (int k = 0; k <= b.torso_rings; ++k) {
    g.x.push_back(-g.half_length + b.torso_length * k / b.torso_rings);
    g.scale.push_back(1);
  }
  for (int c = b.cap_rings; c >= 1; --c) {
    const double polar = 0.5 * std::numbers::pi * c / (b.cap_rings + 1);
    g.x.push_back(g.half_length + g.cap_depth * std::cos(polar));
    g.scale.push_back(std::sin(polar));
  }
  g.rings = static_cast<int>(g.x.size());
  return g;
}

}  // namespace

absl::StatusOr<QuadrupedRig> BuildQuadrupedRig(const BodyShape& body) {
  GALLOP_RETURN_IF_ERROR(ValidateBody(body));
  QuadrupedRig rig;
  RigBuilder builder(body, MakeTorsoGrid(body));
  GALLOP_RETURN_IF_ERROR(builder.Build(rig));
  return rig;
}

}  // namespace gallop::synthetic
