#include "core/io/fbx.h"

#include <assimp/scene.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/io/assimp_scene.h"
#include "core/io/file_util.h"
#include "core/io/pc2.h"
#include "core/io/read_any.h"
#include "core/io/tinygltf.h"
#include "tests/core/io/fbx_writer.h"
#include "tests/core/io/gltf_builder.h"
#include "tests/core/io/skinned_tube.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::ExpectedSkinnedTube;
using ::gallop::testing::ExpectSameAnalysis;
using ::gallop::testing::FbxBytes;
using ::gallop::testing::GltfBuilder;
using ::gallop::testing::IsOk;
using ::gallop::testing::kRotationKeys;
using ::gallop::testing::kTranslationKeys;
using ::gallop::testing::MakeSkinnedTube;
using ::gallop::testing::SkinFile;
using ::gallop::testing::SkinnedTube;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// The FBX reader numbers vertices in order of first use by the triangles: `mesh` renumbered so.
DeformingMesh NumberedByFirstUse(const DeformingMesh& mesh) {
  std::vector<int> order;
  std::vector<int> new_index(mesh.num_vertices(), -1);
  TriangleMatrix triangles = mesh.triangles();
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      int& v = new_index[triangles(t, k)];
      if (v < 0) {
        v = static_cast<int>(order.size());
        order.push_back(triangles(t, k));
      }
      triangles(t, k) = v;
    }
  }
  std::vector<float> positions;
  for (int f = 0; f < mesh.num_frames(); ++f) {
    const float* frame = mesh.frame(f).data();
    for (const int v : order) positions.insert(positions.end(), frame + 3 * v, frame + 3 * v + 3);
  }
  absl::StatusOr<DeformingMesh> out = DeformingMesh::Create(
      std::move(triangles), static_cast<int>(order.size()), std::move(positions), mesh.source());
  EXPECT_THAT(out, IsOk());
  return *std::move(out);
}

// FBX stores rotations as Euler angles in degrees, which assimp turns back into quaternions in
// single precision: a few float roundings on coordinates of magnitude <= 9 (the glTF reader's
// test allows the same 2e-5 for its own float evaluation).
constexpr float kTolerance = 2e-5f;

float MaxDifference(const DeformingMesh& a, const DeformingMesh& b) {
  EXPECT_EQ(a.positions().size(), b.positions().size());
  float most = 0;
  for (size_t k = 0; k < std::min(a.positions().size(), b.positions().size()); ++k) {
    most = std::max(most, std::abs(a.positions()[k] - b.positions()[k]));
  }
  return most;
}

std::vector<double> KeyTimes() {
  std::vector<double> times;
  for (int k = 0; k < kRotationKeys; ++k)
    times.push_back(static_cast<double>(k) / (kRotationKeys - 1));
  for (int k = 0; k < kTranslationKeys; ++k) {
    times.push_back(static_cast<double>(k) / (kTranslationKeys - 1));
  }
  std::sort(times.begin(), times.end());
  // 1/12 and 1/8 steps share 0, 1/4, 1/2, 3/4 and 1.
  times.erase(std::unique(times.begin(), times.end(),
                          [](double a, double b) { return std::abs(a - b) < 1e-9; }),
              times.end());
  return times;
}

// The skinned tube's glTF without the transform on the skinned mesh's node: glTF ignores it,
// but assimp's glTF importer keeps it and its FBX exporter then bakes it into the bind pose.
GltfBuilder FbxSkinFile(const SkinnedTube& tube) {
  GltfBuilder model = SkinFile(tube);
  for (tinygltf::Node& node : model.model().nodes) {
    if (node.skin >= 0) node.translation.clear();
  }
  return model;
}

