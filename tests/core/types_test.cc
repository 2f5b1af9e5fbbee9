#include "core/types.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::AllOf;
using ::testing::HasSubstr;

TriangleMatrix OneTriangle(int a, int b, int c) {
  TriangleMatrix t(1, 3);
  t << a, b, c;
  return t;
}

std::vector<float> Frames(int frames, int vertices) {
  std::vector<float> p(static_cast<size_t>(frames) * vertices * 3);
  for (size_t i = 0; i < p.size(); ++i) p[i] = static_cast<float>(i % 7);
  return p;
}

TEST(DeformingMeshTest, ValidMeshKeepsItsFrames) {
  auto mesh = DeformingMesh::Create(OneTriangle(0, 1, 2), 3, Frames(2, 3), "tri");
  ASSERT_THAT(mesh, IsOk());
  EXPECT_EQ(mesh->num_frames(), 2);
  EXPECT_EQ(mesh->num_vertices(), 3);
  EXPECT_EQ(mesh->num_triangles(), 1);
  EXPECT_FLOAT_EQ(mesh->frame(1)(0, 0), static_cast<float>(9 % 7));
}

struct InvalidCase {
  const char* name;
  TriangleMatrix triangles;
  int vertices;
  std::vector<float> positions;
  const char* message;
};

TEST(DeformingMeshTest, RejectsEachInvalidInputNamingTheFault) {
  std::vector<float> nan_frames = Frames(2, 3);
  nan_frames[(1 * 3 + 2) * 3 + 1] = std::numeric_limits<float>::quiet_NaN();
  const InvalidCase cases[] = {
      {"one frame", OneTriangle(0, 1, 2), 3, Frames(1, 3), "1 frame(s)"},
      {"no triangles", TriangleMatrix(0, 3), 3, Frames(2, 3), "no triangles"},
      {"index out of range", OneTriangle(0, 1, 3), 3, Frames(2, 3),
       "triangle 0 refers to vertex 3"},
      {"negative index", OneTriangle(-1, 1, 2), 3, Frames(2, 3), "refers to vertex -1"},
      {"repeated vertex", OneTriangle(0, 1, 1), 3, Frames(2, 3), "triangle 0 repeats a vertex"},
      {"ragged frames", OneTriangle(0, 1, 2), 3, std::vector<float>(20, 0.f), "whole number"},
      {"nan coordinate", OneTriangle(0, 1, 2), 3, nan_frames, "frame 1 vertex 2"},
  };
  for (const auto& c : cases) {
    auto mesh = DeformingMesh::Create(c.triangles, c.vertices, c.positions, "bad.obj");
    EXPECT_THAT(mesh, StatusIs(absl::StatusCode::kInvalidArgument,
                               AllOf(HasSubstr(c.message), HasSubstr("bad.obj"))))
        << c.name;
  }
}

}  // namespace
}  // namespace gallop
