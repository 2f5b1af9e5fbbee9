#include "client/heatmap_png.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/bitmap_font.h"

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

constexpr Rgb kBackground = {255, 255, 255};
constexpr Rgb kInk = {40, 40, 40};

// Ticks every 1, 2 or 5 x 10^k indices: the smallest such step that gives at most 10 ticks over
// `count` indices and leaves `min_pixels` between neighbouring ticks `cell` pixels apart.
int TickStep(int count, int cell, int min_pixels, int requested) {
  if (requested > 0) return requested;
  for (int base = 1;; base *= 10) {
    for (int m : {1, 2, 5}) {
      const int step = m * base;
      if ((count - 1) / step + 1 <= 10 && step * cell >= min_pixels) return step;
    }
    if (base > count) return std::max(1, count);
  }
}

std::string FormatValue(double v) { return absl::StrFormat("%.3g", v); }

// The value range the colours span: options' min / max, else the finite min / max of `values`.
std::pair<double, double> ValueRange(const Eigen::Ref<const Eigen::MatrixXd>& values,
                                     const HeatmapOptions& options) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  for (Eigen::Index r = 0; r < values.rows(); ++r) {
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      const double v = values(r, c);
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  if (options.min_value) lo = *options.min_value;
  if (options.max_value) hi = *options.max_value;
  return {lo, hi};
}

// Geometry of the annotations shared by LayoutHeatmap and the drawing.
struct Furniture {
  int s = 2;            // font scale
  int text_height = 0;  // one line of text
  int pad = 0;
  int tick_length = 0;
  int row_step = 1;
  int column_step = 1;
  int bar_gap = 0;
  std::string low_label, high_label;
};

Furniture MeasureFurniture(int rows, int cols, int cell, const HeatmapOptions& options,
                           std::pair<double, double> range) {
  Furniture f;
  f.s = std::max(1, options.annotations.text_scale);
  f.text_height = TextHeight(f.s);
  f.pad = 4 * f.s;
  f.tick_length = 3 * f.s;
  f.row_step = TickStep(rows, cell, f.text_height + f.s, options.annotations.tick_every);
  const int column_label = TextWidth(std::to_string(std::max(cols - 1, 0)), f.s);
  f.column_step = TickStep(cols, cell, column_label + 2 * f.s, options.annotations.tick_every);
  f.bar_gap = 5 * f.s;
  f.low_label = std::isfinite(range.first) ? FormatValue(range.first) : "";
  f.high_label = std::isfinite(range.second) ? FormatValue(range.second) : "";
  return f;
}

HeatmapLayout Layout(int rows, int cols, const HeatmapOptions& options, const Furniture& f) {
  HeatmapLayout layout;
  layout.cell = HeatmapCellPixels(rows, cols, options);
  layout.plot_width = cols * layout.cell;
  layout.plot_height = rows * layout.cell;
  const HeatmapAnnotations& a = options.annotations;
  if (!a.enabled) {
    layout.width = layout.plot_width;
    layout.height = layout.plot_height;
    return layout;
  }
  const int line = f.text_height + f.pad;
  const int row_label = TextWidth(std::to_string(std::max(rows - 1, 0)), f.s);
  layout.plot_x = f.pad + (a.row_axis.empty() ? 0 : kGlyphWidth * f.s + f.pad) + row_label + f.s +
                  f.tick_length;
  // The title, then the colour bar's name, each on a line of its own above the plot.
  layout.plot_y = f.pad + (a.title.empty() ? 0 : line) + (a.value_name.empty() ? 0 : line);
  layout.bar_x = layout.plot_x + layout.plot_width + f.bar_gap;
  layout.bar_width = 5 * f.s;
  const int bar_labels = std::max(TextWidth(f.low_label, f.s), TextWidth(f.high_label, f.s));
  layout.width = std::max({layout.bar_x + layout.bar_width + 2 * f.s + bar_labels + f.pad,
                           layout.bar_x + TextWidth(a.value_name, f.s) + f.pad,
                           layout.plot_x + TextWidth(a.title, f.s) + f.pad});
  int legend = 0;
  for (const HeatmapPath& path : options.paths) {
    if (!path.name.empty()) legend += 16 * f.s + TextWidth(path.name, f.s);
  }
  layout.width = std::max(layout.width, layout.plot_x + legend + f.pad);
  layout.height = layout.plot_y + layout.plot_height + f.tick_length + f.s + f.text_height +
                  (a.column_axis.empty() ? 0 : line) + (legend == 0 ? 0 : line) + f.pad;
  return layout;
}

