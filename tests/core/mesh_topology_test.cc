#include "core/mesh_topology.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

namespace gallop {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

TriangleMatrix Triangles(const std::vector<std::vector<int>>& rows) {
  TriangleMatrix t(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t i = 0; i < rows.size(); ++i) t.row(i) << rows[i][0], rows[i][1], rows[i][2];
  return t;
}

TEST(MeshTopologyTest, TrianglesSharingAnEdgeAreAdjacentAndSharingAVertexAreNot) {
  // 0 and 1 share edge (1,2); 2 touches 1 only at vertex 3; 3 is isolated.
  const TriangleAdjacency adj =
      BuildTriangleAdjacency(Triangles({{0, 1, 2}, {2, 1, 3}, {3, 4, 5}, {6, 7, 8}}));
  EXPECT_EQ(adj.num_triangles(), 4);
  ASSERT_EQ(adj.offsets.size(), 5u);
  EXPECT_THAT(adj.of(0), ElementsAre(1));
  EXPECT_THAT(adj.of(1), ElementsAre(0));
  EXPECT_THAT(adj.of(2), IsEmpty());
  EXPECT_THAT(adj.of(3), IsEmpty());
}

TEST(MeshTopologyTest, TetrahedronFacesAreEachAdjacentToTheOtherThreeInAscendingOrder) {
  const TriangleAdjacency adj =
      BuildTriangleAdjacency(Triangles({{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}}));
  EXPECT_THAT(adj.of(0), ElementsAre(1, 2, 3));
  EXPECT_THAT(adj.of(1), ElementsAre(0, 2, 3));
  EXPECT_THAT(adj.of(2), ElementsAre(0, 1, 3));
  EXPECT_THAT(adj.of(3), ElementsAre(0, 1, 2));
  EXPECT_EQ(adj.neighbors.size(), 12u);
}

TEST(MeshTopologyTest, NonManifoldEdgeJoinsEveryPairOfItsTriangles) {
  // Three fins on edge (0,1), plus a fourth triangle on a different edge of fin 0.
  const TriangleAdjacency adj =
      BuildTriangleAdjacency(Triangles({{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {2, 1, 5}}));
  EXPECT_THAT(adj.of(0), ElementsAre(1, 2, 3));
  EXPECT_THAT(adj.of(1), ElementsAre(0, 2));
  EXPECT_THAT(adj.of(2), ElementsAre(0, 1));
  EXPECT_THAT(adj.of(3), ElementsAre(0));
}

TEST(MeshTopologyTest, DuplicateTrianglesAreAdjacentOnce) {
  const TriangleAdjacency adj = BuildTriangleAdjacency(Triangles({{0, 1, 2}, {2, 1, 0}}));
  EXPECT_THAT(adj.of(0), ElementsAre(1));
  EXPECT_THAT(adj.of(1), ElementsAre(0));
}

TEST(MeshTopologyTest, ClosedGridOfQuadsGivesThreeNeighboursPerTriangle) {
  // A torus of 4 x 3 quads: every edge is shared by exactly two triangles.
  const int w = 4, h = 3;
  std::vector<std::vector<int>> rows;
  auto v = [&](int x, int y) { return (y % h) * w + (x % w); };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      rows.push_back({v(x, y), v(x + 1, y), v(x + 1, y + 1)});
      rows.push_back({v(x, y), v(x + 1, y + 1), v(x, y + 1)});
    }
  }
  const TriangleAdjacency adj = BuildTriangleAdjacency(Triangles(rows));
  for (int t = 0; t < adj.num_triangles(); ++t) {
    ASSERT_EQ(adj.of(t).size(), 3u) << "triangle " << t;
    for (int32_t u : adj.of(t)) {
      EXPECT_THAT(adj.of(u), ::testing::Contains(t));  // symmetric
      EXPECT_NE(u, t);
    }
  }
}

}  // namespace
}  // namespace gallop
