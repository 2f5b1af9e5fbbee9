// What a name or tag a client sends may hold. Names and tags are shown in listings, logs and
// terminals, so besides their length they must be valid UTF-8 without control characters (C0,
// DEL, C1: a NUL truncates C strings, an escape sequence rewrites a terminal), without the
// bidirectional formatting characters that make text display in another order than it is
// stored (U+061C, U+200E/F, U+202A-U+202E, U+2066-U+2069), and not blank (only white space or
// zero-width characters).
#ifndef GALLOP_SERVER_TEXT_RULES_H_
#define GALLOP_SERVER_TEXT_RULES_H_

#include <cstddef>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace gallop::server {

// OK when `text` is 1..max_bytes bytes and follows the rules above; else INVALID_ARGUMENT
// naming `field` and the byte offset of the first offending character.
absl::Status CheckDisplayText(absl::string_view field, absl::string_view text, size_t max_bytes);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_TEXT_RULES_H_
