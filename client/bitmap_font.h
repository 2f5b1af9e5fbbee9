// A 5 x 7 pixel bitmap font for the labels of the PNG figures (axes, colour bars, legends), so
// the pictures need no font files or text library. Covers digits, the Latin letters (lower case
// is drawn as upper case), space and - . , : ( ) / = + _ % ; any other character is drawn as '?'.
#ifndef GALLOP_CLIENT_BITMAP_FONT_H_
#define GALLOP_CLIENT_BITMAP_FONT_H_

#include <string_view>

#include "client/heatmap_png.h"

namespace gallop::client {

// Glyph cell: 5 x 7 pixels, advanced by 6 (one pixel of spacing), all times `scale`.
inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;
inline constexpr int kGlyphAdvance = 6;

// Width in pixels of `text` drawn at `scale` (>= 1): the advance of every character but the
// last, plus the last one's glyph width; 0 for empty text.
int TextWidth(std::string_view text, int scale);

// Height in pixels of one line of text at `scale`.
inline int TextHeight(int scale) { return kGlyphHeight * scale; }

// Draws `text` with its top-left corner at (x, y), each glyph pixel a scale x scale square of
// `color`; pixels outside the image are skipped.
void DrawText(RgbImage& image, int x, int y, std::string_view text, int scale, const Rgb& color);

// Draws `text` one character under the other (a vertical axis title), top-left at (x, y).
void DrawTextVertical(RgbImage& image, int x, int y, std::string_view text, int scale,
                      const Rgb& color);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_BITMAP_FONT_H_
