#include "core/io/gltf.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "core/analysis_pipeline.h"
#include "core/io/draco_frames.h"
#include "core/io/file_util.h"
#include "core/io/pc2.h"
#include "core/io/read_any.h"
#include "core/synthetic/tube.h"
#include "tests/core/io/gltf_builder.h"
#include "tests/core/io/skinned_tube.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::ExpectedSkinnedTube;
using ::gallop::testing::ExpectSameAnalysis;
using ::gallop::testing::GltfBuilder;
using ::gallop::testing::IsOk;
using ::gallop::testing::kRotationKeys;
using ::gallop::testing::kTranslationKeys;
using ::gallop::testing::MakeSkinnedTube;
using ::gallop::testing::SkinFile;
using ::gallop::testing::SkinnedTube;
using ::gallop::testing::StatusIs;
using ::testing::AllOf;
using ::testing::HasSubstr;

// The tube of the thesis' figure 5-20, smaller, with coordinates rounded so that a morph-target
// file reproduces it bit for bit.
DeformingMesh RoundedTube() {
  synthetic::TubeOptions options = synthetic::Figure520TubeOptions();
  options.num_frames = 24;
  options.rings = 13;
  options.segments = 12;
  for (synthetic::TubeJoint& joint : options.joints) {
    for (synthetic::BendKey& key : joint.schedule) key.frame = key.frame * 24 / 60;
  }
  absl::StatusOr<DeformingMesh> tube = synthetic::MakeTube(options);
  EXPECT_THAT(tube, IsOk());
  return testing::RoundedTo4096ths(*tube);
}

TEST(GltfTest, MorphTargetAnimationReadsAsTheObjPc2OfTheSameFrames) {
  const DeformingMesh tube = RoundedTube();
  testing::TempDir dir;
  ASSERT_THAT(WriteObjPc2(tube, dir.path() / "tube.obj"), IsOk());
  GltfBuilder b = testing::MorphTargetFile(tube, 24, "bend");
  ASSERT_TRUE(b.Write(dir.path() / "tube.glb", true));
  ASSERT_TRUE(b.Write(dir.path() / "tube.gltf", false));

  const absl::StatusOr<DeformingMesh> pc2 = ReadDeformingMesh(dir.path() / "tube.obj");
  ASSERT_THAT(pc2, IsOk());
  for (const char* name : {"tube.glb", "tube.gltf"}) {
    const absl::StatusOr<DeformingMesh> gltf = ReadDeformingMesh(dir.path() / name);
    ASSERT_THAT(gltf, IsOk()) << name;
    EXPECT_EQ(gltf->num_frames(), tube.num_frames()) << name;
    EXPECT_EQ(gltf->triangles(), pc2->triangles()) << name;
    EXPECT_EQ(gltf->positions(), pc2->positions()) << name;
  }
  ExpectSameAnalysis(*ReadDeformingMesh(dir.path() / "tube.glb"), *pc2);
}

void ExpectNear(const DeformingMesh& a, const DeformingMesh& b) {
  ASSERT_EQ(a.positions().size(), b.positions().size());
  for (size_t k = 0; k < a.positions().size(); ++k) {
    ASSERT_NEAR(a.positions()[k], b.positions()[k], 2e-5) << "coordinate " << k;
  }
}

