// The retrieval benchmark's tuning and held-out parts. See retrieval_parts.h. Nothing in this
// file may be changed to make a method score better: the held-out part is only meaningful as
// long as no setting was chosen on it.
#include "tests/bench/retrieval_parts.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/io/read_any.h"
#include "core/synthetic/library.h"
#include "core/synthetic/quadruped.h"
#include "core/synthetic/tube.h"
#include "core/synthetic/variants.h"

namespace gallop::bench {
namespace {

DeformingMesh OrExit(absl::StatusOr<DeformingMesh> mesh) {
  if (!mesh.ok()) {
    std::fprintf(stderr, "retrieval_bench: %s\n", std::string(mesh.status().message()).c_str());
    std::exit(1);
  }
  return *std::move(mesh);
}

// --- tuning part ------------------------------------------------------------------------------

const std::vector<VariantKind>& TuningVariants() {
  static const auto* kinds = new std::vector<VariantKind>{
      {"rigid-scale", "random rotation, translation, uniform scale x3.7"},
      {"rate-x0.5", "half the frame rate (linear interpolation)"},
      {"rate-x2", "twice the frame rate (linear interpolation)"},
      {"crop-60", "the middle 60 % of the frames"},
      {"late-start", "the first 25 % of the frames dropped"},
      {"noise", "Gaussian vertex noise, sigma = 0.1 % of the bounding-box diagonal"},
      {"rigid+x2+crop", "rigid-scale, then rate-x2, then crop-60"},
      {"rigid+late+noise", "rigid-scale, then late-start, then noise"},
  };
  return *kinds;
}

// --- held-out part ----------------------------------------------------------------------------

const std::vector<VariantKind>& HeldOutVariants() {
  static const auto* kinds = new std::vector<VariantKind>{
      {"rate-x0.67", "2/3 of the frame rate (interpolation), rate given"},
      {"rate-x1.5", "1.5 x the frame rate (interpolation), rate given"},
      {"sub-x0.5", "every other frame dropped, rate given"},
      {"rate-x0.67-nofps", "rate-x0.67 analysed at the source's frame rate"},
      {"rate-x1.5-nofps", "rate-x1.5 analysed at the source's frame rate"},
      {"sub-x0.5-nofps", "sub-x0.5 analysed at the source's frame rate"},
      {"crop-40", "the middle 40 % of the frames"},
      {"dense-noise", "subdivided to >= 60 000 triangles, then 0.1 % vertex noise"},
      {"rigid+x1.5+crop40", "rigid-scale, then rate-x1.5, then crop-40"},
  };
  return *kinds;
}

// A held-out body: proportions, resolution and gait unlike every standard body's.
struct HeldOutBody {
  synthetic::BodyShape shape;
  int frames;
  double cycles;
};

std::vector<HeldOutBody> HeldOutBodies() {
  std::vector<HeldOutBody> bodies;
  {
    synthetic::BodyShape b;  // heavy: deep wide barrel, thick legs, low thick neck
    b.name = "ox";
    b.torso_length = 1.2;
    b.torso_radius = 0.42;
    b.torso_width = 1.1;
    b.leg_length = 0.85;
    b.leg_radius = 0.09;
    b.knee_fraction = 0.6;
    b.neck_length = 0.75;
    b.neck_radius = 0.18;
    b.neck_elevation_deg = 30;
    b.head_length = 0.5;
    b.head_radius = 0.17;
    b.head_pitch_deg = -55;
    b.tail_length = 0.7;
    b.tail_radius = 0.04;
    b.torso_segments = 40;
    b.torso_rings = 24;
    b.cap_rings = 7;
    b.leg_rings = 12;
    b.neck_rings = 8;
    b.head_rings = 8;
    b.tail_rings = 8;
    bodies.push_back({b, 64, 2.5});
  }
  {
    synthetic::BodyShape b;  // small supple body, short neck, long tail, coarse mesh
    b.name = "cat";
    b.torso_length = 0.45;
    b.torso_radius = 0.12;
    b.torso_width = 0.9;
    b.leg_length = 0.34;
    b.leg_radius = 0.022;
    b.knee_fraction = 0.6;
    b.neck_length = 0.26;
    b.neck_radius = 0.05;
    b.neck_elevation_deg = 30;
    b.head_length = 0.12;
    b.head_radius = 0.065;
    b.head_pitch_deg = 0;
    b.tail_length = 0.5;
    b.tail_radius = 0.018;
    b.torso_segments = 18;
    b.torso_rings = 12;
    b.cap_rings = 3;
    b.leg_rings = 8;
    b.neck_rings = 5;
    b.head_rings = 5;
    b.tail_rings = 10;
    bodies.push_back({b, 40, 1.5});
  }
  {
    synthetic::BodyShape b;  // slender: long thin legs, raised neck, short tail, fine mesh
    b.name = "deer";
    b.torso_length = 0.8;
    b.torso_radius = 0.25;
    b.torso_width = 0.75;
    b.leg_length = 1.1;
    b.leg_radius = 0.03;
    b.knee_fraction = 0.42;
    b.neck_length = 0.65;
    b.neck_radius = 0.1;
    b.neck_elevation_deg = 70;
    b.head_length = 0.35;
    b.head_radius = 0.08;
    b.head_pitch_deg = -30;
    b.tail_length = 0.15;
    b.tail_radius = 0.04;
    b.torso_segments = 34;
    b.torso_rings = 22;
    b.cap_rings = 6;
    b.leg_rings = 20;
    b.neck_rings = 12;
    b.head_rings = 8;
    b.tail_rings = 4;
    bodies.push_back({b, 90, 3});
  }
  {
    synthetic::BodyShape b;  // front-heavy: short legs, big low head, thin tail
    b.name = "boar";
    b.torso_length = 0.7;
    b.torso_radius = 0.26;
    b.torso_width = 0.8;
    b.leg_length = 0.5;
    b.leg_radius = 0.045;
    b.knee_fraction = 0.65;
    b.neck_length = 0.5;
    b.neck_radius = 0.13;
    b.neck_elevation_deg = 25;
    b.head_length = 0.45;
    b.head_radius = 0.15;
    b.head_pitch_deg = -35;
    b.tail_length = 0.25;
    b.tail_radius = 0.015;
    b.torso_segments = 26;
    b.torso_rings = 16;
    b.cap_rings = 5;
    b.leg_rings = 7;
    b.neck_rings = 7;
    b.head_rings = 7;
    b.tail_rings = 5;
    bodies.push_back({b, 150, 4});
  }
  return bodies;
}

constexpr uint64_t kHeldOutGaitSeed = 11;

// Real clips whose motion a synthetic motion names.
std::string RealMotion(const std::string& name) {
  if (name == "horse-gallop") return "gallop";
  return name;
}

void AddRealClips(const std::filesystem::path& dir, Part* part) {
  std::error_code ec;
  if (dir.empty() || !std::filesystem::exists(dir / "horse-gallop.obj", ec)) {
    std::printf("real animations not found at %s: the held-out part is synthetic only\n",
                dir.c_str());
    return;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".obj") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const std::filesystem::path& f : files) {
    absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(f);
    if (!mesh.ok()) {
      std::printf("skipping %s: %s\n", f.c_str(), std::string(mesh.status().message()).c_str());
      continue;
    }
    const std::string name = f.stem().string();
    part->corpus.push_back({name, name, RealMotion(name), false, true});
    part->meshes.push_back(*std::move(mesh));
  }
}

}  // namespace

