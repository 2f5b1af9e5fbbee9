// ListAnimations page tokens. A token is opaque to clients: base64url (no padding) of 17 bytes,
// a format version (1), the last id of the page (8 bytes, little-endian) and a 64-bit FNV-1a
// hash of the listing's required tags (8 bytes, little-endian), so that a token only continues
// the listing it came from. The hash tells filters apart; it is no secret and not a signature
// (a client that forges a token only gets a page it could have asked for).
#ifndef GALLOP_SERVER_PAGE_TOKEN_H_
#define GALLOP_SERVER_PAGE_TOKEN_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace gallop::server {

// The token continuing after `after_id` (> 0) a listing filtered by `required_tags` (sorted,
// unique, as RequiredTagsFromProto gives them).
std::string PageTokenFor(int64_t after_id, absl::Span<const std::string> required_tags);

// The after_id of `token` for a listing filtered by `required_tags` (sorted, unique); 0 for the
// empty token (the first page). INVALID_ARGUMENT naming the field page_token (reason
// INVALID_FIELD, BadRequest field violation) for a token PageTokenFor did not produce or
// produced for other required tags.
absl::StatusOr<int64_t> AfterIdFromPageToken(absl::string_view token,
                                             absl::Span<const std::string> required_tags);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_PAGE_TOKEN_H_
