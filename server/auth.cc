#include "server/auth.h"

#include <arpa/inet.h>
#include <openssl/crypto.h>

#include <fstream>
#include <sstream>
#include <utility>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "storage/content_hash.h"

namespace gallop::server {
namespace {

constexpr size_t kMinTokenLength = 16;
constexpr size_t kMaxTokenLength = 4096;
constexpr size_t kMaxNameLength = 64;

struct RpcRole {
  const char* rpc;
  Role role;
};

// Every rpc of gallop.v1.Motion (tests/server/auth_test.cc checks the list against the proto).
constexpr RpcRole kRpcRoles[] = {
    {"Query", Role::kReader},           {"Compare", Role::kReader},
    {"GetAnimation", Role::kReader},    {"ListAnimations", Role::kReader},
    {"GetAnalysis", Role::kReader},     {"ExportAnimation", Role::kReader},
    {"GetModel", Role::kReader},        {"Ingest", Role::kWriter},
    {"UpdateAnimation", Role::kWriter}, {"DeleteAnimation", Role::kAdmin},
    {"TrainModel", Role::kAdmin},
};

bool IsTokenCharacter(char c) { return c > ' ' && c < 0x7f; }

absl::Status ValidateName(absl::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength) {
    return absl::InvalidArgumentError(
        absl::StrCat("NAME has ", name.size(), " characters, expected 1..", kMaxNameLength));
  }
  for (char c : name) {
    if (!IsTokenCharacter(c)) {
      return absl::InvalidArgumentError(
          absl::StrCat("NAME holds character ", static_cast<int>(static_cast<unsigned char>(c)),
                       ", expected printable ASCII without spaces"));
    }
  }
  return absl::OkStatus();
}

std::string ToHex(const TokenHash& hash) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex(2 * hash.size(), '0');
  for (size_t i = 0; i < hash.size(); ++i) {
    hex[2 * i] = kDigits[hash[i] >> 4];
    hex[2 * i + 1] = kDigits[hash[i] & 0xf];
  }
  return hex;
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

absl::StatusOr<TokenHash> ParseHash(absl::string_view hex) {
  TokenHash hash{};
  if (hex.size() != 2 * hash.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("HASH has ", hex.size(), " characters, expected 64 hex digits (SHA-256)"));
  }
  for (size_t i = 0; i < hash.size(); ++i) {
    const int high = HexDigit(hex[2 * i]);
    const int low = HexDigit(hex[2 * i + 1]);
    if (high < 0 || low < 0) {
      return absl::InvalidArgumentError("HASH holds a character that is not a hex digit");
    }
    hash[i] = static_cast<uint8_t>(high * 16 + low);
  }
  return hash;
}

// One non-comment line: exactly HASH NAME ROLE.
absl::StatusOr<TokenEntry> ParseTokenLine(absl::string_view line) {
  const std::vector<absl::string_view> fields =
      absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
  if (fields.size() != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(fields.size(), " fields, expected 3: HASH NAME ROLE"));
  }
  TokenEntry entry;
  absl::StatusOr<TokenHash> hash = ParseHash(fields[0]);
  if (!hash.ok()) return hash.status();
  entry.hash = *hash;
  if (absl::Status s = ValidateName(fields[1]); !s.ok()) return s;
  entry.name = std::string(fields[1]);
  absl::StatusOr<Role> role = ParseRole(fields[2]);
  if (!role.ok()) return absl::InvalidArgumentError(absl::StrCat("ROLE ", role.status().message()));
  entry.role = *role;
  return entry;
}

}  // namespace

absl::string_view RoleName(Role role) {
  switch (role) {
    case Role::kReader:
      return "reader";
    case Role::kWriter:
      return "writer";
    case Role::kAdmin:
      return "admin";
  }
  return "?";
}

absl::StatusOr<Role> ParseRole(absl::string_view name) {
  for (Role role : {Role::kReader, Role::kWriter, Role::kAdmin}) {
    if (name == RoleName(role)) return role;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("is '", name, "', expected reader, writer or admin"));
}

absl::StatusOr<Role> RequiredRole(absl::string_view rpc) {
  for (const RpcRole& entry : kRpcRoles) {
    if (rpc == entry.rpc) return entry.role;
  }
  return absl::NotFoundError(absl::StrCat("no role is defined for rpc '", rpc, "'"));
}

TokenHash HashToken(absl::string_view token) {
  storage::Sha256 sha;
  sha.Update(std::string_view(token.data(), token.size()));
  return sha.Finish();
}

absl::Status ValidateToken(absl::string_view token, absl::string_view what) {
  if (token.size() < kMinTokenLength || token.size() > kMaxTokenLength) {
    return absl::InvalidArgumentError(absl::StrCat(what, " has ", token.size(),
                                                   " characters, expected ", kMinTokenLength, "..",
                                                   kMaxTokenLength));
  }
  for (char c : token) {
    if (!IsTokenCharacter(c)) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " holds character ", static_cast<int>(static_cast<unsigned char>(c)),
                       ", expected printable ASCII without spaces"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> TokenLine(absl::string_view token, absl::string_view name, Role role) {
  if (absl::Status s = ValidateToken(token, "token"); !s.ok()) return s;
  if (absl::Status s = ValidateName(name); !s.ok()) return s;
  return absl::StrCat(ToHex(HashToken(token)), " ", name, " ", RoleName(role));
}

absl::StatusOr<std::vector<TokenEntry>> ParseTokenFile(absl::string_view contents,
                                                       absl::string_view source) {
  std::vector<TokenEntry> entries;
  absl::flat_hash_set<std::string> hashes;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(contents, '\n')) {
    ++line_number;
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line[0] == '#') continue;
    absl::StatusOr<TokenEntry> entry = ParseTokenLine(line);
    if (!entry.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat(source, ":", line_number, ": ", entry.status().message()));
    }
    // The same token twice would leave its caller's name and role to the order of the lines.
    if (!hashes.insert(ToHex(entry->hash)).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(source, ":", line_number, ": HASH repeats an earlier line's"));
    }
    entries.push_back(*std::move(entry));
  }
  if (entries.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": no token lines (expected HASH NAME ROLE; see --hash-token)"));
  }
  return entries;
}

absl::StatusOr<std::vector<TokenEntry>> ReadTokenFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  std::ostringstream contents;
  contents << in.rdbuf();
  return ParseTokenFile(contents.str(), path);
}

const TokenEntry* FindToken(const std::vector<TokenEntry>& entries, absl::string_view token) {
  const TokenHash hash = HashToken(token);
  const TokenEntry* found = nullptr;
  for (const TokenEntry& entry : entries) {
    // No early exit: the loop's time depends on the number of entries only.
    const bool equal = CRYPTO_memcmp(entry.hash.data(), hash.data(), hash.size()) == 0;
    if (equal) found = &entry;
  }
  return found;
}

bool IsLoopbackListenAddress(absl::string_view listen) {
  if (absl::StartsWith(listen, "unix:") || absl::StartsWith(listen, "unix-abstract:")) return true;
  absl::string_view host = listen;
  if (const size_t colon = listen.rfind(':'); colon != absl::string_view::npos) {
    host = listen.substr(0, colon);
  }
  if (absl::StartsWith(host, "[") && absl::EndsWith(host, "]")) {
    host = host.substr(1, host.size() - 2);
  }
  if (absl::EqualsIgnoreCase(host, "localhost")) return true;
  const std::string host_string(host);
  in_addr v4{};
  if (inet_pton(AF_INET, host_string.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;
  }
  in6_addr v6{};
  if (inet_pton(AF_INET6, host_string.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;
}

}  // namespace gallop::server
