#include "core/io/pc2.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <string>

#include "core/io/file_util.h"
#include "core/io/obj.h"
#include "tests/core/io/test_meshes.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::AllOf;
using ::testing::HasSubstr;

TEST(Pc2Test, RoundTripIsBitExactFromEitherFileName) {
  const DeformingMesh mesh = testing::WavyGrid();
  testing::TempDir dir;
  ASSERT_THAT(WriteObjPc2(mesh, dir.path() / "wave.pc2"), IsOk());
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "wave.obj"));
  for (const char* name : {"wave.obj", "wave.pc2"}) {
    auto read = ReadObjPc2(dir.path() / name);
    ASSERT_THAT(read, IsOk());
    EXPECT_EQ(read->num_frames(), mesh.num_frames());
    EXPECT_EQ(read->triangles(), mesh.triangles());
    EXPECT_EQ(read->positions(), mesh.positions()) << name;
    EXPECT_EQ(read->source(), (dir.path() / "wave.pc2").string());
  }
}

TEST(Pc2Test, WritesTheDocumentedHeader) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteObjPc2(mesh, dir.path() / "h.obj"), IsOk());
  auto data = ReadFileToString(dir.path() / "h.pc2");
  ASSERT_THAT(data, IsOk());
  ASSERT_EQ(data->size(), 32u + 2 * 9 * 12);
  EXPECT_EQ(std::memcmp(data->data(), "POINTCACHE2\0", 12), 0);
  int32_t ints[2];
  std::memcpy(ints, data->data() + 12, 8);
  EXPECT_EQ(ints[0], 1);
  EXPECT_EQ(ints[1], 9);
  int32_t samples;
  std::memcpy(&samples, data->data() + 28, 4);
  EXPECT_EQ(samples, 2);
  float first;
  std::memcpy(&first, data->data() + 32, 4);
  EXPECT_EQ(first, mesh.positions()[0]);
}

struct BadPc2 {
  const char* name;
  std::function<void(std::string*)> corrupt;
  const char* message;
};

TEST(Pc2Test, RejectsEachBadHeaderFieldNamingIt) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);  // 9 points, 2 samples
  auto set_int = [](size_t offset, int32_t value) {
    return [=](std::string* d) { std::memcpy(d->data() + offset, &value, 4); };
  };
  const BadPc2 cases[] = {
      {"bad magic", [](std::string* d) { (*d)[0] = 'X'; }, "field magic"},
      {"bad version", set_int(12, 2), "field version is 2, expected 1"},
      {"wrong point count", set_int(16, 8), "field points is 8, but"},
      {"zero samples", set_int(28, 0), "field samples is 0"},
      {"more samples than data", set_int(28, 3), "(truncated)"},
      {"truncated payload", [](std::string* d) { d->resize(d->size() - 4); }, "(truncated)"},
      {"trailing bytes", [](std::string* d) { d->append("xy"); }, "(trailing data)"},
      {"shorter than the header", [](std::string* d) { d->resize(20); }, "32-byte header"},
  };
  for (const BadPc2& c : cases) {
    testing::TempDir dir;
    ASSERT_THAT(WriteObjPc2(mesh, dir.path() / "m.obj"), IsOk());
    auto data = ReadFileToString(dir.path() / "m.pc2");
    ASSERT_THAT(data, IsOk());
    c.corrupt(&*data);
    ASSERT_THAT(WriteStringToFile(dir.path() / "m.pc2", *data), IsOk());
    auto read = ReadObjPc2(dir.path() / "m.obj");
    EXPECT_THAT(read, StatusIs(absl::StatusCode::kInvalidArgument,
                               AllOf(HasSubstr("m.pc2"), HasSubstr(c.message))))
        << c.name;
  }
}

