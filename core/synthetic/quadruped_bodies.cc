// The standard bodies: proportions and mesh resolutions of five quadrupeds. See StandardBodies
// in quadruped.h.
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "core/synthetic/quadruped.h"

namespace gallop::synthetic {

std::vector<BodyShape> StandardBodies() {
  std::vector<BodyShape> bodies;
  {
    BodyShape b;  // stocky: short barrel, thick short legs, short thick neck, coarse mesh
    b.name = "pony";
    b.torso_length = 0.7;
    b.torso_radius = 0.33;
    b.torso_width = 0.9;
    b.leg_length = 0.6;
    b.leg_radius = 0.06;
    b.knee_fraction = 0.6;
    b.neck_length = 0.55;
    b.neck_radius = 0.17;
    b.neck_elevation_deg = 45;
    b.head_length = 0.4;
    b.head_radius = 0.12;
    b.head_pitch_deg = -45;
    b.tail_length = 0.45;
    b.tail_radius = 0.05;
    b.torso_segments = 20;
    b.torso_rings = 10;
    b.cap_rings = 4;
    b.leg_rings = 9;
    b.neck_rings = 6;
    b.head_rings = 6;
    b.tail_rings = 5;
    bodies.push_back(b);
  }
  bodies.push_back(BodyShape{});  // "horse": the defaults
  {
    BodyShape b;  // deep narrow body, long thin legs, small head, long thin tail
    b.name = "greyhound";
    b.torso_length = 0.55;
    b.torso_radius = 0.17;
    b.torso_width = 0.7;
    b.leg_length = 0.6;
    b.leg_radius = 0.02;
    b.knee_fraction = 0.45;
    b.neck_length = 0.36;
    b.neck_radius = 0.07;
    b.neck_elevation_deg = 40;
    b.head_length = 0.25;
    b.head_radius = 0.05;
    b.head_pitch_deg = -15;
    b.tail_length = 0.45;
    b.tail_radius = 0.016;
    b.torso_segments = 28;
    b.torso_rings = 18;
    b.cap_rings = 5;
    b.leg_rings = 16;
    b.neck_rings = 6;
    b.head_rings = 7;
    b.tail_rings = 9;
    bodies.push_back(b);
  }
  {
    BodyShape b;  // long low torso on very short legs
    b.name = "dachshund";
    b.torso_length = 0.5;
    b.torso_radius = 0.09;
    b.torso_width = 1.0;
    b.leg_length = 0.16;
    b.knee_fraction = 0.65;
    b.leg_radius = 0.018;
    b.neck_length = 0.16;
    b.neck_radius = 0.05;
    b.neck_elevation_deg = 35;
    b.head_length = 0.16;
    b.head_radius = 0.04;
    b.head_pitch_deg = -10;
    b.tail_length = 0.2;
    b.tail_radius = 0.012;
    b.torso_segments = 28;
    b.torso_rings = 26;
    b.cap_rings = 4;
    b.leg_rings = 6;
    b.neck_rings = 4;
    b.head_rings = 6;
    b.tail_rings = 6;
    bodies.push_back(b);
  }
  {
    BodyShape b;  // very long legs and a near-vertical long neck, fine mesh
    b.name = "giraffe";
    b.torso_length = 1.1;
    b.torso_radius = 0.4;
    b.torso_width = 0.8;
    b.leg_length = 1.8;
    b.leg_radius = 0.055;
    b.neck_length = 1.8;
    b.neck_radius = 0.15;
    b.neck_elevation_deg = 65;
    b.head_length = 0.55;
    b.head_radius = 0.1;
    b.head_pitch_deg = -25;
    b.tail_length = 0.8;
    b.tail_radius = 0.03;
    b.torso_segments = 36;
    b.torso_rings = 20;
    b.cap_rings = 6;
    b.leg_rings = 18;
    b.neck_rings = 14;
    b.head_rings = 8;
    b.tail_rings = 8;
    bodies.push_back(b);
  }
  return bodies;
}

std::optional<BodyShape> FindStandardBody(std::string_view name) {
  for (BodyShape& b : StandardBodies()) {
    if (b.name == name) return std::move(b);
  }
  return std::nullopt;
}

}  // namespace gallop::synthetic
