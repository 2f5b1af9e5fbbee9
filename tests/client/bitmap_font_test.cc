#include "client/bitmap_font.h"

#include <gtest/gtest.h>

namespace gallop::client {
namespace {

int Inked(const RgbImage& image) {
  int n = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) n += image.at(x, y) != Rgb{0, 0, 0};
  }
  return n;
}

TEST(BitmapFontTest, WidthIsTheAdvanceOfAllButTheLastGlyphPlusItsWidth) {
  EXPECT_EQ(TextWidth("", 2), 0);
  EXPECT_EQ(TextWidth("7", 1), 5);
  EXPECT_EQ(TextWidth("DTW", 2), 2 * 6 * 2 + 5 * 2);
  EXPECT_EQ(TextHeight(3), 21);
}

TEST(BitmapFontTest, GlyphsAreScaledSquaresAndLowerCaseDrawsAsUpperCase) {
  RgbImage one(20, 20), three(60, 60), lower(20, 20), upper(20, 20);
  DrawText(one, 0, 0, "1", 1, {255, 255, 255});
  DrawText(three, 0, 0, "1", 3, {255, 255, 255});
  // "1": 1 + 2 + 1 + 1 + 1 + 1 + 3 pixels on.
  EXPECT_EQ(Inked(one), 10);
  EXPECT_EQ(Inked(three), 90);
  DrawText(lower, 0, 0, "m", 1, {255, 255, 255});
  DrawText(upper, 0, 0, "M", 1, {255, 255, 255});
  EXPECT_EQ(lower.pixels, upper.pixels);
}

TEST(BitmapFontTest, UnknownCharactersDrawAsAQuestionMarkAndClipAtTheEdges) {
  RgbImage unknown(10, 10), question(10, 10), clipped(4, 4);
  DrawText(unknown, 0, 0, "#", 1, {9, 9, 9});
  DrawText(question, 0, 0, "?", 1, {9, 9, 9});
  EXPECT_EQ(unknown.pixels, question.pixels);
  DrawText(clipped, -2, -3, "WWWW", 2, {9, 9, 9});  // mostly outside: must not write out of bounds
  EXPECT_GT(Inked(clipped), 0);
}

}  // namespace
}  // namespace gallop::client