// A one-triangle mesh node, beside an empty root node: assimp's FBX exporter writes a scene's
// root node as the FBX root and drops its name, which would orphan the mesh node's channels.
GltfBuilder TriangleFile() {
  GltfBuilder b;
  tinygltf::Node origin;
  origin.name = "origin";
  b.AddRootNode(origin);
  const int node = b.AddMeshNode({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.model().nodes[node].name = "tri";
  return b;
}

absl::Status WriteFbx(GltfBuilder& model, const std::filesystem::path& file) {
  absl::StatusOr<std::string> bytes = FbxBytes(model);
  if (!bytes.ok()) return bytes.status();
  return WriteStringToFile(file, *bytes);
}

TEST(FbxTest, SkinnedAnimationReadsAsTheObjPc2OfTheSameFrames) {
  const SkinnedTube tube = MakeSkinnedTube();
  GltfBuilder model = FbxSkinFile(tube);
  testing::TempDir dir;
  ASSERT_THAT(WriteFbx(model, dir.path() / "wave.fbx"), IsOk());
  const DeformingMesh expected = NumberedByFirstUse(ExpectedSkinnedTube(tube, KeyTimes()));
  ASSERT_THAT(WriteObjPc2(expected, dir.path() / "wave.obj"), IsOk());

  const absl::StatusOr<DeformingMesh> fbx = ReadDeformingMesh(dir.path() / "wave.fbx");
  const absl::StatusOr<DeformingMesh> pc2 = ReadDeformingMesh(dir.path() / "wave.pc2");
  ASSERT_THAT(fbx, IsOk());
  ASSERT_THAT(pc2, IsOk());
  EXPECT_EQ(fbx->source(), (dir.path() / "wave.fbx").string());
  EXPECT_EQ(fbx->num_frames(), 17);
  EXPECT_EQ(fbx->num_vertices(), pc2->num_vertices());
  EXPECT_EQ(fbx->triangles(), pc2->triangles());
  EXPECT_LT(MaxDifference(*fbx, *pc2), kTolerance);
  ExpectSameAnalysis(*fbx, *pc2);
}

TEST(FbxTest, SampleRateSamplesFromTheFirstToTheLastKey) {
  const SkinnedTube tube = MakeSkinnedTube();
  GltfBuilder model = FbxSkinFile(tube);
  testing::TempDir dir;
  ASSERT_THAT(WriteFbx(model, dir.path() / "wave.fbx"), IsOk());
  DeformingMeshReadOptions options;
  options.sample_rate = 10;
  const absl::StatusOr<DeformingMesh> fbx = ReadDeformingMesh(dir.path() / "wave.fbx", options);
  ASSERT_THAT(fbx, IsOk());
  std::vector<double> times;
  for (int k = 0; k <= 10; ++k) times.push_back(k / 10.0);
  EXPECT_LT(MaxDifference(*fbx, NumberedByFirstUse(ExpectedSkinnedTube(tube, times))), kTolerance);
}

TEST(FbxTest, AnimationIsChosenByNameOrIndexAndRequiredWhenSeveral) {
  GltfBuilder b = TriangleFile();
  const int node = 1;
  b.AddChannel(0, "walk", node, "translation", {0, 1}, {0, 0, 0, 1, 0, 0});
  b.AddChannel(1, "run", node, "translation", {0, 0.5f, 1}, {0, 0, 0, 2, 0, 0, 4, 0, 0});
  testing::TempDir dir;
  const std::filesystem::path file = dir.path() / "two.fbx";
  ASSERT_THAT(WriteFbx(b, file), IsOk());
  EXPECT_THAT(ReadFbx(file), StatusIs(absl::StatusCode::kInvalidArgument,
                                      HasSubstr("holds 2 animations (0 'walk', 1 'run')")));
  DeformingMeshReadOptions options;
  options.animation = "run";
  ASSERT_THAT(ReadFbx(file, options), IsOk());
  EXPECT_EQ(ReadFbx(file, options)->num_frames(), 3);
  EXPECT_FLOAT_EQ(ReadFbx(file, options)->frame(2)(0, 0), 4);
  options.animation = "0";
  ASSERT_THAT(ReadFbx(file, options), IsOk());
  EXPECT_EQ(ReadFbx(file, options)->num_frames(), 2);
  options.animation = "2";
  EXPECT_THAT(ReadFbx(file, options),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no animation named '2'")));
}

TEST(FbxTest, SceneWithoutAnimationIsRefusedWithOrWithoutAChoice) {
  GltfBuilder b = TriangleFile();
  testing::TempDir dir;
  const std::filesystem::path file = dir.path() / "still.fbx";
  ASSERT_THAT(WriteFbx(b, file), IsOk());
  DeformingMeshReadOptions options;
  for (const char* choice : {"", "walk", "0"}) {
    options.animation = choice;
    EXPECT_THAT(ReadDeformingMesh(file, options),
                StatusIs(absl::StatusCode::kInvalidArgument,
                         HasSubstr(file.string() + ": holds no animation")))
        << choice;
  }
}

TEST(FbxTest, TruncatedOrForeignBytesAreRefusedNamingTheFile) {
  GltfBuilder model = FbxSkinFile(MakeSkinnedTube());
  const absl::StatusOr<std::string> bytes = FbxBytes(model);
  ASSERT_THAT(bytes, IsOk());
  testing::TempDir dir;
  const std::filesystem::path cut = dir.path() / "cut.fbx";
  for (size_t keep : {size_t{0}, size_t{30}, size_t{400}, bytes->size() / 3, bytes->size() / 2,
                      bytes->size() - 40}) {
    ASSERT_THAT(WriteStringToFile(cut, bytes->substr(0, keep)), IsOk());
    EXPECT_THAT(ReadDeformingMesh(cut),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(cut.string())))
        << keep << " bytes";
  }
  const std::filesystem::path obj = dir.path() / "obj.fbx";
  ASSERT_THAT(WriteStringToFile(obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), IsOk());
  EXPECT_THAT(ReadFbx(obj), StatusIs(absl::StatusCode::kInvalidArgument,
                                     HasSubstr(obj.string() + ": not an FBX file")));
  const std::filesystem::path binary = dir.path() / "binary.fbx";
  ASSERT_THAT(WriteStringToFile(binary, std::string("Kaydara FBX Binary  \0\x1a\0", 23) +
                                            std::string(40, '\xff')),
              IsOk());
  EXPECT_THAT(ReadFbx(binary),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr(binary.string() + ": not an FBX file assimp can import: ")));
  EXPECT_THAT(ReadFbx(dir.path() / "missing.fbx"), StatusIs(absl::StatusCode::kNotFound));
}

TEST(FbxTest, FbxOlderThan2011IsRefusedWithAssimpsReason) {
  GltfBuilder model = FbxSkinFile(MakeSkinnedTube());
  absl::StatusOr<std::string> bytes = FbxBytes(model);
  ASSERT_THAT(bytes, IsOk());
  const size_t at = bytes->find("FBXVersion: 7500");
  ASSERT_NE(at, std::string::npos);
  bytes->replace(at, 16, "FBXVersion: 6100");
  EXPECT_THAT(ParseFbx(*bytes, "old.fbx"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("old.fbx: not an FBX file assimp can import: FBX-DOM unsupported, "
                                 "old format version")));
}

// The assimp scene of the skinned tube, for edits that no exporter would write.
class AssimpSceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GltfBuilder model = FbxSkinFile(MakeSkinnedTube());
    absl::StatusOr<std::unique_ptr<aiScene>> scene = testing::AssimpSceneOf(model);
    ASSERT_THAT(scene, IsOk());
    scene_ = *std::move(scene);
    ASSERT_EQ(scene_->mNumMeshes, 1u);
    ASSERT_EQ(scene_->mMeshes[0]->mNumBones, 2u);
    ASSERT_EQ(scene_->mNumAnimations, 1u);
  }

  absl::Status Convert(int64_t max_values = int64_t{1} << 24) {
    return AssimpSceneToGltfModel(*scene_, "edited.fbx", max_values).status();
  }

  aiMesh& mesh() { return *scene_->mMeshes[0]; }
  aiNodeAnim& channel(unsigned c) { return *scene_->mAnimations[0]->mChannels[c]; }

  std::unique_ptr<aiScene> scene_;
};

