// Writes the seed corpus of every fuzz target: make_corpus SOURCE_DIR OUT_DIR creates
// OUT_DIR/<target>/<seed> from small meshes, models and blobs built here and from the Draco and
// model fixtures in SOURCE_DIR/tests/testdata. Run once when an input layout changes; the output
// is checked in under tests/fuzz/corpus/.
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/coding.h"
#include "core/io/draco_frames.h"
#include "core/io/file_util.h"
#include "core/io/obj.h"
#include "core/similarity/motion_model.h"
#include "storage/blob_codec.h"
#include "tests/core/io/fbx_writer.h"
#include "tests/core/io/gltf_builder.h"
#include "tests/fuzz/fuzz_input.h"

namespace gallop::fuzz {
namespace {

namespace fs = std::filesystem;

struct Seed {
  std::string name;
  std::string bytes;
};

// A 3 x 3 vertex grid (8 triangles) over `frames` frames, each frame lifting the centre vertex.
DeformingMesh SmallGrid(int frames) {
  TriangleMatrix triangles(8, 3);
  triangles << 0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4, 3, 4, 7, 3, 7, 6, 4, 5, 8, 4, 8, 7;
  std::vector<float> positions;
  for (int p = 0; p < frames; ++p) {
    for (int v = 0; v < 9; ++v) {
      positions.insert(positions.end(), {0.5f * (v % 3), 0.5f * (v / 3), v == 4 ? 0.1f * p : 0});
    }
  }
  auto mesh = DeformingMesh::Create(std::move(triangles), 9, std::move(positions), "grid");
  GALLOP_FUZZ_CHECK(mesh.ok());
  return *std::move(mesh);
}

std::string Concat(const std::vector<std::string>& frames) {
  std::string out;
  for (const std::string& f : frames) out += f;
  return out;
}

std::vector<std::string> ReadFrames(const fs::path& dir) {
  auto files = ListFramesByNumber(dir, ".drc");
  GALLOP_FUZZ_CHECK(files.ok());
  std::vector<std::string> frames;
  for (const fs::path& file : *files) {
    auto bytes = ReadFileToString(file);
    GALLOP_FUZZ_CHECK(bytes.ok());
    frames.push_back(*std::move(bytes));
  }
  return frames;
}

std::vector<std::string> Encode(const DeformingMesh& mesh, DracoMethod method, int bits) {
  DracoEncodeOptions options;
  options.method = method;
  options.position_quantization_bits = bits;
  auto frames = EncodeDracoFrames(mesh, options);
  GALLOP_FUZZ_CHECK(frames.ok());
  return *std::move(frames);
}

std::vector<Seed> ObjSeeds() {
  const DeformingMesh grid = SmallGrid(1 + 1);
  return {
      {"grid.obj", FormatObj(absl::MakeConstSpan(grid.positions().data(), 27), grid.triangles())},
      {"forms.obj",
       "# comment\nv 0 0 0\nv 1.5 0 0 1.0\nvt 0 0\nvn 0 0 1\nv 0 +2 0 0.5 0.5 0.5\n"
       "v 1 1 -1e-1\r\ng part\nf 1 2 3\nf 2/1 4/1 3/1\nf 1//1 2//1 4//1\nf -4/1/1 -3/1/1 -1/1/1\n"},
      {"polygon.obj", "f 1 2 3 4 5\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 2 0\nv 0 1 0\n"},
      {"bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2147483648\n"},
  };
}

std::string Pc2(int points, int samples, size_t payload_floats) {
  std::string out("POINTCACHE2\0", 12);
  const int32_t version = 1;
  const float start = 0, rate = 1;
  out.append(reinterpret_cast<const char*>(&version), 4);
  out.append(reinterpret_cast<const char*>(&points), 4);
  out.append(reinterpret_cast<const char*>(&start), 4);
  out.append(reinterpret_cast<const char*>(&rate), 4);
  out.append(reinterpret_cast<const char*>(&samples), 4);
  for (size_t i = 0; i < payload_floats; ++i) {
    const float v = 0.25f * static_cast<float>(i % 7);
    out.append(reinterpret_cast<const char*>(&v), 4);
  }
  return out;
}

std::vector<Seed> Pc2Seeds() {
  return {{"two_samples.pc2", Pc2(4, 2, 24)},
          {"three_samples.pc2", Pc2(4, 3, 36)},
          {"truncated.pc2", Pc2(4, 3, 30)}};
}

// PLY of the small grid's first frame in each encoding the reader takes.
std::vector<Seed> PlySeeds() {
  const DeformingMesh grid = SmallGrid(2);
  const std::string vertex_header = absl::StrCat(
      "element vertex 9\nproperty float x\nproperty float y\nproperty float z\nelement face ",
      grid.num_triangles(), "\nproperty list uchar int vertex_indices\nend_header\n");
  std::string ascii = "ply\nformat ascii 1.0\ncomment grid\n" + vertex_header;
  std::string little = "ply\nformat binary_little_endian 1.0\n" + vertex_header;
  std::string big = "ply\nformat binary_big_endian 1.0\n" + vertex_header;
  for (int i = 0; i < 27; ++i) {
    const float c = grid.positions()[i];
    absl::StrAppend(&ascii, c, i % 3 == 2 ? "\n" : " ");
    PutLittleEndian(&little, std::bit_cast<uint32_t>(c), 4);
    PutBigEndian(&big, std::bit_cast<uint32_t>(c), 4);
  }
  for (int t = 0; t < grid.num_triangles(); ++t) {
    absl::StrAppend(&ascii, "3 ", grid.triangles()(t, 0), " ", grid.triangles()(t, 1), " ",
                    grid.triangles()(t, 2), "\n");
    little.push_back(3);
    big.push_back(3);
    for (int k = 0; k < 3; ++k) {
      PutLittleEndian(&little, static_cast<uint32_t>(grid.triangles()(t, k)), 4);
      PutBigEndian(&big, static_cast<uint32_t>(grid.triangles()(t, k)), 4);
    }
  }
  return {{"grid_ascii.ply", ascii},
          {"grid_little_endian.ply", little},
          {"grid_big_endian.ply", big},
          {"quad_extra_element.ply",
           "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
           "property double z\nproperty uchar i\nelement face 1\nproperty list uchar ushort "
           "vertex_index\nelement edge 1\nproperty int a\nproperty int b\nend_header\n"
           "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n4 0 1 2 3\n0 1\n"}};
}

std::vector<Seed> DracoSeeds(const fs::path& testdata) {
  const DeformingMesh grid = SmallGrid(3);
  return {
      {"grid_lossless.drc3", Concat(ReadFrames(testdata / "draco_grid_lossless"))},
      {"grid_q12_sequential.drc3", Concat(ReadFrames(testdata / "draco_grid_q12_sequential"))},
      {"small_edgebreaker_q10.drc3", Concat(Encode(grid, DracoMethod::kEdgebreaker, 10))},
      {"small_sequential_lossless.drc3", Concat(Encode(grid, DracoMethod::kSequential, 0))},
  };
}

std::string Upload(absl::string_view header, const std::vector<std::string>& frames, bool end) {
  std::string out;
  AppendUploadMessage(UploadOp::kHeader, header, &out);
  for (const std::string& f : frames) AppendUploadMessage(UploadOp::kFrame, f, &out);
  if (end) AppendUploadMessage(UploadOp::kEnd, "", &out);
  return out;
}

std::vector<Seed> UploadSeeds(const fs::path& testdata) {
  const std::vector<std::string> lossless = ReadFrames(testdata / "draco_grid_lossless");
  const std::vector<std::string> small = Encode(SmallGrid(2), DracoMethod::kSequential, 12);
  std::string frame_first;
  AppendUploadMessage(UploadOp::kFrame, small[0], &frame_first);
  AppendUploadMessage(UploadOp::kHeader, "late", &frame_first);
  return {
      {"three_frames.msg", Upload("upload 'grid'", lossless, true)},
      {"two_frames_no_end.msg", Upload("small", small, false)},
      {"frame_before_header.msg", frame_first},
  };
}

// A model of three small graphs, trained here so the seed is a few hundred bytes.
std::string SmallModelBlob() {
  Graph a{{NodeKind::kDeformed, NodeKind::kRigid}, {3, 1}, {{0, 1}}};
  Graph b{{NodeKind::kRigid, NodeKind::kRigid, NodeKind::kDeformed}, {1, 1, 2}, {{0, 1}, {1, 2}}};
  Graph c{{NodeKind::kRigid}, {5}, {}};
  MotionModelOptions options;
  options.num_clusters = 2;
  auto model = MotionModel::Train(std::vector<Graph>{a, b, c, a}, options);
  GALLOP_FUZZ_CHECK(model.ok());
  return model->Serialize();
}

// The model target appends the CRC-32 itself, so its seeds stop before the checksum.
std::string WithoutCrc(const std::string& blob) { return blob.substr(0, blob.size() - 4); }

std::vector<Seed> ModelSeeds(const fs::path& testdata) {
  auto v1 = ReadFileToString(testdata / "motion_model_v1.bin");
  GALLOP_FUZZ_CHECK(v1.ok());
  return {{"v1_fixture.body", WithoutCrc(*v1)},
          {"small.body", WithoutCrc(SmallModelBlob())},
          {"small_with_crc.blob", SmallModelBlob()}};
}

std::string Tagged(BlobKind kind, std::string blob) {
  return std::string(1, static_cast<char>(kind)) + blob;
}

std::vector<Seed> BlobSeeds() {
  Graph g{{NodeKind::kRigid, NodeKind::kDeformed, NodeKind::kRigid}, {7, 300, 0}, {{0, 1}, {0, 2}}};
  return {
      {"int_list", Tagged(BlobKind::kIntList, storage::EncodeIntList({0, 5, 200, 70000}))},
      {"ascending_list",
       Tagged(BlobKind::kAscendingList, storage::EncodeAscendingList({1, 2, 130, 20000}))},
      {"graph", Tagged(BlobKind::kGraph, storage::EncodeGraph(g, {0, 3}))},
      {"double_matrix", Tagged(BlobKind::kDoubleMatrix,
                               storage::EncodeDoubleMatrix(2, 3, {1, -2, 0.5, 0, 1e300, 3}))},
  };
}

// Two triangles skinned to a root joint and its child, with a clip "walk" rotating the child
// and moving the root.
gallop::testing::GltfBuilder SkinSeedModel() {
  using gallop::testing::GltfBuilder;
  const std::vector<float> triangle = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  GltfBuilder b;
  tinygltf::Node root;
  root.name = "root";
  root.children = {1};
  b.AddRootNode(root);
  tinygltf::Node upper;
  upper.name = "upper";
  upper.translation = {0, 1, 0};
  b.model().nodes.push_back(upper);
  const int mesh = b.AddMeshNode(triangle, {0, 1, 2, 1, 3, 2});
  b.model().nodes[mesh].name = "skin";
  tinygltf::Primitive& primitive = b.model().meshes[0].primitives[0];
  primitive.attributes["JOINTS_0"] = b.AddJoints({0, 1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0});
  primitive.attributes["WEIGHTS_0"] =
      b.AddFloats({0.5f, 0.5f, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}, TINYGLTF_TYPE_VEC4);
  tinygltf::Skin skin;
  skin.joints = {0, 1};
  b.model().skins.push_back(skin);
  b.model().nodes[mesh].skin = 0;
  b.AddChannel(0, "walk", 1, "rotation", {0, 1}, {0, 0, 0, 1, 0, 0, 0.6f, 0.8f});
  b.AddChannel(0, "walk", 0, "translation", {0, 0.25f, 1}, {0, 0, 0, 1, 0, 0, 2, 0, 0});
  return b;
}

// gltf_fuzzer seeds: the first byte is the fuzzer's option byte (0: keyframe times, the only
// animation), then the file.
std::vector<Seed> GltfSeeds() {
  using gallop::testing::GltfBuilder;
  std::vector<Seed> seeds;
  const auto add = [&seeds](const std::string& name, GltfBuilder& b, bool binary, char mode) {
    seeds.push_back({name, std::string(1, mode) + b.Bytes(binary)});
  };
  const std::vector<float> triangle = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  {
    GltfBuilder b;
    const int node = b.AddMeshNode(triangle, {0, 1, 2, 1, 3, 2});
    b.model().meshes[0].primitives[0].targets.push_back(
        {{"POSITION", b.AddFloats({0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0}, TINYGLTF_TYPE_VEC3)}});
    b.AddChannel(0, "walk", node, "weights", {0, 0.5f, 1}, {0, 1, 0}, "STEP");
    add("morph.glb", b, true, 0);
    add("morph_sampled_by_name.gltf", b, false, 3);
  }
  {
    GltfBuilder b = SkinSeedModel();
    b.AddChannel(1, "run", 0, "scale", {0, 1},
                 {0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0, 2, 2, 2, 0, 0, 0}, "CUBICSPLINE");
    add("skin_walk.glb", b, true, 2);
    add("skin_run_sampled.glb", b, true, 7);
  }
  return seeds;
}

// fbx_fuzzer seeds: the option byte, then the ASCII FBX assimp exports of the skin seed (with a
// second clip "run" for the choice by index).
std::vector<Seed> FbxSeeds() {
  std::vector<Seed> seeds;
  gallop::testing::GltfBuilder b = SkinSeedModel();
  // assimp 5.2.5's glTF importer dereferences null on a skin without inverseBindMatrices.
  std::vector<float> identities(32, 0.0f);
  for (int k = 0; k < 4; ++k) identities[5 * k] = identities[16 + 5 * k] = 1;
  b.model().skins[0].inverseBindMatrices = b.AddFloats(identities, TINYGLTF_TYPE_MAT4);
  absl::StatusOr<std::string> walk = gallop::testing::FbxBytes(b);
  GALLOP_FUZZ_CHECK(walk.ok());
  seeds.push_back({"skin_walk.fbx", std::string(1, 2) + *walk});
  b.AddChannel(1, "run", 0, "translation", {0, 1}, {0, 0, 0, 0, 2, 0});
  absl::StatusOr<std::string> two = gallop::testing::FbxBytes(b);
  GALLOP_FUZZ_CHECK(two.ok());
  seeds.push_back({"skin_run_sampled_by_index.fbx", std::string(1, 7) + *two});
  return seeds;
}

void WriteSeeds(const fs::path& dir, const std::vector<Seed>& seeds) {
  fs::create_directories(dir);
  for (const Seed& seed : seeds) {
    GALLOP_FUZZ_CHECK(WriteStringToFile(dir / seed.name, seed.bytes).ok());
  }
  std::printf("%s: %zu seeds\n", dir.string().c_str(), seeds.size());
}

}  // namespace
}  // namespace gallop::fuzz

int main(int argc, char** argv) {
  using namespace gallop::fuzz;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SOURCE_DIR OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path testdata = fs::path(argv[1]) / "tests" / "testdata";
  const fs::path out = argv[2];
  WriteSeeds(out / "obj_fuzzer", ObjSeeds());
  WriteSeeds(out / "pc2_fuzzer", Pc2Seeds());
  WriteSeeds(out / "ply_fuzzer", PlySeeds());
  WriteSeeds(out / "draco_frames_fuzzer", DracoSeeds(testdata));
  WriteSeeds(out / "gltf_fuzzer", GltfSeeds());
  WriteSeeds(out / "fbx_fuzzer", FbxSeeds());
  WriteSeeds(out / "upload_assembler_fuzzer", UploadSeeds(testdata));
  WriteSeeds(out / "motion_model_fuzzer", ModelSeeds(testdata));
  WriteSeeds(out / "blob_codec_fuzzer", BlobSeeds());
  return 0;
}
