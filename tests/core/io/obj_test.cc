#include "core/io/obj.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/io/file_util.h"
#include "tests/core/io/test_meshes.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::AllOf;
using ::testing::HasSubstr;

void WriteText(const std::filesystem::path& file, const std::string& text) {
  ASSERT_THAT(WriteStringToFile(file, text), IsOk()) << file;
}

TEST(ObjTest, ParsesEveryFaceCornerFormAndNegativeIndices) {
  const std::string text =
      "# comment\n"
      "mtllib m.mtl\n"
      "v 0 0 0\n"
      "v 1.5 0 0 1.0\n"  // w is ignored
      "vt 0 0\n"
      "vn 0 0 1\n"
      "v 0 +2 0 0.5 0.5 0.5\n"  // vertex colour is ignored, '+' accepted
      "v 1 1 -1e-1\r\n"
      "g part\n"
      "f 1 2 3\n"
      "f 2/1 4/1 3/1\n"
      "f 1//1 2//1 4//1\n"
      "f -4/1/1 -3/1/1 -1/1/1\n";
  auto mesh = ParseObj(text, "forms.obj");
  ASSERT_THAT(mesh, IsOk());
  ASSERT_EQ(mesh->num_vertices(), 4);
  EXPECT_EQ(mesh->positions[3], 1.5f);
  EXPECT_EQ(mesh->positions[7], 2.0f);
  EXPECT_EQ(mesh->positions[11], -0.1f);
  TriangleMatrix expected(4, 3);
  expected << 0, 1, 2, 1, 3, 2, 0, 1, 3, 0, 1, 3;
  EXPECT_EQ(mesh->triangles, expected);
  EXPECT_THAT(mesh->triangle_lines, ::testing::ElementsAre(10, 11, 12, 13));
}

TEST(ObjTest, FanTriangulatesPolygons) {
  auto mesh = ParseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 2 0\nv 0 1 0\nf 1 2 3 4 5\n", "pent.obj");
  ASSERT_THAT(mesh, IsOk());
  TriangleMatrix expected(3, 3);
  expected << 0, 1, 2, 0, 2, 3, 0, 3, 4;
  EXPECT_EQ(mesh->triangles, expected);
}

TEST(ObjTest, PositiveIndicesMayNameVerticesDefinedLater) {
  auto mesh = ParseObj("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", "late.obj");
  ASSERT_THAT(mesh, IsOk());
  EXPECT_EQ(mesh->triangles.rows(), 1);
}

struct BadObj {
  const char* name;
  const char* text;
  const char* message;
};

TEST(ObjTest, RejectsEachMalformedInputNamingFileAndLine) {
  const BadObj cases[] = {
      {"index out of range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
       "bad.obj:4: face refers to vertex 4 but the file has 3 vertices"},
      {"index zero", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "bad.obj:4: face uses vertex index 0"},
      {"negative before first", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n",
       "bad.obj:3: face corner -3 refers before the first vertex"},
      {"bad coordinate", "v 0 0 0\nv 1 x 0\n", "bad.obj:2: bad coordinate 'x'"},
      {"too few coordinates", "v 0 0\n", "bad.obj:1: vertex has fewer than 3 coordinates"},
      {"too few corners", "v 0 0 0\nv 1 0 0\nf 1 2\n", "bad.obj:3: face has 2 corners"},
      {"bad corner", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 a/1\n", "bad.obj:4: bad face corner 'a/1'"},
      {"repeated vertex", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n",
       "bad.obj:4: face repeats vertex 2"},
      {"coordinate overflow", "v 1e99 0 0\n", "bad.obj:1: bad coordinate '1e99'"},
  };
  for (const BadObj& c : cases) {
    auto mesh = ParseObj(c.text, "bad.obj");
    EXPECT_THAT(mesh, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message))) << c.name;
  }
}

// 2147483648 is the largest index that resolves to an int32 vertex (INT32_MAX); the messages
// print it back as written, so the + 1 must not overflow int32.
TEST(ObjTest, RejectsTheLargestIndicesNamingThemAsWritten) {
  const BadObj cases[] = {
      {"largest index out of range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2147483648\n",
       "big.obj:4: face refers to vertex 2147483648 but the file has 3 vertices"},
      {"largest index repeated", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 2147483648 1 2147483648\n",
       "big.obj:4: face repeats vertex 2147483648"},
      {"index beyond int32", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2147483649\n",
       "big.obj:4: face corner 2147483649 too large"},
  };
  for (const BadObj& c : cases) {
    auto mesh = ParseObj(c.text, "big.obj");
    EXPECT_THAT(mesh, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message))) << c.name;
  }
}

