#include "core/io/draco_frames.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/io/file_util.h"
#include "core/io/pc2.h"
#include "tests/core/io/test_meshes.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::HasSubstr;

// Draco quantizes each frame on a grid of 2^bits - 1 steps over the frame's largest extent, so a
// coordinate is off by at most half a step (plus float rounding of the dequantization).
double QuantizationBound(const DeformingMesh& mesh, int p, int bits) {
  const auto frame = mesh.frame(p);
  const double extent = (frame.colwise().maxCoeff() - frame.colwise().minCoeff()).maxCoeff();
  const double magnitude = frame.cwiseAbs().maxCoeff();
  return 0.5 * extent / ((1 << bits) - 1) + 1e-6 * (extent + magnitude);
}

void ExpectWithinQuantization(const DeformingMesh& expected, const DeformingMesh& actual,
                              int bits) {
  ASSERT_EQ(actual.num_frames(), expected.num_frames());
  ASSERT_EQ(actual.num_vertices(), expected.num_vertices());
  for (int p = 0; p < expected.num_frames(); ++p) {
    const double bound = QuantizationBound(expected, p, bits);
    const double error = (actual.frame(p) - expected.frame(p)).cwiseAbs().maxCoeff();
    EXPECT_LE(error, bound) << "frame " << p;
  }
}

// A strip whose middle vertex 2 is shared by two fans that touch only there (non-manifold):
// edgebreaker splits it into two points on encode.
DeformingMesh Bowtie() {
  TriangleMatrix triangles(2, 3);
  triangles << 0, 1, 2, 2, 3, 4;
  std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0.5f, 1, 0, 0, 2, 0, 1, 2,    0,
                                  0, 0, 1, 1, 0, 1, 0.5f, 1, 1, 0, 2, 1, 1, 2.5f, 1};
  auto mesh = DeformingMesh::Create(triangles, 5, positions, "bowtie");
  EXPECT_THAT(mesh, IsOk());
  return *std::move(mesh);
}

TEST(DracoFramesTest, LosslessRoundTripRestoresTheUsersVertexOrder) {
  const DeformingMesh mesh = testing::WavyGrid();
  DracoEncodeOptions options;
  options.position_quantization_bits = 0;
  auto frames = EncodeDracoFrames(mesh, options);
  ASSERT_THAT(frames, IsOk());
  ASSERT_EQ(frames->size(), 4u);
  auto decoded = DecodeDracoFrames(*frames, "grid.drc");
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(decoded->source(), "grid.drc");
  EXPECT_EQ(decoded->positions(), mesh.positions());
  EXPECT_EQ(testing::TriangleSet(decoded->triangles()), testing::TriangleSet(mesh.triangles()));
  EXPECT_TRUE(decoded->original_vertex_ids().empty());
}

TEST(DracoFramesTest, EdgebreakerReordersTrianglesButKeepsOrientation) {
  const DeformingMesh mesh = testing::WavyGrid(8, 7, 2);
  auto frames = EncodeDracoFrames(mesh);
  ASSERT_THAT(frames, IsOk());
  auto decoded = DecodeDracoFrames(*frames);
  ASSERT_THAT(decoded, IsOk());
  // The reorder is what makes the vertex-index attribute necessary; if Draco ever kept the order
  // this test would say so.
  EXPECT_NE(decoded->triangles(), mesh.triangles());
  EXPECT_EQ(testing::TriangleSet(decoded->triangles()), testing::TriangleSet(mesh.triangles()));
}

TEST(DracoFramesTest, QuantizedRoundTripStaysWithinHalfAGridStep) {
  const DeformingMesh mesh = testing::WavyGrid(9, 7, 5);
  for (int bits : {8, 11, 14, 20}) {
    for (DracoMethod method : {DracoMethod::kEdgebreaker, DracoMethod::kSequential}) {
      DracoEncodeOptions options;
      options.position_quantization_bits = bits;
      options.method = method;
      auto frames = EncodeDracoFrames(mesh, options);
      ASSERT_THAT(frames, IsOk());
      auto decoded = DecodeDracoFrames(*frames);
      ASSERT_THAT(decoded, IsOk());
      SCOPED_TRACE(::testing::Message()
                   << "bits " << bits << " method " << static_cast<int>(method));
      ExpectWithinQuantization(mesh, *decoded, bits);
      EXPECT_EQ(testing::TriangleSet(decoded->triangles()), testing::TriangleSet(mesh.triangles()));
    }
  }
}

