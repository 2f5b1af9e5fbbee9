// ParsePly / ReadPlyFolder: what Gallop writes reads back exactly, the three encodings agree,
// and every malformed file is refused naming the line, item or face.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/coding.h"
#include "core/io/file_util.h"
#include "core/io/ply.h"
#include "core/io/read_any.h"
#include "tests/core/io/test_meshes.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::HasSubstr;

// Writes every frame of `mesh` to dir/frame_<p>.ply as WritePlyWithFaceColors does.
void WritePlyFolder(const DeformingMesh& mesh, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::vector<std::array<uint8_t, 3>> grey(mesh.num_triangles(), {{128, 128, 128}});
  for (int p = 0; p < mesh.num_frames(); ++p) {
    const PositionMatrix frame = mesh.frame(p);
    ASSERT_THAT(WritePlyWithFaceColors(dir / absl::StrCat("frame_", p, ".ply"), frame,
                                       mesh.triangles(), grey),
                IsOk());
  }
}

TEST(PlyReaderTest, AFolderOfWrittenFramesReadsBackBitForBit) {
  const DeformingMesh mesh = testing::WavyGrid(6, 5, 4);
  testing::TempDir dir;
  WritePlyFolder(mesh, dir.path() / "plys");
  for (auto read : {ReadPlyFolder(dir.path() / "plys"), ReadDeformingMesh(dir.path() / "plys")}) {
    ASSERT_THAT(read, IsOk());
    EXPECT_EQ(read->num_frames(), 4);
    EXPECT_EQ(read->triangles(), mesh.triangles());
    EXPECT_EQ(read->positions(), mesh.positions());
  }
}

// A unit square (4 vertices, one quad) with an extra vertex property and an extra element, in
// ascii; the same in both binary byte orders with double coordinates and ushort indices.
constexpr char kAsciiSquare[] =
    "ply\nformat ascii 1.0\ncomment a square\nelement vertex 4\nproperty float x\n"
    "property float y\nproperty float z\nproperty uchar intensity\nelement face 1\n"
    "property list uchar int vertex_indices\nelement edge 1\nproperty int a\nproperty int b\n"
    "end_header\n0 0 0 7\n1 0 0 7\n1 1 0.5 7\n0 1 0 7\n4 0 1 2 3\n0 1\n";

std::string BinarySquare(bool big_endian) {
  std::string out = absl::StrCat(
      "ply\nformat ", big_endian ? "binary_big_endian" : "binary_little_endian",
      " 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list uchar ushort vertex_indices\nend_header\n");
  const double xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.5}, {0, 1, 0}};
  const auto put = [&](uint64_t v, int bytes) {
    big_endian ? PutBigEndian(&out, v, bytes) : PutLittleEndian(&out, v, bytes);
  };
  for (const auto& v : xyz) {
    for (double c : v) put(std::bit_cast<uint64_t>(c), 8);
  }
  put(4, 1);
  for (int i = 0; i < 4; ++i) put(i, 2);
  return out;
}

TEST(PlyReaderTest, AsciiAndBothBinaryOrdersGiveTheSameFannedMesh) {
  for (const std::string& bytes :
       {std::string(kAsciiSquare), BinarySquare(false), BinarySquare(true)}) {
    auto mesh = ParsePly(bytes, "square.ply");
    ASSERT_THAT(mesh, IsOk());
    EXPECT_EQ(mesh->positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0.5f, 0, 1, 0}));
    TriangleMatrix fan(2, 3);
    fan << 0, 1, 2, 0, 2, 3;
    EXPECT_EQ(mesh->triangles, fan);
  }
}

TEST(PlyReaderTest, EachMalformedFileIsRefusedNamingWhere) {
  const std::string head = "ply\nformat binary_little_endian 1.0\n";
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const std::string faces = "element face 1\nproperty list uchar int vertex_indices\n";
  const struct {
    std::string bytes;
    const char* message;
  } cases[] = {
      {"obj\n", "header line 1: not a PLY file"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n", "no end_header line"},
      {"ply\nformat foo 1.0\nend_header\n", "header line 2: unknown format 'foo'"},
      {"ply\nelement vertex 0\nend_header\n", "header has no format"},
      {head + "element vertex 3\nproperty half x\nend_header\n", "unknown property type 'half'"},
      {head + "property float x\nend_header\n", "property before any element"},
      {head + "element vertex 4294967295\n" + xyz + faces + "end_header\n",
       "element vertex declares 4294967295 items, more than the remaining 0 bytes"},
      {head + "element vertex 1\nproperty float x\nproperty float y\n" + faces + "end_header\n" +
           std::string(8, '\0'),
       "element vertex lacks one of the properties x, y, z"},
      {head + "element vertex 1\n" + xyz + "end_header\n" + std::string(12, '\0'),
       "needs both a vertex and a face element"},
      {"ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + faces +
           "end_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
       "face 0 has 2 corners"},
      {"ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + faces +
           "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
       "triangle 0 refers to vertex 3, outside [0, 3)"},
      {"ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + faces +
           "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1\n",
       "triangle 0 repeats a vertex"},
      {"ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + faces +
           "end_header\n0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n",
       "element vertex item 1: truncated or malformed value"},
      {"ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + faces +
           "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
       "face 0: vertex index -1 is not valid"},
      {"ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + faces +
           "end_header\n0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n",
       "list length 200 exceeds the remaining data"},
  };
  for (const auto& c : cases) {
    EXPECT_THAT(ParsePly(c.bytes, "bad.ply"),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.message;
  }
}

TEST(PlyReaderTest, AFrameWithOtherFacesIsRefusedNamingTheFileAndFace) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 3);
  testing::TempDir dir;
  WritePlyFolder(mesh, dir.path() / "plys");
  TriangleMatrix flipped = mesh.triangles();
  std::swap(flipped(0, 0), flipped(0, 1));  // the same triangle, the other orientation
  const std::vector<std::array<uint8_t, 3>> grey(mesh.num_triangles(), {{1, 2, 3}});
  const PositionMatrix frame = mesh.frame(2);
  ASSERT_THAT(WritePlyWithFaceColors(dir.path() / "plys" / "frame_2.ply", frame, flipped, grey),
              IsOk());
  EXPECT_THAT(ReadPlyFolder(dir.path() / "plys"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("frame_2.ply: face 0 is (")));
}

}  // namespace
}  // namespace gallop
