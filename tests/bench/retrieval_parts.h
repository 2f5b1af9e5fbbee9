// The two parts of the retrieval benchmark, fixed here once and for all so that no setting can
// be chosen on the part that judges it.
//
// Tuning part: the synthetic library (the five standard bodies x six motions, gait seed 1, 2
// cycles over 48 frames at 30 fps), the two bending tubes, and eight query transformations
// (rigid motion + scale, rate x0.5 and x2 by interpolation, middle 60 %, first 25 % dropped,
// 0.1 % vertex noise, two combinations), all with the query's true frame rate given. Method
// settings may be chosen on this part.
//
// Held-out part, never used to choose a setting: four bodies of proportions and resolutions
// unlike the standard ones (an ox, a cat, a deer, a boar) doing the six motions with another
// gait seed (11), other cycle counts and clip lengths (40 to 150 frames); the real animations
// of the data directory, each judged leave-one-out (the cluster model that labels a real clip's
// queries was trained without that clip); and nine transformations the tuning part does not
// have: rate x0.67 and x1.5 by interpolation and x0.5 by dropping every other frame, each with
// the query's frame rate given and without it (analysed as if it were the source's), the middle
// 40 %, 0.1 % vertex noise on the mesh subdivided to at least 60 000 triangles, and rigid +
// x1.5 + middle 40 %. Its shape-robustness part makes, from each real clip, same-motion bodies
// of another build (offset along the vertex normals, stretched along one axis).
#ifndef GALLOP_TESTS_BENCH_RETRIEVAL_PARTS_H_
#define GALLOP_TESTS_BENCH_RETRIEVAL_PARTS_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/types.h"

namespace gallop::bench {

struct CorpusEntry {
  std::string name;
  // Synthetic quadrupeds: body and motion names. Real clips and tubes: both are the name, except
  // that a real clip whose motion a synthetic one shares names it ("horse-gallop": "gallop").
  std::string body;
  std::string motion;
  bool synthetic = false;
  // A real clip: judged leave-one-out.
  bool real = false;
};

// One query transformation.
struct VariantKind {
  std::string name;
  std::string description;
};

struct Part {
  std::string name;  // "tuning" or "held-out"
  std::vector<CorpusEntry> corpus;
  std::vector<DeformingMesh> meshes;  // one per corpus entry
  std::vector<VariantKind> variants;
  // Frames per second every corpus member plays at.
  double frame_rate = 30;
};

struct PartOptions {
  // Frames of the tuning part's synthetic clips. Default 48.
  int tuning_frames = 48;
  bool tubes = true;
  // Real animations (OBJ + PC2) for the held-out part; empty path = none.
  std::filesystem::path data_dir;
};

Part TuningPart(const PartOptions& options);
Part HeldOutPart(const PartOptions& options);

// A query made from a corpus member.
struct VariantMesh {
  DeformingMesh mesh;
  // The frame rate the query is analysed at: its true rate, or the source's when the kind
  // withholds it.
  double frame_rate = 30;
};

// `kind` (one of the part's VariantKind names) applied to `mesh`, which plays at `frame_rate`.
// Seeded by `seed`. Exits with a message for an unknown kind.
VariantMesh MakeVariant(const DeformingMesh& mesh, double frame_rate, const std::string& kind,
                        uint64_t seed);

// The shape changes of the robustness curve: each a same-motion body of another build.
struct ShapeChange {
  std::string kind;  // "offset", "stretch-x", "stretch-y", "stretch-z"
  double level;      // offset: fraction of the bounding-box diagonal; stretch: factor
};
std::vector<std::string> ShapeChangeKinds();
std::vector<double> ShapeChangeLevels(const std::string& kind);
DeformingMesh MakeShapeChange(const DeformingMesh& mesh, const ShapeChange& change);

}  // namespace gallop::bench

#endif  // GALLOP_TESTS_BENCH_RETRIEVAL_PARTS_H_
