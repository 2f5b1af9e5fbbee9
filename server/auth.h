// Who may call what: the caller roles, the role each gallop.v1.Motion rpc needs, and the token
// file that maps bearer tokens to callers. Tokens are kept as their SHA-256 only (a leaked token
// file does not leak a token), and a presented token is checked against every entry in time
// independent of where, or whether, it matches. Pure functions and values; no gRPC.
//
// Token file: one caller per line, `HASH NAME ROLE`, separated by spaces or tabs; blank lines
// and lines starting with '#' are skipped.
//   HASH  64 hex digits, the SHA-256 of the token (TokenLine() / `gallopd --hash-token` make it)
//   NAME  1..64 printable ASCII characters without spaces, shown in the request log
//   ROLE  reader | writer | admin
#ifndef GALLOP_SERVER_AUTH_H_
#define GALLOP_SERVER_AUTH_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace gallop::server {

// Ordered: each role may do everything the roles before it may.
enum class Role { kReader, kWriter, kAdmin };

// "reader", "writer" or "admin".
absl::string_view RoleName(Role role);
// The inverse of RoleName; INVALID_ARGUMENT naming the accepted names otherwise.
absl::StatusOr<Role> ParseRole(absl::string_view name);

// The least role that may call `rpc` (a gallop.v1.Motion method name such as "Ingest"):
// reader for the reading rpcs, writer for Ingest and UpdateAnimation, admin for
// DeleteAnimation and TrainModel. NOT_FOUND for a name that is not an rpc of the service
// (callers then refuse the call).
absl::StatusOr<Role> RequiredRole(absl::string_view rpc);

using TokenHash = std::array<uint8_t, 32>;

struct TokenEntry {
  TokenHash hash{};  // SHA-256 of the token
  std::string name;
  Role role = Role::kReader;
};

// SHA-256 of `token`.
TokenHash HashToken(absl::string_view token);

// INVALID_ARGUMENT unless `token` has 16..4096 characters, all printable ASCII without spaces
// (what an HTTP/2 header value carries unchanged). `what` starts the message ("token").
absl::Status ValidateToken(absl::string_view token, absl::string_view what);

// The token file line for a caller: "HASH NAME ROLE" (no newline). INVALID_ARGUMENT for a token
// ValidateToken refuses or a name a token file cannot hold.
absl::StatusOr<std::string> TokenLine(absl::string_view token, absl::string_view name, Role role);

// The entries of a token file's `contents`; `source` (the path) starts every message.
// INVALID_ARGUMENT naming the line and the field for a malformed line ("tokens.txt:3: ROLE is
// 'root', expected reader, writer or admin"), a hash given twice, or a file without entries.
absl::StatusOr<std::vector<TokenEntry>> ParseTokenFile(absl::string_view contents,
                                                       absl::string_view source);

// ParseTokenFile of the file at `path`; NOT_FOUND when it cannot be read.
absl::StatusOr<std::vector<TokenEntry>> ReadTokenFile(const std::string& path);

// The entry whose hash is SHA-256(`token`), or null. Every entry is compared, each in constant
// time, so the time taken does not depend on which entry matches or how much of a hash does.
const TokenEntry* FindToken(const std::vector<TokenEntry>& entries, absl::string_view token);

// True when `listen` (host:port as --listen takes it) can only be reached from this machine:
// hosts in 127.0.0.0/8, ::1, "localhost", and unix: sockets. Anything else, including an empty
// host or 0.0.0.0, counts as reachable from the network.
bool IsLoopbackListenAddress(absl::string_view listen);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_AUTH_H_
