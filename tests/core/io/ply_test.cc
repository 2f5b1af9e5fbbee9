#include "core/io/ply.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::HasSubstr;

TEST(PlyTest, WritesBinaryLittleEndianWithOneColourPerFace) {
  PositionMatrix vertices(4, 3);
  vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.25f, -1.5f, 3;
  TriangleMatrix triangles(2, 3);
  triangles << 0, 1, 2, 1, 3, 2;
  const std::vector<std::array<uint8_t, 3>> colours = {{{255, 0, 10}}, {{1, 2, 3}}};
  testing::TempDir dir;
  const auto file = dir.path() / "seg.ply";
  ASSERT_THAT(WritePlyWithFaceColors(file, vertices, triangles, colours), IsOk());

  auto data = ReadFileToString(file);
  ASSERT_THAT(data, IsOk());
  const std::string end = "end_header\n";
  const size_t body = data->find(end);
  ASSERT_NE(body, std::string::npos);
  const std::string header = data->substr(0, body + end.size());
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_THAT(header, HasSubstr("element vertex 4\nproperty float x\nproperty float y\n"
                                "property float z\nelement face 2\n"
                                "property list uchar int vertex_indices\nproperty uchar red\n"
                                "property uchar green\nproperty uchar blue\nend_header\n"));
  const char* p = data->data() + header.size();
  ASSERT_EQ(data->size(), header.size() + 4 * 12 + 2 * 16);
  float v3[3];
  std::memcpy(v3, p + 3 * 12, 12);
  EXPECT_EQ(v3[0], 0.25f);
  EXPECT_EQ(v3[1], -1.5f);
  EXPECT_EQ(v3[2], 3.0f);
  const char* face1 = p + 4 * 12 + 16;
  EXPECT_EQ(static_cast<uint8_t>(face1[0]), 3);
  int32_t corners[3];
  std::memcpy(corners, face1 + 1, 12);
  EXPECT_EQ(corners[0], 1);
  EXPECT_EQ(corners[1], 3);
  EXPECT_EQ(corners[2], 2);
  EXPECT_EQ(static_cast<uint8_t>(face1[13]), 1);
  EXPECT_EQ(static_cast<uint8_t>(face1[15]), 3);
  EXPECT_EQ(static_cast<uint8_t>(p[4 * 12 + 13]), 255);
}

TEST(PlyTest, RejectsMismatchedColoursAndOutOfRangeIndices) {
  PositionMatrix vertices(3, 3);
  vertices.setZero();
  TriangleMatrix triangles(1, 3);
  triangles << 0, 1, 2;
  testing::TempDir dir;
  const auto file = dir.path() / "bad.ply";
  auto few = WritePlyWithFaceColors(file, vertices, triangles, {});
  EXPECT_THAT(few, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(std::string(few.message()), HasSubstr("0 face colours for 1 triangles"));
  triangles << 0, 1, 3;
  const std::vector<std::array<uint8_t, 3>> colours = {{{0, 0, 0}}};
  auto range = WritePlyWithFaceColors(file, vertices, triangles, colours);
  EXPECT_THAT(range, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(std::string(range.message()), HasSubstr("triangle 0 refers to vertex 3"));
  EXPECT_FALSE(std::filesystem::exists(file));
}

}  // namespace
}  // namespace gallop
