#include "core/io/read_any.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/io/draco_frames.h"
#include "core/io/file_util.h"
#include "core/io/obj.h"
#include "core/io/pc2.h"
#include "tests/core/io/test_meshes.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::HasSubstr;

TEST(ReadAnyTest, ReadsEveryInputForm) {
  const DeformingMesh mesh = testing::WavyGrid();
  testing::TempDir dir;
  ASSERT_THAT(WriteObjFolder(mesh, dir.path() / "objs"), IsOk());
  ASSERT_THAT(WriteObjPc2(mesh, dir.path() / "pair.obj"), IsOk());
  DracoEncodeOptions lossless;
  lossless.position_quantization_bits = 0;
  ASSERT_THAT(WriteDracoFolder(mesh, dir.path() / "drcs", lossless), IsOk());

  for (const char* form : {"objs", "pair.obj", "pair.pc2", "drcs"}) {
    auto read = ReadDeformingMesh(dir.path() / form);
    ASSERT_THAT(read, IsOk()) << form;
    EXPECT_EQ(read->positions(), mesh.positions()) << form;
    EXPECT_EQ(testing::TriangleSet(read->triangles()), testing::TriangleSet(mesh.triangles()))
        << form;
  }
  std::vector<std::filesystem::path> list;
  for (int p = 0; p < mesh.num_frames(); ++p) {
    list.push_back(dir.path() / "drcs" / ("frame_000" + std::to_string(p) + ".drc"));
  }
  auto from_list = ReadDeformingMesh(absl::MakeConstSpan(list));
  ASSERT_THAT(from_list, IsOk());
  EXPECT_EQ(from_list->positions(), mesh.positions());
}

TEST(ReadAnyTest, MissingPathsAreNotFound) {
  testing::TempDir dir;
  EXPECT_THAT(ReadDeformingMesh(dir.path() / "nothing"), StatusIs(absl::StatusCode::kNotFound));
  const std::vector<std::filesystem::path> list = {dir.path() / "a.drc", dir.path() / "b.drc"};
  EXPECT_EQ(ReadDeformingMesh(absl::MakeConstSpan(list)).status().code(),
            absl::StatusCode::kNotFound);
}

TEST(ReadAnyTest, UnrecognisedFormsAreInvalidArguments) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteStringToFile(dir.path() / "notes.txt", "hello"), IsOk());
  std::filesystem::create_directories(dir.path() / "empty");
  ASSERT_THAT(WriteObjFolder(mesh, dir.path() / "mixed"), IsOk());
  ASSERT_THAT(WriteDracoFolder(mesh, dir.path() / "mixed"), IsOk());
  ASSERT_THAT(WriteDracoFolder(mesh, dir.path() / "drcs"), IsOk());

  const std::pair<std::filesystem::path, const char*> cases[] = {
      {dir.path() / "notes.txt", "not a deforming mesh"},
      {dir.path() / "empty", "folder holds no .obj, .ply or .drc frames"},
      {dir.path() / "mixed", "more than one kind of frame file"},
      {dir.path() / "drcs" / "frame_0000.drc", "1 frame(s)"},
  };
  for (const auto& [path, message] : cases) {
    auto read = ReadDeformingMesh(path);
    EXPECT_THAT(read, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(message))) << path;
  }
  const std::vector<std::filesystem::path> not_drc = {dir.path() / "drcs" / "frame_0000.drc",
                                                      dir.path() / "notes.txt"};
  EXPECT_THAT(std::string(ReadDeformingMesh(absl::MakeConstSpan(not_drc)).status().message()),
              HasSubstr("notes.txt: not a .drc file"));
  EXPECT_EQ(ReadDeformingMesh(absl::Span<const std::filesystem::path>()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(ReadAnyTest, ReadsHorseGallopFromItsObjPc2Pair) {
  GALLOP_REQUIRE_SHARED_DATA(data);
  auto mesh = ReadDeformingMesh(data / "horse-gallop.obj");
  ASSERT_THAT(mesh, IsOk());
  EXPECT_EQ(mesh->num_frames(), 48);
  EXPECT_EQ(mesh->num_vertices(), 8431);
  EXPECT_EQ(mesh->num_triangles(), 16843);
}

}  // namespace
}  // namespace gallop