Part TuningPart(const PartOptions& options) {
  Part part;
  part.name = "tuning";
  part.variants = TuningVariants();
  synthetic::LibraryOptions lib;
  lib.frames = options.tuning_frames;
  for (synthetic::SyntheticAnimation& a : synthetic::GenerateSyntheticLibrary(lib)) {
    part.corpus.push_back({a.name, a.body, std::string(synthetic::MotionName(a.motion)), true});
    part.meshes.push_back(std::move(a.mesh));
  }
  if (options.tubes) {
    for (auto [name, mesh] : {std::pair{"tube-figure-5-20", synthetic::Figure520Tube()},
                              std::pair{"tube-figure-5-22", synthetic::Figure522Tube()}}) {
      part.corpus.push_back({name, name, name, false});
      part.meshes.push_back(std::move(mesh));
    }
  }
  return part;
}

Part HeldOutPart(const PartOptions& options) {
  Part part;
  part.name = "held-out";
  part.variants = HeldOutVariants();
  for (const HeldOutBody& body : HeldOutBodies()) {
    absl::StatusOr<synthetic::QuadrupedRig> rig = synthetic::BuildQuadrupedRig(body.shape);
    if (!rig.ok()) {
      std::fprintf(stderr, "retrieval_bench: %s\n", std::string(rig.status().message()).c_str());
      std::exit(1);
    }
    synthetic::QuadrupedOptions gait;
    gait.frames = body.frames;
    gait.cycles = body.cycles;
    gait.seed = kHeldOutGaitSeed;
    for (synthetic::Motion motion : synthetic::AllMotions()) {
      const std::string motion_name(synthetic::MotionName(motion));
      part.corpus.push_back({absl::StrCat(body.shape.name, "-", motion_name, "-syn"),
                             body.shape.name, motion_name, true});
      part.meshes.push_back(OrExit(synthetic::AnimateQuadruped(*rig, motion, gait)));
    }
  }
  AddRealClips(options.data_dir, &part);
  return part;
}