TEST(DracoFramesTest, DefaultOptionsAreWithinTheirQuantizationBound) {
  const DeformingMesh mesh = testing::WavyGrid();
  const DracoEncodeOptions defaults;
  auto frames = EncodeDracoFrames(mesh);
  ASSERT_THAT(frames, IsOk());
  auto decoded = DecodeDracoFrames(*frames);
  ASSERT_THAT(decoded, IsOk());
  if (defaults.position_quantization_bits == 0) {
    EXPECT_EQ(decoded->positions(), mesh.positions());
  } else {
    ExpectWithinQuantization(mesh, *decoded, defaults.position_quantization_bits);
  }
}

TEST(DracoFramesTest, SequentialKeepsTriangleOrder) {
  const DeformingMesh mesh = testing::WavyGrid();
  DracoEncodeOptions options;
  options.method = DracoMethod::kSequential;
  options.position_quantization_bits = 0;
  auto decoded = DecodeDracoFrames(*EncodeDracoFrames(mesh, options));
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(decoded->triangles(), mesh.triangles());
  EXPECT_EQ(decoded->positions(), mesh.positions());
}

TEST(DracoFramesTest, EveryCompressionLevelDecodesInOneConsistentOrder) {
  const DeformingMesh mesh = testing::WavyGrid(7, 6, 3);
  for (int bits : {0, 14}) {
    for (int level = 0; level <= 10; ++level) {
      DracoEncodeOptions options;
      options.compression_level = level;
      options.position_quantization_bits = bits;
      auto frames = EncodeDracoFrames(mesh, options);
      ASSERT_THAT(frames, IsOk());
      // Decoding fails unless every frame came out in frame 0's vertex and face order.
      auto decoded = DecodeDracoFrames(*frames);
      ASSERT_THAT(decoded, IsOk()) << "bits " << bits << " level " << level;
      if (bits == 0) {
        EXPECT_EQ(decoded->positions(), mesh.positions()) << "level " << level;
      } else {
        ExpectWithinQuantization(mesh, *decoded, bits);
      }
    }
  }
}

TEST(DracoFramesTest, NonManifoldVertexSplitByEdgebreakerIsMergedBack) {
  const DeformingMesh mesh = Bowtie();
  DracoEncodeOptions options;
  options.position_quantization_bits = 0;
  auto decoded = DecodeDracoFrames(*EncodeDracoFrames(mesh, options));
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(decoded->num_vertices(), 5);
  EXPECT_EQ(decoded->positions(), mesh.positions());
  EXPECT_EQ(testing::TriangleSet(decoded->triangles()), testing::TriangleSet(mesh.triangles()));
}

TEST(DracoFramesTest, UnusedVertexIsRejectedByEdgebreakerAndKeptBySequential) {
  // The grid plus one vertex (the last) that no triangle uses.
  const DeformingMesh grid = testing::WavyGrid(4, 3, 2);
  const int used = grid.num_vertices();
  std::vector<float> positions;
  for (int p = 0; p < grid.num_frames(); ++p) {
    const float* frame = grid.frame(p).data();
    positions.insert(positions.end(), frame, frame + used * 3);
    positions.insert(positions.end(), {5.0f, -1.0f, 0.5f * p});
  }
  auto mesh = DeformingMesh::Create(grid.triangles(), used + 1, positions, "lonely");
  ASSERT_THAT(mesh, IsOk());

  auto edgebreaker = EncodeDracoFrames(*mesh);
  EXPECT_THAT(edgebreaker, StatusIs(absl::StatusCode::kInvalidArgument,
                                    HasSubstr("lonely: vertex 12 is used by no triangle")));

  DracoEncodeOptions options;
  options.method = DracoMethod::kSequential;
  options.position_quantization_bits = 0;
  auto decoded = DecodeDracoFrames(*EncodeDracoFrames(*mesh, options));
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(decoded->num_vertices(), used + 1);
  EXPECT_EQ(decoded->positions(), mesh->positions());
}