TEST_F(AssimpSceneTest, UneditedSceneConverts) { EXPECT_THAT(Convert(), IsOk()); }

TEST_F(AssimpSceneTest, BoneWeightOfAMissingVertexIsRefusedWithTheField) {
  mesh().mBones[1]->mWeights[3].mVertexId = 9999;
  EXPECT_THAT(Convert(), StatusIs(absl::StatusCode::kInvalidArgument,
                                  HasSubstr("edited.fbx: meshes[0].bones[1].weights[3]: vertex "
                                            "9999 out of range (160 vertices)")));
}

TEST_F(AssimpSceneTest, BoneWithoutANodeIsRefusedWithTheField) {
  mesh().mBones[0]->mName = aiString("nobody");
  EXPECT_THAT(Convert(), StatusIs(absl::StatusCode::kInvalidArgument,
                                  HasSubstr("meshes[0].bones[0].name 'nobody' is the name of "
                                            "no node")));
}

TEST_F(AssimpSceneTest, NonTriangleFaceIsRefusedWithTheField) {
  aiFace& face = mesh().mFaces[5];
  delete[] face.mIndices;
  face.mNumIndices = 4;
  face.mIndices = new unsigned[4]{0, 1, 2, 3};
  EXPECT_THAT(Convert(), StatusIs(absl::StatusCode::kInvalidArgument,
                                  HasSubstr("meshes[0].faces[5] has 4 corners")));
}

