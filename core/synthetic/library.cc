// Synthetic library: one rig per standard body, then each (body, motion) entry animated in
// parallel. See library.h. O(B V) to build the rigs plus O(B K M V) to animate them.
#include "core/synthetic/library.h"

#include <algorithm>
#include <optional>
#include <utility>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"

namespace gallop::synthetic {

std::string SyntheticAnimationName(std::string_view body, Motion motion) {
  return absl::StrCat(std::string(body), "-", std::string(MotionName(motion)), "-syn");
}

std::vector<SyntheticAnimation> GenerateSyntheticLibrary(const LibraryOptions& options) {
  std::vector<BodyShape> bodies;
  if (options.bodies.empty()) {
    bodies = StandardBodies();
  } else {
    for (const std::string& name : options.bodies) {
      if (std::optional<BodyShape> body = FindStandardBody(name)) bodies.push_back(*body);
    }
  }
  const std::vector<Motion> motions = options.motions.empty() ? AllMotions() : options.motions;
  const int num_bodies = static_cast<int>(bodies.size());
  const int num_motions = static_cast<int>(motions.size());

  std::vector<std::optional<QuadrupedRig>> rigs(num_bodies);
#pragma omp parallel for schedule(dynamic)
  for (int b = 0; b < num_bodies; ++b) {
    absl::StatusOr<QuadrupedRig> rig = BuildQuadrupedRig(bodies[b]);
    // Standard bodies always build (tested); a failure only drops that body's entries.
    if (rig.ok()) rigs[b] = *std::move(rig);
  }

  QuadrupedOptions animation;
  animation.frames = std::max(2, options.frames);
  animation.cycles = options.cycles;
  animation.seed = options.seed;
  std::vector<std::optional<DeformingMesh>> meshes(static_cast<size_t>(num_bodies) * num_motions);
#pragma omp parallel for schedule(dynamic)
  for (int e = 0; e < num_bodies * num_motions; ++e) {
    const std::optional<QuadrupedRig>& rig = rigs[e / num_motions];
    if (!rig) continue;
    absl::StatusOr<DeformingMesh> mesh =
        AnimateQuadruped(*rig, motions[e % num_motions], animation);
    if (mesh.ok()) meshes[e] = *std::move(mesh);
  }

  std::vector<SyntheticAnimation> library;
  library.reserve(meshes.size());
  for (int e = 0; e < num_bodies * num_motions; ++e) {
    if (!meshes[e]) continue;
    const BodyShape& body = bodies[e / num_motions];
    const Motion motion = motions[e % num_motions];
    library.push_back(
        {SyntheticAnimationName(body.name, motion), body.name, motion, *std::move(meshes[e])});
  }
  return library;
}

}  // namespace gallop::synthetic