TEST(DracoFramesTest, MoreVerticesThanCornersIsRejectedAtEncode) {
  TriangleMatrix triangles(1, 3);
  triangles << 0, 1, 2;
  auto mesh = DeformingMesh::Create(triangles, 4, std::vector<float>(2 * 4 * 3, 1.0f), "sparse");
  ASSERT_THAT(mesh, IsOk());
  DracoEncodeOptions options;
  options.method = DracoMethod::kSequential;
  auto frames = EncodeDracoFrames(*mesh, options);
  EXPECT_THAT(frames, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(std::string(frames.status().message()),
              HasSubstr("sparse: 4 vertices for 1 triangles"));
}

struct BadFrames {
  const char* name;
  std::vector<std::string> frames;
  const char* message;
};

TEST(DracoFramesTest, RejectsEachInvalidFrameSetNamingTheFrame) {
  DracoEncodeOptions lossless;
  lossless.position_quantization_bits = 0;
  const DeformingMesh grid = testing::WavyGrid(6, 5, 3);
  const std::vector<std::string> good = *EncodeDracoFrames(grid, lossless);

  // Same vertices and face count, one cell's diagonal flipped: connectivity differs.
  TriangleMatrix flipped = grid.triangles();
  flipped.row(0) << 0, 1, 6;
  flipped.row(1) << 1, 7, 6;
  const std::vector<std::string> other =
      *EncodeDracoFrames(testing::WithTriangles(grid, flipped), lossless);
  // One triangle fewer (the last cell's second triangle dropped; its vertices stay used).
  const std::vector<std::string> fewer = *EncodeDracoFrames(
      testing::WithTriangles(grid, grid.triangles().topRows(grid.num_triangles() - 1)), lossless);
  // A larger grid: more faces.
  const std::vector<std::string> bigger = *EncodeDracoFrames(testing::WavyGrid(7, 5, 2), lossless);

  const BadFrames cases[] = {
      {"garbage in frame 1",
       {good[0], "definitely not draco", good[2]},
       "s: frame 1: not a Draco mesh"},
      {"garbage in frame 0", {std::string(64, '\x07'), good[1]}, "s: frame 0: not a Draco mesh"},
      {"empty frame", {good[0], ""}, "s: frame 1: not a Draco mesh"},
      {"truncated frame", {good[0], good[1].substr(0, good[1].size() / 2)}, "s: frame 1"},
      {"other connectivity",
       {good[0], good[1], other[2]},
       "s: frame 2: connectivity differs from frame 0 at face"},
      {"fewer faces", {good[0], fewer[1]}, "s: frame 1 has 39 faces, expected 40"},
      {"more faces", {good[0], good[1], bigger[1]}, "s: frame 2 has 48 faces, expected 40"},
      {"single frame", {good[0]}, "1 frame(s)"},
      {"no frames", {}, "s: no frames"},
  };
  for (const BadFrames& c : cases) {
    auto decoded = DecodeDracoFrames(c.frames, "s");
    EXPECT_THAT(decoded, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.name;
  }
}

TEST(DracoFramesTest, RejectsOptionsOutOfRange) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  DracoEncodeOptions bits;
  bits.position_quantization_bits = 31;
  EXPECT_THAT(std::string(EncodeDracoFrames(mesh, bits).status().message()),
              HasSubstr("position_quantization_bits is 31"));
  DracoEncodeOptions level;
  level.compression_level = 11;
  EXPECT_THAT(std::string(EncodeDracoFrames(mesh, level).status().message()),
              HasSubstr("compression_level is 11"));
}

TEST(DracoFramesTest, FolderRoundTripAndFileErrorsNameTheFile) {
  const DeformingMesh mesh = testing::WavyGrid();
  testing::TempDir dir;
  ASSERT_THAT(WriteDracoFolder(mesh, dir.path() / "anim"), IsOk());
  auto read = ReadDracoFolder(dir.path() / "anim");
  ASSERT_THAT(read, IsOk());
  EXPECT_EQ(read->source(), (dir.path() / "anim").string());
  ExpectWithinQuantization(mesh, *read, DracoEncodeOptions().position_quantization_bits);
  EXPECT_EQ(WriteDracoFolder(mesh, dir.path() / "anim").code(),
            absl::StatusCode::kFailedPrecondition);

  const std::vector<std::filesystem::path> files = {dir.path() / "anim" / "frame_0000.drc",
                                                    dir.path() / "anim" / "frame_0002.drc"};
  auto two = ReadDracoFrames(files);
  ASSERT_THAT(two, IsOk());
  EXPECT_EQ(two->num_frames(), 2);

  ASSERT_THAT(WriteStringToFile(dir.path() / "anim" / "frame_0003.drc", "junk"), IsOk());
  auto bad = ReadDracoFolder(dir.path() / "anim");
  EXPECT_THAT(bad, StatusIs(absl::StatusCode::kInvalidArgument,
                            HasSubstr("frame_0003.drc: frame 3: not a Draco mesh")));

  const std::vector<std::filesystem::path> missing = {files[0], dir.path() / "nope.drc"};
  EXPECT_THAT(ReadDracoFrames(missing), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(ReadDracoFolder(dir.path() / "none"), StatusIs(absl::StatusCode::kNotFound));
}

// The fixtures in tests/testdata were written by WriteDracoFolder from WavyGrid(5, 4, 3) with the
// options below (Draco 1.5.5); they pin the stream format, vertex-index attribute included. Set
// GALLOP_WRITE_DRACO_FIXTURES=<dir> to regenerate them there.
TEST(DracoFramesTest, CheckedInFixturesDecodeToTheGridTheyWereMadeFrom) {
  const DeformingMesh mesh = testing::WavyGrid(5, 4, 3);
  DracoEncodeOptions lossless;
  lossless.position_quantization_bits = 0;
  lossless.method = DracoMethod::kEdgebreaker;
  lossless.compression_level = 7;  // the valence connectivity coder, which the default skips
  DracoEncodeOptions quantized;
  quantized.position_quantization_bits = 12;
  quantized.method = DracoMethod::kSequential;
  quantized.compression_level = 3;
  if (const char* out = std::getenv("GALLOP_WRITE_DRACO_FIXTURES"); out != nullptr) {
    ASSERT_THAT(
        WriteDracoFolder(mesh, std::filesystem::path(out) / "draco_grid_lossless", lossless),
        IsOk());
    ASSERT_THAT(
        WriteDracoFolder(mesh, std::filesystem::path(out) / "draco_grid_q12_sequential", quantized),
        IsOk());
  }
  auto exact = ReadDracoFolder(testing::TestDataPath("draco_grid_lossless"));
  ASSERT_THAT(exact, IsOk());
  EXPECT_EQ(exact->positions(), mesh.positions());
  EXPECT_EQ(testing::TriangleSet(exact->triangles()), testing::TriangleSet(mesh.triangles()));

  auto coarse = ReadDracoFolder(testing::TestDataPath("draco_grid_q12_sequential"));
  ASSERT_THAT(coarse, IsOk());
  ExpectWithinQuantization(mesh, *coarse, 12);
  EXPECT_EQ(coarse->triangles(), mesh.triangles());
}

TEST(DracoFramesTest, HorseGallopSurvivesEncodeAndDecode) {
  GALLOP_REQUIRE_SHARED_DATA(data);
  auto mesh = ReadObjPc2(data / "horse-gallop.pc2");
  ASSERT_THAT(mesh, IsOk());
  ASSERT_EQ(mesh->num_frames(), 48);
  ASSERT_EQ(mesh->num_vertices(), 8431);
  ASSERT_EQ(mesh->num_triangles(), 16843);
  const DracoEncodeOptions defaults;
  auto frames = EncodeDracoFrames(*mesh, defaults);
  ASSERT_THAT(frames, IsOk());
  auto decoded = DecodeDracoFrames(*frames, "horse-gallop");
  ASSERT_THAT(decoded, IsOk());
  EXPECT_EQ(decoded->num_frames(), 48);
  EXPECT_EQ(decoded->num_vertices(), 8431);
  EXPECT_EQ(decoded->num_triangles(), 16843);
  EXPECT_EQ(testing::TriangleSet(decoded->triangles()), testing::TriangleSet(mesh->triangles()));
  if (defaults.position_quantization_bits == 0) {
    EXPECT_EQ(decoded->positions(), mesh->positions());
  } else {
    ExpectWithinQuantization(*mesh, *decoded, defaults.position_quantization_bits);
  }
}

}  // namespace
}  // namespace gallop
