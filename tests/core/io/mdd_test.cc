#include "core/io/mdd.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "core/coding.h"
#include "core/io/file_util.h"
#include "core/io/read_any.h"
#include "tests/core/io/test_meshes.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::HasSubstr;

TEST(MddTest, RoundTripIsBitExactFromEitherFileName) {
  const DeformingMesh mesh = testing::WavyGrid();
  testing::TempDir dir;
  ASSERT_THAT(WriteObjMdd(mesh, dir.path() / "wave.mdd"), IsOk());
  for (const char* name : {"wave.obj", "wave.mdd"}) {
    auto read = ReadObjMdd(dir.path() / name);
    ASSERT_THAT(read, IsOk());
    EXPECT_EQ(read->triangles(), mesh.triangles());
    EXPECT_EQ(read->positions(), mesh.positions()) << name;
    EXPECT_EQ(read->source(), (dir.path() / "wave.mdd").string());
  }
}

TEST(MddTest, WritesBigEndianCountsTimesAndPositions) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteObjMdd(mesh, dir.path() / "h.obj", 25), IsOk());
  auto data = ReadFileToString(dir.path() / "h.mdd");
  ASSERT_THAT(data, IsOk());
  ASSERT_EQ(data->size(), 8u + 2 * 4 + 2 * 9 * 12);
  EXPECT_EQ(DecodeBigEndian(data->data(), 4), 2u);      // frames
  EXPECT_EQ(DecodeBigEndian(data->data() + 4, 4), 9u);  // points
  const auto float_at = [&](size_t at) {
    return std::bit_cast<float>(static_cast<uint32_t>(DecodeBigEndian(data->data() + at, 4)));
  };
  EXPECT_EQ(float_at(8), 0.0f);
  EXPECT_EQ(float_at(12), static_cast<float>(1.0 / 25));
  EXPECT_EQ(float_at(16), mesh.positions()[0]);
}

TEST(MddTest, EachBadFileIsRefusedNamingTheField) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteObjMdd(mesh, dir.path() / "g.mdd"), IsOk());
  const std::string good = *ReadFileToString(dir.path() / "g.mdd");
  const auto put32 = [](std::string* s, size_t at, uint32_t v) {
    std::string bytes;
    PutBigEndian(&bytes, v, 4);
    s->replace(at, 4, bytes);
  };
  const struct {
    const char* name;
    std::function<void(std::string*)> corrupt;
    const char* message;
  } cases[] = {
      {"short", [](std::string* s) { s->resize(5); }, "shorter than the 8-byte header"},
      {"no frames", [&](std::string* s) { put32(s, 0, 0); }, "field frames is 0"},
      {"negative frames", [&](std::string* s) { put32(s, 0, 0xFFFFFFFF); }, "field frames is -1"},
      {"points", [&](std::string* s) { put32(s, 4, 8); }, "field points is 8, but"},
      {"huge frames", [&](std::string* s) { put32(s, 0, 0x7FFFFFFF); }, "(truncated)"},
      {"truncated", [](std::string* s) { s->pop_back(); }, "(truncated)"},
      {"trailing", [](std::string* s) { s->push_back('\0'); }, "(trailing data)"},
      {"time", [&](std::string* s) { put32(s, 12, 0x7FC00000); }, "time of frame 1 is not finite"},
      {"position", [&](std::string* s) { put32(s, 16 + 12 * 10 + 4, 0x7F800000); }, "frame 1"},
  };
  for (const auto& c : cases) {
    std::string bytes = good;
    c.corrupt(&bytes);
    ASSERT_THAT(WriteStringToFile(dir.path() / "bad.mdd", bytes), IsOk());
    ASSERT_THAT(WriteStringToFile(dir.path() / "bad.obj", *ReadFileToString(dir.path() / "g.obj")),
                IsOk());
    EXPECT_THAT(ReadObjMdd(dir.path() / "bad.mdd"),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.name;
  }
  EXPECT_THAT(ReadObjMdd(dir.path() / "none.mdd"), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(ReadObjMdd(dir.path() / "g.txt"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(WriteObjMdd(mesh, dir.path() / "r.mdd", 0),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("frame rate 0")));
}

TEST(MddTest, ReadDeformingMeshTakesTheMddOrItsObj) {
  const DeformingMesh mesh = testing::WavyGrid();
  testing::TempDir dir;
  ASSERT_THAT(WriteObjMdd(mesh, dir.path() / "walk.mdd"), IsOk());
  for (const char* name : {"walk.mdd", "walk.obj"}) {
    auto read = ReadDeformingMesh(dir.path() / name);
    ASSERT_THAT(read, IsOk()) << name;
    EXPECT_EQ(read->positions(), mesh.positions()) << name;
    EXPECT_EQ(read->source(), (dir.path() / "walk.mdd").string()) << name;
  }
}

}  // namespace
}  // namespace gallop
