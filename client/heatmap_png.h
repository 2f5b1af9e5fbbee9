// Matrix -> colour-mapped PNG, for the temporal dissimilarity matrix Ds and, later, the graph
// distance and alignment figures: each matrix cell becomes a square of cell pixels, optional
// marker lines run along chosen row and column edges, and optional paths (sequences of cells,
// e.g. an alignment) are drawn as polylines through the cell centres. Rendering is
// O(rows * cols * cell^2); PNG encoding uses libpng's simplified API.
#ifndef GALLOP_CLIENT_HEATMAP_PNG_H_
#define GALLOP_CLIENT_HEATMAP_PNG_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace gallop::client {

using Rgb = std::array<uint8_t, 3>;

// An 8-bit RGB picture, rows top to bottom, 3 bytes per pixel (pixels.size() == 3 * w * h).
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;

  RgbImage() = default;
  RgbImage(int w, int h) : width(w), height(h), pixels(static_cast<size_t>(w) * h * 3, 0) {}
  // Requires 0 <= x < width, 0 <= y < height.
  Rgb at(int x, int y) const {
    const size_t i = (static_cast<size_t>(y) * width + x) * 3;
    return {pixels[i], pixels[i + 1], pixels[i + 2]};
  }
  void set(int x, int y, const Rgb& c) {
    const size_t i = (static_cast<size_t>(y) * width + x) * 3;
    pixels[i] = c[0];
    pixels[i + 1] = c[1];
    pixels[i + 2] = c[2];
  }
};

enum class Colormap {
  kViridis,  // perceptually uniform dark purple -> blue -> green -> yellow
  kBlueRed,  // diverging blue -> white -> red
};

// Colour of t in [0, 1] (clamped; NaN maps to mid grey) under `map`.
Rgb MapColor(Colormap map, double t);

// A polyline through the centres of the given (row, column) cells, in order.
struct HeatmapPath {
  std::vector<std::pair<int, int>> cells;
  Rgb color = {255, 0, 0};
  // Its entry in the legend of an annotated heatmap; empty = none.
  std::string name;
};

// Text and furniture around the plot, for a picture a person can read without the command that
// made it: a title above; tick marks with the row and column numbers along the left and bottom
// edges; axis titles; a colour bar at the right labelled with the values its ends stand for;
// and, when paths have names, a legend of their colours below.
struct HeatmapAnnotations {
  bool enabled = false;
  std::string title;        // e.g. "Ds of horse-gallop"; empty = none
  std::string row_axis;     // e.g. "frame"; drawn down the left edge
  std::string column_axis;  // drawn under the column numbers
  std::string value_name;   // above the colour bar, e.g. "Ds"
  // A tick every this many rows / columns, labelled with the index; 0 (default) picks 1, 2 or
  // 5 times a power of ten that gives at most about 10 ticks.
  int tick_every = 0;
  // Pixels per font pixel of the labels, >= 1. Default 2 (14-pixel-high text).
  int text_scale = 2;
};

struct HeatmapOptions {
  // Pixels per matrix cell, >= 1. 0 (default) picks it from the size: about 2048 / max(rows,
  // cols), clamped to [2, 16] (to 1 above 4096 cells).
  int cell_pixels = 0;
  Colormap colormap = Colormap::kViridis;
  // Values mapped to the two ends of the colormap; default the finite min / max of the matrix.
  std::optional<double> min_value;
  std::optional<double> max_value;
  // A horizontal line over the first pixel row of each listed matrix row, and a vertical line
  // over the first pixel column of each listed matrix column (a segment boundary at frame b is
  // marked by listing b). Entries outside the matrix are ignored.
  std::vector<int> row_markers;
  std::vector<int> column_markers;
  Rgb marker_color = {255, 255, 255};
  std::vector<HeatmapPath> paths;
  HeatmapAnnotations annotations;
};

// The cell size RenderHeatmap uses for a rows x cols matrix under `options`.
int HeatmapCellPixels(int rows, int cols, const HeatmapOptions& options);

// Where RenderHeatmap puts things for `values` under `options`: the plot (cols * cell x rows *
// cell pixels) with its top-left corner at (plot_x, plot_y) in an image of width x height pixels;
// without annotations the plot is the whole image.
struct HeatmapLayout {
  int cell = 1;
  int plot_x = 0;
  int plot_y = 0;
  int plot_width = 0;
  int plot_height = 0;
  int width = 0;
  int height = 0;
  // The colour bar's rectangle (annotated only; its top is the maximum's colour).
  int bar_x = 0;
  int bar_width = 0;
};
HeatmapLayout LayoutHeatmap(const Eigen::Ref<const Eigen::MatrixXd>& values,
                            const HeatmapOptions& options);

// Renders `values` (rows x cols, both >= 1) to an image laid out as LayoutHeatmap says. Cells are
// drawn first, then the marker lines, then the paths, then the annotations around the plot.
RgbImage RenderHeatmap(const Eigen::Ref<const Eigen::MatrixXd>& values,
                       const HeatmapOptions& options = {});

// Writes `image` as an 8-bit RGB PNG. INVALID_ARGUMENT for an empty image, UNKNOWN naming the
// file when libpng cannot write it.
absl::Status WritePng(const std::filesystem::path& path, const RgbImage& image);

// Reads an 8-bit RGB PNG (any PNG libpng can convert to RGB). NOT_FOUND / INVALID_ARGUMENT
// naming the file.
absl::StatusOr<RgbImage> ReadPng(const std::filesystem::path& path);

// RenderHeatmap followed by WritePng. INVALID_ARGUMENT for an empty matrix.
absl::Status WriteHeatmapPng(const std::filesystem::path& path,
                             const Eigen::Ref<const Eigen::MatrixXd>& values,
                             const HeatmapOptions& options = {});

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_HEATMAP_PNG_H_