// Draws the annotations of `layout` around the plot already in `image`.
void DrawFurniture(RgbImage& image, int rows, int cols, const HeatmapOptions& options,
                   const HeatmapLayout& layout, const Furniture& f) {
  const HeatmapAnnotations& a = options.annotations;
  const int s = f.s, x0 = layout.plot_x, y0 = layout.plot_y;
  const int y1 = y0 + layout.plot_height;
  const int thick = std::max(1, s / 2);
  if (!a.title.empty()) DrawText(image, x0, f.pad, a.title, s, kInk);
  // Ticks and numbers: rows down the left edge, columns along the bottom.
  for (int r = 0; r < rows; r += f.row_step) {
    const int y = y0 + r * layout.cell + layout.cell / 2;
    FillRect(image, x0 - f.tick_length, y - thick / 2, f.tick_length, thick, kInk);
    const std::string label = std::to_string(r);
    DrawText(image, x0 - f.tick_length - s - TextWidth(label, s), y - f.text_height / 2, label, s,
             kInk);
  }
  for (int c = 0; c < cols; c += f.column_step) {
    const int x = x0 + c * layout.cell + layout.cell / 2;
    FillRect(image, x - thick / 2, y1, thick, f.tick_length, kInk);
    const std::string label = std::to_string(c);
    DrawText(image, x - TextWidth(label, s) / 2, y1 + f.tick_length + s, label, s, kInk);
  }
  int y = y1 + f.tick_length + s + f.text_height + f.pad;
  if (!a.row_axis.empty()) {
    const int height = static_cast<int>(a.row_axis.size()) * (kGlyphHeight + 2) * s;
    DrawTextVertical(image, f.pad, y0 + std::max(0, (layout.plot_height - height) / 2), a.row_axis,
                     s, kInk);
  }
  if (!a.column_axis.empty()) {
    DrawText(image, x0 + std::max(0, (layout.plot_width - TextWidth(a.column_axis, s)) / 2), y,
             a.column_axis, s, kInk);
    y += f.text_height + f.pad;
  }
  // Colour bar: the maximum's colour at the top, the minimum's at the bottom, framed in ink.
  for (int py = y0; py < y1; ++py) {
    const double t = layout.plot_height > 1 ? 1.0 - double(py - y0) / (layout.plot_height - 1) : 0;
    FillRect(image, layout.bar_x, py, layout.bar_width, 1, MapColor(options.colormap, t));
  }
  FillRect(image, layout.bar_x - 1, y0 - 1, layout.bar_width + 2, 1, kInk);
  FillRect(image, layout.bar_x - 1, y1, layout.bar_width + 2, 1, kInk);
  FillRect(image, layout.bar_x - 1, y0, 1, layout.plot_height, kInk);
  FillRect(image, layout.bar_x + layout.bar_width, y0, 1, layout.plot_height, kInk);
  const int label_x = layout.bar_x + layout.bar_width + 2 * s;
  DrawText(image, label_x, y0, f.high_label, s, kInk);
  DrawText(image, label_x, y1 - f.text_height, f.low_label, s, kInk);
  if (!a.value_name.empty()) {
    DrawText(image, layout.bar_x, y0 - f.pad - f.text_height, a.value_name, s, kInk);
  }
  // Legend: a stroke of each named path's colour, then its name.
  int x = x0;
  for (const HeatmapPath& path : options.paths) {
    if (path.name.empty()) continue;
    FillRect(image, x, y + f.text_height / 2 - s / 2, 10 * s, std::max(1, s), path.color);
    DrawText(image, x + 12 * s, y, path.name, s, kInk);
    x += 16 * s + TextWidth(path.name, s);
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

HeatmapLayout LayoutHeatmap(const Eigen::Ref<const Eigen::MatrixXd>& values,
                            const HeatmapOptions& options) {
  const int rows = static_cast<int>(values.rows());
  const int cols = static_cast<int>(values.cols());
  const int cell = HeatmapCellPixels(rows, cols, options);
  return Layout(rows, cols, options,
                MeasureFurniture(rows, cols, cell, options, ValueRange(values, options)));
}

RgbImage RenderHeatmap(const Eigen::Ref<const Eigen::MatrixXd>& values,
                       const HeatmapOptions& options) {
  const int rows = static_cast<int>(values.rows());
  const int cols = static_cast<int>(values.cols());
  const auto [lo, hi] = ValueRange(values, options);
  const int cell = HeatmapCellPixels(rows, cols, options);
  const Furniture f = MeasureFurniture(rows, cols, cell, options, {lo, hi});
  const HeatmapLayout layout = Layout(rows, cols, options, f);
  RgbImage image(layout.width, layout.height);
  if (rows == 0 || cols == 0) return image;
  FillRect(image, 0, 0, image.width, image.height, kBackground);
  const int x0 = layout.plot_x, y0 = layout.plot_y;

  // A constant matrix maps to the low end rather than dividing by zero.
  const double span = (std::isfinite(lo) && std::isfinite(hi) && hi > lo) ? hi - lo : 0.0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double v = values(r, c);
      double t = std::numeric_limits<double>::quiet_NaN();
      if (std::isfinite(v)) t = span > 0 ? (v - lo) / span : 0.0;
      FillRect(image, x0 + c * cell, y0 + r * cell, cell, cell, MapColor(options.colormap, t));
    }
  }
  for (int r : options.row_markers) {
    if (r >= 0 && r < rows) {
      FillRect(image, x0, y0 + r * cell, layout.plot_width, 1, options.marker_color);
    }
  }
  for (int c : options.column_markers) {
    if (c >= 0 && c < cols) {
      FillRect(image, x0 + c * cell, y0, 1, layout.plot_height, options.marker_color);
    }
  }
  const int half = cell / 2;
  for (const HeatmapPath& path : options.paths) {
    for (size_t k = 0; k < path.cells.size(); ++k) {
      const auto [r1, c1] = path.cells[k];
      const auto [r0, c0] = k == 0 ? path.cells[k] : path.cells[k - 1];
      DrawLine(image, x0 + c0 * cell + half, y0 + r0 * cell + half, x0 + c1 * cell + half,
               y0 + r1 * cell + half, path.color);
    }
  }
  if (options.annotations.enabled) DrawFurniture(image, rows, cols, options, layout, f);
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