VariantMesh MakeVariant(const DeformingMesh& mesh, double frame_rate, const std::string& kind,
                        uint64_t seed) {
  using namespace synthetic;
  auto rigid = [&](const DeformingMesh& m) { return OrExit(RigidScale(m, seed)); };
  auto rate = [&](const DeformingMesh& m, double f) { return OrExit(Resample(m, f)); };
  auto crop = [&](const DeformingMesh& m, double f) { return OrExit(CropMiddle(m, f)); };
  auto late = [&](const DeformingMesh& m) { return OrExit(LateStart(m, 0.25)); };
  auto noise = [&](const DeformingMesh& m) { return OrExit(Noise(m, 0.001, seed)); };
  // Tuning transformations.
  if (kind == "rigid-scale") return {rigid(mesh), frame_rate};
  if (kind == "rate-x0.5") return {rate(mesh, 0.5), frame_rate * 0.5};
  if (kind == "rate-x2") return {rate(mesh, 2), frame_rate * 2};
  if (kind == "crop-60") return {crop(mesh, 0.6), frame_rate};
  if (kind == "late-start") return {late(mesh), frame_rate};
  if (kind == "noise") return {noise(mesh), frame_rate};
  if (kind == "rigid+x2+crop") return {crop(rate(rigid(mesh), 2), 0.6), frame_rate * 2};
  if (kind == "rigid+late+noise") return {noise(late(rigid(mesh))), frame_rate};
  // Held-out transformations.
  if (kind == "rate-x0.67") return {rate(mesh, 2.0 / 3), frame_rate * 2 / 3};
  if (kind == "rate-x1.5") return {rate(mesh, 1.5), frame_rate * 1.5};
  if (kind == "sub-x0.5") return {OrExit(Subsample(mesh, 2)), frame_rate / 2};
  if (kind == "rate-x0.67-nofps") return {rate(mesh, 2.0 / 3), frame_rate};
  if (kind == "rate-x1.5-nofps") return {rate(mesh, 1.5), frame_rate};
  if (kind == "sub-x0.5-nofps") return {OrExit(Subsample(mesh, 2)), frame_rate};
  if (kind == "crop-40") return {crop(mesh, 0.4), frame_rate};
  if (kind == "dense-noise") return {noise(OrExit(SubdivideUntil(mesh, 60000))), frame_rate};
  if (kind == "rigid+x1.5+crop40") return {crop(rate(rigid(mesh), 1.5), 0.4), frame_rate * 1.5};
  std::fprintf(stderr, "retrieval_bench: unknown variant %s\n", kind.c_str());
  std::exit(2);
}

std::vector<std::string> ShapeChangeKinds() {
  return {"offset", "stretch-x", "stretch-y", "stretch-z"};
}

std::vector<double> ShapeChangeLevels(const std::string& kind) {
  if (kind == "offset") return {0.005, 0.01, 0.02, 0.03, 0.04};
  return {1.2, 1.4, 1.6};
}

DeformingMesh MakeShapeChange(const DeformingMesh& mesh, const ShapeChange& change) {
  if (change.kind == "offset") return OrExit(synthetic::NormalOffset(mesh, change.level));
  const int axis = change.kind.back() - 'x';
  return OrExit(synthetic::AxisStretch(mesh, axis, change.level));
}

}  // namespace gallop::bench