TEST_F(AssimpSceneTest, BadKeysAreRefusedWithTheField) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  aiNodeAnim& ch = channel(0);
  ASSERT_GE(ch.mNumRotationKeys + ch.mNumPositionKeys, 3u);
  aiNodeAnim& keyed = ch.mNumRotationKeys >= 3 ? ch : channel(1);
  const bool rotation = keyed.mNumRotationKeys >= 3;
  const std::string field = absl::StrCat("animations[0].channels[", &keyed == &ch ? 0 : 1, "].",
                                         rotation ? "rotationKeys" : "positionKeys", "[2]");
  auto& key_time = rotation ? keyed.mRotationKeys[2].mTime : keyed.mPositionKeys[2].mTime;
  const double saved = key_time;
  key_time = -1;
  EXPECT_THAT(Convert(), StatusIs(absl::StatusCode::kInvalidArgument,
                                  HasSubstr(field + " at -1 ticks comes before key 1")));
  key_time = saved;
  if (rotation) {
    keyed.mRotationKeys[2].mValue.x = nan;
  } else {
    keyed.mPositionKeys[2].mValue.x = nan;
  }
  EXPECT_THAT(Convert(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(field + " is not finite")));
}

TEST_F(AssimpSceneTest, ChannelWithoutKeysOrNodeIsRefusedWithTheField) {
  aiNodeAnim& ch = channel(0);
  const aiString name = ch.mNodeName;
  ch.mNodeName = aiString("ghost");
  EXPECT_THAT(Convert(), StatusIs(absl::StatusCode::kInvalidArgument,
                                  HasSubstr("animations[0].channels[0].nodeName 'ghost' is the "
                                            "name of no node")));
  ch.mNodeName = name;
  ch.mNumPositionKeys = ch.mNumRotationKeys = ch.mNumScalingKeys = 0;
  EXPECT_THAT(Convert(), StatusIs(absl::StatusCode::kInvalidArgument,
                                  HasSubstr("animations[0].channels[0] has no keys")));
}

TEST_F(AssimpSceneTest, TooManyValuesAreResourceExhausted) {
  EXPECT_THAT(Convert(100), StatusIs(absl::StatusCode::kResourceExhausted,
                                     HasSubstr("edited.fbx: meshes[0]: the scene's values exceed "
                                               "100")));
}

TEST_F(AssimpSceneTest, MorphAnimationIsRefusedAsUnsupported) {
  aiAnimation& animation = *scene_->mAnimations[0];
  animation.mNumMorphMeshChannels = 1;
  animation.mMorphMeshChannels = new aiMeshMorphAnim* [1] { new aiMeshMorphAnim };
  EXPECT_THAT(Convert(), StatusIs(absl::StatusCode::kInvalidArgument,
                                  HasSubstr("animations[0] 'wave' animates blend shapes, which "
                                            "is not supported")));
}

}  // namespace
}  // namespace gallop
