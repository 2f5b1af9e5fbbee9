#include "server/page_token.h"

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "server/proto_convert.h"

namespace gallop::server {
namespace {

constexpr uint8_t kTokenVersion = 1;
constexpr size_t kTokenBytes = 17;
// base64url of kTokenBytes bytes without padding.
constexpr size_t kTokenChars = (kTokenBytes * 8 + 5) / 6;

// FNV-1a over each tag's length (8 bytes) and bytes: equal for equal tag lists only (up to
// collisions), the same on every host and in every process.
uint64_t FilterHash(absl::Span<const std::string> tags) {
  uint64_t h = 0xcbf29ce484222325ULL;
  const auto mix = [&h](uint8_t byte) {
    h ^= byte;
    h *= 0x100000001b3ULL;
  };
  for (const std::string& tag : tags) {
    for (int i = 0; i < 8; ++i) mix(static_cast<uint8_t>(uint64_t{tag.size()} >> (8 * i)));
    for (const char c : tag) mix(static_cast<uint8_t>(c));
  }
  return h;
}

void PutLittleEndian(uint64_t v, std::string* out) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>(v >> (8 * i)));
}

uint64_t GetLittleEndian(absl::string_view bytes) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<uint8_t>(bytes[i]);
  return v;
}

}  // namespace

std::string PageTokenFor(int64_t after_id, absl::Span<const std::string> required_tags) {
  std::string raw;
  raw.push_back(static_cast<char>(kTokenVersion));
  PutLittleEndian(static_cast<uint64_t>(after_id), &raw);
  PutLittleEndian(FilterHash(required_tags), &raw);
  return absl::WebSafeBase64Escape(raw);
}

absl::StatusOr<int64_t> AfterIdFromPageToken(absl::string_view token,
                                             absl::Span<const std::string> required_tags) {
  if (token.empty()) return 0;
  const auto bad = [&](absl::string_view why) {
    return InvalidField("page_token", absl::StrCat(why,
                                                   "; pass the next_page_token of the "
                                                   "previous page, or none for the first"));
  };
  std::string raw;
  if (token.size() != kTokenChars || !absl::WebSafeBase64Unescape(token, &raw) ||
      raw.size() != kTokenBytes || static_cast<uint8_t>(raw[0]) != kTokenVersion ||
      absl::WebSafeBase64Escape(raw) != token) {
    return bad("was not issued by this server");
  }
  const uint64_t after_id = GetLittleEndian(absl::string_view(raw).substr(1, 8));
  if (after_id == 0 || after_id > static_cast<uint64_t>(INT64_MAX)) {
    return bad("was not issued by this server");
  }
  if (GetLittleEndian(absl::string_view(raw).substr(9, 8)) != FilterHash(required_tags)) {
    return bad("was issued for a listing with other required_tags");
  }
  return static_cast<int64_t>(after_id);
}

}  // namespace gallop::server
