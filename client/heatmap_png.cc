#include "client/heatmap_png.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <system_error>

#include "absl/strings/str_cat.h"

namespace gallop::client {
namespace {

// Nine evenly spaced samples of matplotlib's viridis; linear interpolation between them stays
// within a few levels of the full 256-entry table.
constexpr std::array<Rgb, 9> kViridis = {{{68, 1, 84},
                                          {72, 40, 120},
                                          {62, 73, 137},
                                          {49, 104, 142},
                                          {38, 130, 142},
                                          {31, 158, 137},
                                          {53, 183, 121},
                                          {110, 206, 88},
                                          {253, 231, 37}}};
// Moreland's cool-warm endpoints through a light grey centre.
constexpr std::array<Rgb, 5> kBlueRed = {
    {{59, 76, 192}, {141, 176, 254}, {221, 221, 221}, {244, 154, 123}, {180, 4, 38}}};

template <size_t K>
Rgb Interpolate(const std::array<Rgb, K>& table, double t) {
  const double x = t * (K - 1);
  const int i = std::min(static_cast<int>(x), static_cast<int>(K) - 2);
  const double f = x - i;
  Rgb out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<uint8_t>(
        std::lround(table[i][c] + f * (static_cast<double>(table[i + 1][c]) - table[i][c])));
  }
  return out;
}

void FillRect(RgbImage& image, int x0, int y0, int w, int h, const Rgb& c) {
  for (int y = y0; y < y0 + h; ++y) {
    for (int x = x0; x < x0 + w; ++x) image.set(x, y, c);
  }
}

// Bresenham's line, clipped per pixel (paths are short; clipping is not the bottleneck).
void DrawLine(RgbImage& image, int x0, int y0, int x1, int y1, const Rgb& c) {
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  while (true) {
    if (x0 >= 0 && x0 < image.width && y0 >= 0 && y0 < image.height) image.set(x0, y0, c);
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

}  // namespace

Rgb MapColor(Colormap map, double t) {
  if (std::isnan(t)) return {128, 128, 128};
  t = std::clamp(t, 0.0, 1.0);
  switch (map) {
    case Colormap::kViridis:
      return Interpolate(kViridis, t);
    case Colormap::kBlueRed:
      return Interpolate(kBlueRed, t);
  }
  return {128, 128, 128};
}

int HeatmapCellPixels(int rows, int cols, const HeatmapOptions& options) {
  if (options.cell_pixels > 0) return options.cell_pixels;
  const int n = std::max({rows, cols, 1});
  return std::clamp(2048 / n, n <= 4096 ? 2 : 1, 16);
}

RgbImage RenderHeatmap(const Eigen::Ref<const Eigen::MatrixXd>& values,
                       const HeatmapOptions& options) {
  const int rows = static_cast<int>(values.rows());
  const int cols = static_cast<int>(values.cols());
  const int cell = HeatmapCellPixels(rows, cols, options);
  RgbImage image(cols * cell, rows * cell);
  if (rows == 0 || cols == 0) return image;

  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double v = values(r, c);
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  if (options.min_value) lo = *options.min_value;
  if (options.max_value) hi = *options.max_value;
  // A constant matrix maps to the low end rather than dividing by zero.
  const double span = (std::isfinite(lo) && std::isfinite(hi) && hi > lo) ? hi - lo : 0.0;

  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double v = values(r, c);
      double t = std::numeric_limits<double>::quiet_NaN();
      if (std::isfinite(v)) t = span > 0 ? (v - lo) / span : 0.0;
      FillRect(image, c * cell, r * cell, cell, cell, MapColor(options.colormap, t));
    }
  }
  for (int r : options.row_markers) {
    if (r >= 0 && r < rows) FillRect(image, 0, r * cell, image.width, 1, options.marker_color);
  }
  for (int c : options.column_markers) {
    if (c >= 0 && c < cols) FillRect(image, c * cell, 0, 1, image.height, options.marker_color);
  }
  const int half = cell / 2;
  for (const HeatmapPath& path : options.paths) {
    for (size_t k = 0; k < path.cells.size(); ++k) {
      const auto [r1, c1] = path.cells[k];
      const auto [r0, c0] = k == 0 ? path.cells[k] : path.cells[k - 1];
      DrawLine(image, c0 * cell + half, r0 * cell + half, c1 * cell + half, r1 * cell + half,
               path.color);
    }
  }
  return image;
}

absl::Status WritePng(const std::filesystem::path& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height * 3) {
    return absl::InvalidArgumentError(absl::StrCat("cannot write ", path.string(), ": image is ",
                                                   image.width, " x ", image.height, " with ",
                                                   image.pixels.size(), " bytes"));
  }
  if (path.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
  }
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  const int ok = png_image_write_to_file(&png, path.c_str(), /*convert_to_8bit=*/0,
                                         image.pixels.data(), /*row_stride=*/0,
                                         /*colormap=*/nullptr);
  if (!ok) {
    const std::string message = png.message;
    png_image_free(&png);
    return absl::UnknownError(absl::StrCat("cannot write PNG ", path.string(), ": ", message));
  }
  return absl::OkStatus();
}

absl::StatusOr<RgbImage> ReadPng(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat("PNG file not found: ", path.string()));
  }
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    const std::string message = png.message;
    png_image_free(&png);
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read PNG ", path.string(), ": ", message));
  }
  png.format = PNG_FORMAT_RGB;
  RgbImage image(static_cast<int>(png.width), static_cast<int>(png.height));
  if (!png_image_finish_read(&png, /*background=*/nullptr, image.pixels.data(), /*row_stride=*/0,
                             /*colormap=*/nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return absl::InvalidArgumentError(
        absl::StrCat("cannot decode PNG ", path.string(), ": ", message));
  }
  return image;
}

absl::Status WriteHeatmapPng(const std::filesystem::path& path,
                             const Eigen::Ref<const Eigen::MatrixXd>& values,
                             const HeatmapOptions& options) {
  if (values.rows() == 0 || values.cols() == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot write heatmap ", path.string(), ": the matrix is empty"));
  }
  return WritePng(path, RenderHeatmap(values, options));
}

}  // namespace gallop::client
