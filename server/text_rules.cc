#include "server/text_rules.h"

#include <cstdint>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace gallop::server {
namespace {

// Decodes the UTF-8 sequence at text[i] into *code and returns its length, or 0 when it is not
// valid UTF-8 (overlong forms, surrogates and code points above U+10FFFF included).
size_t DecodeUtf8(absl::string_view text, size_t i, uint32_t* code) {
  const auto byte = [&](size_t k) { return static_cast<uint8_t>(text[k]); };
  const uint8_t b0 = byte(i);
  size_t length = 0;
  uint32_t min = 0;
  if (b0 < 0x80) {
    *code = b0;
    return 1;
  } else if ((b0 & 0xE0) == 0xC0) {
    length = 2, *code = b0 & 0x1F, min = 0x80;
  } else if ((b0 & 0xF0) == 0xE0) {
    length = 3, *code = b0 & 0x0F, min = 0x800;
  } else if ((b0 & 0xF8) == 0xF0) {
    length = 4, *code = b0 & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  for (size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    *code = (*code << 6) | (byte(i + k) & 0x3F);
  }
  if (*code < min || *code > 0x10FFFF || (*code >= 0xD800 && *code <= 0xDFFF)) return 0;
  return length;
}

bool IsControl(uint32_t c) { return c < 0x20 || (c >= 0x7F && c <= 0x9F); }

bool IsBidiControl(uint32_t c) {
  return c == 0x061C || c == 0x200E || c == 0x200F || (c >= 0x202A && c <= 0x202E) ||
         (c >= 0x2066 && c <= 0x2069);
}

// White space and the zero-width characters that show nothing on their own.
bool IsBlank(uint32_t c) {
  return c == 0x20 || c == 0xA0 || c == 0x1680 || (c >= 0x2000 && c <= 0x200D) || c == 0x2028 ||
         c == 0x2029 || c == 0x202F || c == 0x205F || c == 0x2060 || c == 0x3000 || c == 0xFEFF;
}

}  // namespace

absl::Status CheckDisplayText(absl::string_view field, absl::string_view text, size_t max_bytes) {
  if (text.empty() || text.size() > max_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " is ", text.size(), " bytes, expected 1 to ", max_bytes));
  }
  bool blank = true;
  for (size_t i = 0; i < text.size();) {
    uint32_t c = 0;
    const size_t length = DecodeUtf8(text, i, &c);
    if (length == 0) {
      return absl::InvalidArgumentError(absl::StrCat(field, " is not valid UTF-8 at byte ", i));
    }
    if (IsControl(c) || IsBidiControl(c)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s holds %s U+%04X at byte %d", field,
          IsControl(c) ? "the control character" : "the bidirectional formatting character", c, i));
    }
    blank = blank && IsBlank(c);
    i += length;
  }
  if (blank) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " holds only white space or invisible characters"));
  }
  return absl::OkStatus();
}

}  // namespace gallop::server
