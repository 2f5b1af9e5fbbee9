#include "client/heatmap_png.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "tests/test_support.h"

namespace gallop::client {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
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
  ASSERT_THAT(WriteHeatmapPng(path, values, options), IsOk());

  const absl::StatusOr<RgbImage> image = ReadPng(path);
  ASSERT_THAT(image, IsOk());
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
  options.paths.push_back({{{0, 0}, {4, 4}}, {250, 10, 10}, ""});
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
  EXPECT_THAT(status, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(status.message(), HasSubstr("empty.png"));
}

TEST(HeatmapPngTest, ReadingAMissingOrCorruptFileNamesIt) {
  testing::TempDir dir;
  EXPECT_THAT(ReadPng(dir.path() / "missing.png"), StatusIs(absl::StatusCode::kNotFound));
  const auto bad = dir.path() / "bad.png";
  std::FILE* f = std::fopen(bad.c_str(), "wb");
  std::fputs("not a png at all", f);
  std::fclose(f);
  const auto status = ReadPng(bad).status();
  EXPECT_THAT(status, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(status.message(), HasSubstr("bad.png"));
}

// Pixels of `image` in [x0, x1) x [y0, y1) that are not white.
int InkIn(const RgbImage& image, int x0, int y0, int x1, int y1) {
  int ink = 0;
  for (int y = std::max(0, y0); y < std::min(y1, image.height); ++y) {
    for (int x = std::max(0, x0); x < std::min(x1, image.width); ++x) {
      ink += image.at(x, y) != Rgb{255, 255, 255};
    }
  }
  return ink;
}

TEST(HeatmapPngTest, AnnotationsFrameThePlotWithTicksAColourBarAndALegend) {
  const Eigen::MatrixXd values = Ramp(30, 20);
  HeatmapOptions options;
  options.cell_pixels = 6;
  options.paths = {{{{0, 0}, {29, 19}}, {255, 0, 255}, "DTW"}};
  const RgbImage plain = RenderHeatmap(values, options);
  options.annotations.enabled = true;
  options.annotations.title = "Ds of tube";
  options.annotations.row_axis = "frame";
  options.annotations.column_axis = "frame";
  options.annotations.value_name = "Ds";
  const RgbImage image = RenderHeatmap(values, options);
  const HeatmapLayout layout = LayoutHeatmap(values, options);
  ASSERT_EQ(image.width, layout.width);
  ASSERT_EQ(image.height, layout.height);
  ASSERT_EQ(layout.plot_width, plain.width);
  ASSERT_EQ(layout.plot_height, plain.height);
  EXPECT_GT(layout.plot_x, 0);
  EXPECT_GT(layout.plot_y, 0);
  // The plot is the unannotated picture, moved.
  for (int y = 0; y < plain.height; ++y) {
    for (int x = 0; x < plain.width; ++x) {
      ASSERT_EQ(image.at(layout.plot_x + x, layout.plot_y + y), plain.at(x, y)) << x << "," << y;
    }
  }
  // Title above, row numbers to the left, column numbers and the legend below.
  EXPECT_GT(InkIn(image, 0, 0, image.width, layout.plot_y), 0);
  EXPECT_GT(InkIn(image, 0, layout.plot_y, layout.plot_x, layout.plot_y + layout.plot_height), 0);
  const int below = layout.plot_y + layout.plot_height;
  EXPECT_GT(InkIn(image, layout.plot_x, below, image.width, image.height), 0);
  bool legend_stroke = false;
  for (int y = below; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) legend_stroke |= image.at(x, y) == Rgb{255, 0, 255};
  }
  EXPECT_TRUE(legend_stroke);
  // The colour bar runs from the maximum's colour at the top to the minimum's at the bottom.
  const int bar_middle = layout.bar_x + layout.bar_width / 2;
  EXPECT_EQ(image.at(bar_middle, layout.plot_y), MapColor(Colormap::kViridis, 1.0));
  EXPECT_EQ(image.at(bar_middle, below - 1), MapColor(Colormap::kViridis, 0.0));
}

TEST(HeatmapPngTest, TicksAreSpacedSoTheirNumbersDoNotCollide) {
  HeatmapOptions options;
  options.cell_pixels = 2;
  options.annotations.enabled = true;
  const Eigen::MatrixXd values = Ramp(1000, 1000);
  const RgbImage image = RenderHeatmap(values, options);
  const HeatmapLayout layout = LayoutHeatmap(values, options);
  // The row of tick marks just under the plot: one run of ink per tick. 1000 columns, at most
  // about 10 ticks, 200 pixels apart, wider than any number: every 100th column.
  const int y = layout.plot_y + layout.plot_height + 1;
  int ticks = 0;
  bool inked = false;
  for (int x = layout.plot_x; x < layout.plot_x + layout.plot_width; ++x) {
    const bool ink = image.at(x, y) != Rgb{255, 255, 255};
    ticks += ink && !inked;
    inked = ink;
  }
  EXPECT_EQ(ticks, 10);
}

}  // namespace
}  // namespace gallop::client