TEST(GltfTest, SkinnedAnimationSamplesTheUnionOfKeyframeTimesAsItsObjPc2) {
  const SkinnedTube tube = MakeSkinnedTube();
  std::vector<double> times;
  for (int k = 0; k < kRotationKeys; ++k)
    times.push_back(static_cast<float>(k) / (kRotationKeys - 1));
  for (int k = 0; k < kTranslationKeys; ++k) {
    times.push_back(static_cast<float>(k) / (kTranslationKeys - 1));
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  ASSERT_EQ(times.size(), 17u);  // 0, 1/12, 1/8, 1/6, 1/4, ... 1: 13 + 9 - 5 shared

  testing::TempDir dir;
  ASSERT_THAT(WriteObjPc2(ExpectedSkinnedTube(tube, times), dir.path() / "wave.obj"), IsOk());
  ASSERT_TRUE(SkinFile(tube).Write(dir.path() / "wave.glb", true));
  const absl::StatusOr<DeformingMesh> pc2 = ReadDeformingMesh(dir.path() / "wave.pc2");
  const absl::StatusOr<DeformingMesh> gltf = ReadDeformingMesh(dir.path() / "wave.glb");
  ASSERT_THAT(pc2, IsOk());
  ASSERT_THAT(gltf, IsOk());
  EXPECT_EQ(gltf->source(), (dir.path() / "wave.glb").string());
  EXPECT_EQ(gltf->triangles(), pc2->triangles());
  ExpectNear(*gltf, *pc2);
  ExpectSameAnalysis(*gltf, *pc2);
}

TEST(GltfTest, SampleRateSamplesFromTheFirstToTheLastKeyframe) {
  const SkinnedTube tube = MakeSkinnedTube();
  testing::TempDir dir;
  ASSERT_TRUE(SkinFile(tube).Write(dir.path() / "wave.gltf", false, /*embed=*/true));
  DeformingMeshReadOptions options;
  options.sample_rate = 10;
  const absl::StatusOr<DeformingMesh> gltf = ReadDeformingMesh(dir.path() / "wave.gltf", options);
  ASSERT_THAT(gltf, IsOk());
  std::vector<double> times;
  for (int k = 0; k <= 10; ++k) times.push_back(k / 10.0);
  ExpectNear(*gltf, ExpectedSkinnedTube(tube, times));
}

TEST(GltfTest, CubicSplineFollowsTheHermiteCurveOfItsTangents) {
  GltfBuilder b;
  const int node = b.AddMeshNode({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  // Keys at 0 s (x = 0, out-tangent 3 per s) and 1 s (x = 1, in-tangent 0): at s = 0.5 the
  // Hermite curve is 0.5 * 1 + 0.125 * 3 * 1 = 0.875. A LINEAR scale channel adds a key at 0.5 s.
  b.AddChannel(0, "", node, "translation", {0, 1},
               {0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0}, "CUBICSPLINE");
  b.AddChannel(0, "", node, "scale", {0, 0.5f}, {1, 1, 1, 1, 1, 1});
  testing::TempDir dir;
  ASSERT_TRUE(b.Write(dir.path() / "spline.glb", true));
  const absl::StatusOr<DeformingMesh> mesh = ReadGltf(dir.path() / "spline.glb");
  ASSERT_THAT(mesh, IsOk());
  ASSERT_EQ(mesh->num_frames(), 3);
  EXPECT_NEAR(mesh->frame(1)(0, 0), 0.875f, 1e-6);
  EXPECT_NEAR(mesh->frame(2)(0, 0), 1.0f, 1e-6);
}

TEST(GltfTest, DracoCompressedPrimitiveReadsAsItsUncompressedTwin) {
  const SkinnedTube tube = MakeSkinnedTube();
  GltfBuilder plain = SkinFile(tube);
  // Draco's sequential codec keeps point order, so vertex v stays vertex v.
  TriangleMatrix triangles(tube.indices.size() / 3, 3);
  for (size_t k = 0; k < tube.indices.size(); ++k) triangles(k / 3, k % 3) = tube.indices[k];
  std::vector<float> two_frames = tube.positions;
  two_frames.insert(two_frames.end(), tube.positions.begin(), tube.positions.end());
  const absl::StatusOr<DeformingMesh> still = DeformingMesh::Create(
      triangles, static_cast<int>(tube.positions.size() / 3), two_frames, "still");
  ASSERT_THAT(still, IsOk());
  DracoEncodeOptions sequential;
  sequential.method = DracoMethod::kSequential;
  const absl::StatusOr<std::vector<std::string>> drc = EncodeDracoFrames(*still, sequential);
  ASSERT_THAT(drc, IsOk());

  // The Draco file has no skin (this encoder writes positions only); both files move the mesh
  // node rigidly instead.
  GltfBuilder b;
  GltfBuilder u;
  for (GltfBuilder* f : {&b, &u}) {
    const int node = f->AddMeshNode(tube.positions, tube.indices);
    f->AddChannel(0, "spin", node, "rotation", {0, 1}, {0, 0, 0, 1, 0, 0.6f, 0, 0.8f});
  }
  tinygltf::Primitive& primitive = b.model().meshes[0].primitives[0];
  tinygltf::Value::Object attributes{{"POSITION", tinygltf::Value(0)}};
  tinygltf::Value::Object extension{
      {"bufferView", tinygltf::Value(b.AddView((*drc)[0].data(), (*drc)[0].size()))},
      {"attributes", tinygltf::Value(attributes)}};
  primitive.extensions["KHR_draco_mesh_compression"] = tinygltf::Value(extension);
  b.model().extensionsUsed.push_back("KHR_draco_mesh_compression");
  testing::TempDir dir;
  ASSERT_TRUE(b.Write(dir.path() / "draco.glb", true));
  ASSERT_TRUE(u.Write(dir.path() / "plain.glb", true));
  const absl::StatusOr<DeformingMesh> draco = ReadGltf(dir.path() / "draco.glb");
  const absl::StatusOr<DeformingMesh> uncompressed = ReadGltf(dir.path() / "plain.glb");
  ASSERT_THAT(draco, IsOk());
  ASSERT_THAT(uncompressed, IsOk());
  EXPECT_EQ(draco->positions(), uncompressed->positions());
  EXPECT_EQ(draco->num_triangles(), uncompressed->num_triangles());
  (void)plain;
}

// The skin file with one change, written as .glb; returns the read status.
template <typename Edit>
absl::Status ReadEdited(const std::filesystem::path& file, Edit edit,
                        const DeformingMeshReadOptions& options = {}) {
  GltfBuilder b = SkinFile(MakeSkinnedTube());
  edit(b.model());
  if (!b.Write(file, true)) return absl::InternalError("write failed");
  return ReadGltf(file, options).status();
}

TEST(GltfTest, BadFilesAreRefusedNamingTheFileAndTheField) {
  testing::TempDir dir;
  const std::filesystem::path file = dir.path() / "bad.glb";
  const std::string name = file.string();
  using absl::StatusCode::kInvalidArgument;

  EXPECT_THAT(
      ReadEdited(file, [](tinygltf::Model& m) { m.accessors[0].count += 1; }),
      StatusIs(kInvalidArgument,
               AllOf(HasSubstr(name), HasSubstr("meshes[0].primitives[0].attributes.POSITION"),
                     HasSubstr("exceeds bufferViews[0]"))));
  EXPECT_THAT(ReadEdited(file,
                         [](tinygltf::Model& m) {
                           const int weights = m.meshes[0].primitives[0].attributes.at("WEIGHTS_0");
                           m.accessors[weights].count -= 1;
                         }),
              StatusIs(kInvalidArgument,
                       AllOf(HasSubstr(name),
                             HasSubstr("attributes.WEIGHTS_0: 159 elements, POSITION has 160"))));
  EXPECT_THAT(ReadEdited(file, [](tinygltf::Model& m) { m.meshes[0].primitives[0].mode = 1; }),
              StatusIs(kInvalidArgument, HasSubstr("meshes[0].primitives[0].mode 1")));
  EXPECT_THAT(ReadEdited(file, [](tinygltf::Model& m) { m.meshes[0].primitives[0].indices = 99; }),
              StatusIs(kInvalidArgument, AllOf(HasSubstr(name), HasSubstr("indices accessor"))));
  EXPECT_THAT(ReadEdited(file, [](tinygltf::Model& m) { m.skins[0].joints = {0}; }),
              StatusIs(kInvalidArgument,
                       HasSubstr("attributes.JOINTS_0: vertex 70 names joint 1, skins[0] has 1")));
  EXPECT_THAT(ReadEdited(file,
                         [](tinygltf::Model& m) {
                           m.nodes[0].children = {1, 7};
                         }),
              StatusIs(kInvalidArgument, HasSubstr("nodes[0].children[1]: node 7 out of range")));
  EXPECT_THAT(ReadEdited(file,
                         [](tinygltf::Model& m) {
                           m.accessors[m.animations[0].samplers[1].output].count -= 1;
                         }),
              StatusIs(kInvalidArgument, HasSubstr("animations[0].samplers[1].output: 24 values, "
                                                   "expected 27 (9 keyframes x 3)")));
  DeformingMeshReadOptions walk;
  walk.animation = "walk";
  EXPECT_THAT(
      ReadEdited(
          file, [](tinygltf::Model&) {}, walk),
      StatusIs(kInvalidArgument, AllOf(HasSubstr(name), HasSubstr("no animation named 'walk'"),
                                       HasSubstr("0 'wave'"))));
}

TEST(GltfTest, IndexOutOfRangeIsRefusedWithThePosition) {
  GltfBuilder b;
  b.AddMeshNode({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 3});
  b.AddChannel(0, "", 0, "translation", {0, 1}, {0, 0, 0, 1, 0, 0});
  testing::TempDir dir;
  ASSERT_TRUE(b.Write(dir.path() / "i.glb", true));
  EXPECT_THAT(
      ReadGltf(dir.path() / "i.glb"),
      StatusIs(
          absl::StatusCode::kInvalidArgument,
          HasSubstr("meshes[0].primitives[0].indices[2]: vertex 3 out of range (3 vertices)")));
}

TEST(GltfTest, TruncatedGlbIsRefusedUndecoded) {
  testing::TempDir dir;
  ASSERT_TRUE(SkinFile(MakeSkinnedTube()).Write(dir.path() / "full.glb", true));
  absl::StatusOr<std::string> bytes = ReadFileToString(dir.path() / "full.glb");
  ASSERT_THAT(bytes, IsOk());
  for (size_t keep : {size_t{0}, size_t{11}, size_t{40}, bytes->size() / 2, bytes->size() - 1}) {
    const std::filesystem::path cut = dir.path() / "cut.glb";
    ASSERT_THAT(WriteStringToFile(cut, bytes->substr(0, keep)), IsOk());
    EXPECT_THAT(ReadGltf(cut),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(cut.string())))
        << keep << " bytes";
  }
}

TEST(GltfTest, AnimationIsChosenByNameOrIndexAndRequiredWhenSeveral) {
  GltfBuilder b;
  const int node = b.AddMeshNode({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.AddChannel(0, "walk", node, "translation", {0, 1}, {0, 0, 0, 1, 0, 0});
  b.AddChannel(1, "run", node, "translation", {0, 0.5f, 1}, {0, 0, 0, 2, 0, 0, 4, 0, 0});
  testing::TempDir dir;
  ASSERT_TRUE(b.Write(dir.path() / "two.gltf", false));
  const std::filesystem::path file = dir.path() / "two.gltf";
  EXPECT_THAT(ReadGltf(file), StatusIs(absl::StatusCode::kInvalidArgument,
                                       HasSubstr("holds 2 animations (0 'walk', 1 'run')")));
  DeformingMeshReadOptions options;
  options.animation = "run";
  ASSERT_THAT(ReadGltf(file, options), IsOk());
  EXPECT_EQ(ReadGltf(file, options)->num_frames(), 3);
  options.animation = "0";
  ASSERT_THAT(ReadGltf(file, options), IsOk());
  EXPECT_EQ(ReadGltf(file, options)->num_frames(), 2);
  options.animation = "2";
  EXPECT_THAT(ReadGltf(file, options),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no animation named '2'")));
}

TEST(GltfTest, PrimitivesOfSeveralNodesMergeInSceneOrder) {
  GltfBuilder b;
  const int first = b.AddMeshNode({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  const int second = b.AddMeshNode({0, 0, 0, 1, 0, 0, 0, 0, 1}, {0, 1, 2});
  b.model().nodes[second].translation = {5, 0, 0};
  b.AddChannel(0, "", first, "translation", {0, 1}, {0, 0, 0, 0, 2, 0});
  testing::TempDir dir;
  ASSERT_TRUE(b.Write(dir.path() / "two.glb", true));
  const absl::StatusOr<DeformingMesh> mesh = ReadGltf(dir.path() / "two.glb");
  ASSERT_THAT(mesh, IsOk());
  EXPECT_EQ(mesh->num_vertices(), 6);
  EXPECT_EQ(mesh->num_triangles(), 2);
  EXPECT_EQ(mesh->triangles()(1, 0), 3);
  EXPECT_FLOAT_EQ(mesh->frame(1)(0, 1), 2.0f);  // first node moved up
  EXPECT_FLOAT_EQ(mesh->frame(1)(3, 0), 5.0f);  // second node at its own translation
}

TEST(GltfTest, MemoryParseRefusesExternalBuffers) {
  GltfBuilder b;
  const int node = b.AddMeshNode({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.AddChannel(0, "", node, "translation", {0, 1}, {0, 0, 0, 1, 0, 0});
  testing::TempDir dir;
  ASSERT_TRUE(b.Write(dir.path() / "ext.gltf", false));
  absl::StatusOr<std::string> json = ReadFileToString(dir.path() / "ext.gltf");
  ASSERT_THAT(json, IsOk());
  EXPECT_THAT(ReadGltf(dir.path() / "ext.gltf"), IsOk());
  EXPECT_THAT(ParseGltf(*json, "memory"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("memory: not a glTF")));
}

}  // namespace
}  // namespace gallop
