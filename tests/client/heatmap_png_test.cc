#include "client/heatmap_png.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace gallop::client {
namespace {

using ::testing::HasSubstr;

Eigen::MatrixXd Ramp(int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m(r, c) = r * cols + c;
  }
  return m;
}

TEST(HeatmapPngTest, WrittenFileReadsBackWithTheExpectedSizeAndPixels) {
  testing::TempDir dir;
  const Eigen::MatrixXd values = Ramp(6, 9);
  HeatmapOptions options;
  options.cell_pixels = 5;
  const auto path = dir.path() / "ramp.png";
  ASSERT_TRUE(WriteHeatmapPng(path, values, options).ok());

  const absl::StatusOr<RgbImage> image = ReadPng(path);
  ASSERT_TRUE(image.ok()) << image.status();
  EXPECT_EQ(image->width, 9 * 5);
  EXPECT_EQ(image->height, 6 * 5);
  // The minimum and maximum cells take the two ends of the colormap.
  EXPECT_EQ(image->at(2, 2), MapColor(Colormap::kViridis, 0.0));
  EXPECT_EQ(image->at(9 * 5 - 1, 6 * 5 - 1), MapColor(Colormap::kViridis, 1.0));
  // Every pixel of one cell has that cell's colour.
  const Rgb middle = MapColor(Colormap::kViridis, (3.0 * 9 + 4) / (6 * 9 - 1));
  for (int y = 15; y < 20; ++y) {
    for (int x = 20; x < 25; ++x) EXPECT_EQ(image->at(x, y), middle) << x << "," << y;
  }
}

TEST(HeatmapPngTest, MarkersDrawLinesAlongTheChosenRowAndColumnEdges) {
  const Eigen::MatrixXd values = Eigen::MatrixXd::Zero(10, 10);
  HeatmapOptions options;
  options.cell_pixels = 4;
  options.row_markers = {3, 42};  // 42 is outside and must be ignored
  options.column_markers = {7};
  options.marker_color = {255, 0, 255};
  const RgbImage image = RenderHeatmap(values, options);
  ASSERT_EQ(image.width, 40);
  ASSERT_EQ(image.height, 40);
  const Rgb background = MapColor(Colormap::kViridis, 0.0);
  ASSERT_NE(background, options.marker_color);
  for (int x = 0; x < 40; ++x) EXPECT_EQ(image.at(x, 12), options.marker_color) << x;
  for (int y = 0; y < 40; ++y) EXPECT_EQ(image.at(28, y), options.marker_color) << y;
  EXPECT_EQ(image.at(0, 11), background);
  EXPECT_EQ(image.at(0, 13), background);
  EXPECT_EQ(image.at(27, 0), background);
  EXPECT_EQ(image.at(29, 0), background);
  int marked = 0;
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) marked += image.at(x, y) == options.marker_color;
  }
  EXPECT_EQ(marked, 40 + 40 - 1);
}

TEST(HeatmapPngTest, PathRunsThroughTheCellCentres) {
  const Eigen::MatrixXd values = Eigen::MatrixXd::Zero(5, 5);
  HeatmapOptions options;
  options.cell_pixels = 6;
  options.paths.push_back({{{0, 0}, {4, 4}}, {250, 10, 10}});
  const RgbImage image = RenderHeatmap(values, options);
  // The diagonal from the centre of cell (0,0) at pixel (3,3) to that of (4,4) at (27,27).
  for (int i = 3; i <= 27; ++i) EXPECT_EQ(image.at(i, i), (Rgb{250, 10, 10})) << i;
  EXPECT_EQ(image.at(2, 2), MapColor(Colormap::kViridis, 0.0));
  EXPECT_EQ(image.at(28, 28), MapColor(Colormap::kViridis, 0.0));
  EXPECT_EQ(image.at(3, 27), MapColor(Colormap::kViridis, 0.0));
}

TEST(HeatmapPngTest, AutomaticCellSizeGivesSeveralPixelsPerFrame) {
  EXPECT_EQ(HeatmapCellPixels(48, 48, {}), 16);
  EXPECT_EQ(HeatmapCellPixels(400, 400, {}), 5);
  EXPECT_GE(HeatmapCellPixels(1097, 1097, {}), 2);
  HeatmapOptions fixed;
  fixed.cell_pixels = 3;
  EXPECT_EQ(HeatmapCellPixels(1000, 10, fixed), 3);
}

TEST(HeatmapPngTest, ViridisRunsFromDarkToBright) {
  auto luminance = [](const Rgb& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
  for (int i = 0; i < 20; ++i) {
    EXPECT_LT(luminance(MapColor(Colormap::kViridis, i / 20.0)),
              luminance(MapColor(Colormap::kViridis, (i + 1) / 20.0)))
        << i;
  }
}

TEST(HeatmapPngTest, EmptyMatrixIsRejectedWithTheFileName) {
  testing::TempDir dir;
  const absl::Status status = WriteHeatmapPng(dir.path() / "empty.png", Eigen::MatrixXd(0, 0));
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("empty.png"));
}

TEST(HeatmapPngTest, ReadingAMissingOrCorruptFileNamesIt) {
  testing::TempDir dir;
  EXPECT_EQ(ReadPng(dir.path() / "missing.png").status().code(), absl::StatusCode::kNotFound);
  const auto bad = dir.path() / "bad.png";
  std::FILE* f = std::fopen(bad.c_str(), "wb");
  std::fputs("not a png at all", f);
  std::fclose(f);
  const auto status = ReadPng(bad).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("bad.png"));
}

}  // namespace
}  // namespace gallop::client