TEST(Pc2Test, OneSampleIsRejectedAsTooFewFrames) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteObjPc2(mesh, dir.path() / "m.obj"), IsOk());
  auto data = ReadFileToString(dir.path() / "m.pc2");
  ASSERT_THAT(data, IsOk());
  const int32_t one = 1;
  std::memcpy(data->data() + 28, &one, 4);
  data->resize(32 + 9 * 12);
  ASSERT_THAT(WriteStringToFile(dir.path() / "m.pc2", *data), IsOk());
  auto read = ReadObjPc2(dir.path() / "m.pc2");
  EXPECT_THAT(read, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("1 frame(s)")));
}

TEST(Pc2Test, MissingPartnerIsNotFoundAndOtherExtensionsAreInvalid) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteObjPc2(mesh, dir.path() / "m.obj"), IsOk());
  std::filesystem::remove(dir.path() / "m.pc2");
  auto read = ReadObjPc2(dir.path() / "m.obj");
  EXPECT_THAT(read, StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(std::string(read.status().message()), HasSubstr("m.pc2"));
  EXPECT_THAT(ReadObjPc2(dir.path() / "m.txt"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(WriteObjPc2(mesh, dir.path() / "m.txt"),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(Pc2Test, ParsesFromMemoryAsFromFilesNamingBothInputs) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteObjPc2(mesh, dir.path() / "m.obj"), IsOk());
  auto obj = ReadObjFile(dir.path() / "m.obj");
  auto data = ReadFileToString(dir.path() / "m.pc2");
  ASSERT_THAT(obj, IsOk());
  ASSERT_THAT(data, IsOk());
  auto parsed = ParsePc2(*data, "memory.pc2", *obj, "memory.obj");
  ASSERT_THAT(parsed, IsOk());
  EXPECT_EQ(parsed->positions(), mesh.positions());
  EXPECT_EQ(parsed->triangles(), mesh.triangles());
  EXPECT_EQ(parsed->source(), "memory.pc2");

  MeshFrame fewer = *obj;
  fewer.positions.resize(fewer.positions.size() - 3);
  auto mismatch = ParsePc2(*data, "memory.pc2", fewer, "memory.obj");
  EXPECT_THAT(mismatch, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(std::string(mismatch.status().message()),
              HasSubstr("memory.pc2: field points is 9, but memory.obj has 8 vertices"));
}

// points = 0 over an OBJ without vertices leaves no payload to copy; the reader must reject the
// empty animation without handing memcpy the null data() of an empty vector (UBSan nonnull).
TEST(Pc2Test, ObjWithoutVerticesIsRejected) {
  // magic, version 1, points 0, start_frame 0, sample_rate 1, samples 2; no payload.
  std::string data("POINTCACHE2\0\x01\0\0\0\0\0\0\0\0\0\0\0\0\0\x80\x3f\x02\0\0\0", 32);
  auto read = ParsePc2(data, "empty.pc2", MeshFrame{}, "empty.obj");
  ASSERT_THAT(read, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(std::string(read.status().message()), HasSubstr("empty.pc2: has no triangles"));
}

TEST(Pc2Test, ReadsHorseGallop) {
  GALLOP_REQUIRE_SHARED_DATA(data);
  auto mesh = ReadObjPc2(data / "horse-gallop.obj");
  ASSERT_THAT(mesh, IsOk());
  EXPECT_EQ(mesh->num_frames(), 48);
  EXPECT_EQ(mesh->num_vertices(), 8431);
  EXPECT_EQ(mesh->num_triangles(), 16843);
  // The OBJ prints frame 0 with 7 significant digits; the PC2 holds it as float32.
  auto obj = ReadObjFile(data / "horse-gallop.obj");
  ASSERT_THAT(obj, IsOk());
  for (size_t i = 0; i < obj->positions.size(); ++i) {
    ASSERT_NEAR(obj->positions[i], mesh->positions()[i], 1e-6 * (1 + std::abs(obj->positions[i])))
        << i;
  }
}

}  // namespace
}  // namespace gallop
