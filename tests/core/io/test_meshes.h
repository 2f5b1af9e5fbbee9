// Small deterministic deforming meshes for the core/io tests.
#ifndef GALLOP_TESTS_CORE_IO_TEST_MESHES_H_
#define GALLOP_TESTS_CORE_IO_TEST_MESHES_H_

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "core/types.h"
#include "tests/test_support.h"

namespace gallop::testing {

// A cols x rows vertex grid (2 triangles per cell) bending in a travelling wave over `frames`
// frames. Coordinates are not round decimals, so text round trips are exercised.
inline DeformingMesh WavyGrid(int cols = 6, int rows = 5, int frames = 4) {
  TriangleMatrix triangles((cols - 1) * (rows - 1) * 2, 3);
  int t = 0;
  for (int r = 0; r + 1 < rows; ++r) {
    for (int c = 0; c + 1 < cols; ++c) {
      const int v = r * cols + c;
      triangles.row(t++) << v, v + 1, v + cols + 1;
      triangles.row(t++) << v, v + cols + 1, v + cols;
    }
  }
  std::vector<float> positions;
  for (int p = 0; p < frames; ++p) {
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const double x = c * 0.1370310 + 0.31;
        const double y = r * 0.1190017 - 0.7;
        positions.push_back(static_cast<float>(x));
        positions.push_back(static_cast<float>(y + 0.01 * p));
        positions.push_back(static_cast<float>(0.2 * std::sin(2.1 * x + 0.9 * p) * (1 + y)));
      }
    }
  }
  auto mesh =
      DeformingMesh::Create(std::move(triangles), cols * rows, std::move(positions), "grid");
  EXPECT_THAT(mesh, IsOk());
  return *std::move(mesh);
}

// `mesh` with its triangles replaced (same vertex count and positions).
inline DeformingMesh WithTriangles(const DeformingMesh& mesh, TriangleMatrix triangles) {
  auto out = DeformingMesh::Create(std::move(triangles), mesh.num_vertices(), mesh.positions(),
                                   mesh.source());
  EXPECT_THAT(out, IsOk());
  return *std::move(out);
}

// The triangle as a corner cycle starting at its smallest vertex: equal for the same oriented
// triangle whatever corner a codec starts it from.
inline std::array<int32_t, 3> CanonicalTriangle(int32_t a, int32_t b, int32_t c) {
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}

// The oriented triangles of `triangles`, canonicalised and sorted: equal for two lists that
// hold the same oriented triangles in any order.
inline std::vector<std::array<int32_t, 3>> TriangleSet(const TriangleMatrix& triangles) {
  std::vector<std::array<int32_t, 3>> set;
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    set.push_back(CanonicalTriangle(triangles(t, 0), triangles(t, 1), triangles(t, 2)));
  }
  std::sort(set.begin(), set.end());
  return set;
}

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_CORE_IO_TEST_MESHES_H_