TEST(ObjTest, FolderRoundTripIsBitExact) {
  const DeformingMesh mesh = testing::WavyGrid();
  testing::TempDir dir;
  ASSERT_THAT(WriteObjFolder(mesh, dir.path() / "anim"), IsOk());
  auto read = ReadObjFolder(dir.path() / "anim");
  ASSERT_THAT(read, IsOk());
  EXPECT_EQ(read->num_frames(), mesh.num_frames());
  EXPECT_EQ(read->triangles(), mesh.triangles());
  EXPECT_EQ(read->positions(), mesh.positions());
  EXPECT_EQ(read->source(), (dir.path() / "anim").string());
}

TEST(ObjTest, FolderFramesAreOrderedByTheLastNumberInTheirNames) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 3);
  testing::TempDir dir;
  // Written out of lexicographic order: "run7_f10" < "run7_f2" as strings.
  const char* names[] = {"run7_f1.obj", "run7_f2.OBJ", "run7_f10.obj"};
  const size_t frame_floats = static_cast<size_t>(mesh.num_vertices()) * 3;
  for (int p = 0; p < 3; ++p) {
    WriteText(
        dir.path() / names[p],
        FormatObj(absl::MakeConstSpan(mesh.positions().data() + p * frame_floats, frame_floats),
                  mesh.triangles()));
  }
  WriteText(dir.path() / "notes.txt", "not a frame");
  auto read = ReadObjFolder(dir.path());
  ASSERT_THAT(read, IsOk());
  EXPECT_EQ(read->positions(), mesh.positions());
}

TEST(ObjTest, FolderRejectsAFrameWithOtherConnectivityNamingFileAndFace) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  const size_t frame_floats = static_cast<size_t>(mesh.num_vertices()) * 3;
  TriangleMatrix other = mesh.triangles();
  std::swap(other(5, 1), other(5, 2));  // same vertices, opposite orientation
  WriteText(
      dir.path() / "frame_0.obj",
      FormatObj(absl::MakeConstSpan(mesh.positions().data(), frame_floats), mesh.triangles()));
  WriteText(
      dir.path() / "frame_1.obj",
      FormatObj(absl::MakeConstSpan(mesh.positions().data() + frame_floats, frame_floats), other));
  auto read = ReadObjFolder(dir.path());
  EXPECT_THAT(read, StatusIs(absl::StatusCode::kInvalidArgument,
                             AllOf(HasSubstr("frame_1.obj:"), HasSubstr("face 5 is"),
                                   HasSubstr("as in frame_0.obj"))));
}

struct BadFolder {
  const char* name;
  std::vector<std::pair<const char*, const char*>> files;
  const char* message;
};

TEST(ObjTest, FolderRejectsEachInvalidLayout) {
  const char* tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const BadFolder cases[] = {
      {"vertex count differs",
       {{"a_0.obj", tri}, {"a_1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\n"}},
       "a_1.obj: has 4 vertices, expected 3 as in a_0.obj"},
      {"face count differs",
       {{"a_0.obj", tri}, {"a_1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 3 2 1\n"}},
       "a_1.obj: has 2 faces, expected 1"},
      {"no number", {{"a_0.obj", tri}, {"rest.obj", tri}}, "rest.obj: no frame number"},
      {"same number", {{"a_1.obj", tri}, {"b_01.obj", tri}}, "both carry frame number 1"},
      {"parse error in a later frame", {{"a_0.obj", tri}, {"a_1.obj", "v 0 0\n"}}, "a_1.obj:1:"},
      {"one frame", {{"a_0.obj", tri}}, "1 frame(s)"},
      {"no obj files", {{"a_0.txt", tri}}, "holds no .obj files"},
  };
  for (const BadFolder& c : cases) {
    testing::TempDir dir;
    for (const auto& [name, text] : c.files) WriteText(dir.path() / name, text);
    auto read = ReadObjFolder(dir.path());
    EXPECT_THAT(read, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message))) << c.name;
  }
}

TEST(ObjTest, MissingFolderIsNotFound) {
  testing::TempDir dir;
  EXPECT_THAT(ReadObjFolder(dir.path() / "absent"), StatusIs(absl::StatusCode::kNotFound));
}

TEST(ObjTest, WriteRefusesAFolderThatAlreadyHoldsFrames) {
  const DeformingMesh mesh = testing::WavyGrid(3, 3, 2);
  testing::TempDir dir;
  ASSERT_THAT(WriteObjFolder(mesh, dir.path()), IsOk());
  EXPECT_THAT(WriteObjFolder(mesh, dir.path()), StatusIs(absl::StatusCode::kFailedPrecondition));
}

}  // namespace
}  // namespace gallop
