// Content identity of an upload: SHA-256 (FIPS 180-4) over the Draco frames exactly as received.
// Two uploads get the same hash exactly when they hold the same frames byte for byte, in the
// same order; the store uses it to make ingest idempotent. SHA-256 rather than a 128-bit
// non-cryptographic hash because ids are shared between users: a deliberate collision would let
// one upload alias another. Computed by OpenSSL's libcrypto (already linked by gRPC), which uses
// the CPU's SHA extensions where present. Cost O(total bytes).
#ifndef GALLOP_STORAGE_CONTENT_HASH_H_
#define GALLOP_STORAGE_CONTENT_HASH_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "absl/types/span.h"

struct evp_md_ctx_st;  // OpenSSL's EVP_MD_CTX, kept out of this header

namespace gallop::storage {

// Incremental SHA-256. Feed bytes with Update() in any chunking, then call Finish() once.
// Not thread-safe; move-only.
class Sha256 {
 public:
  Sha256();
  void Update(std::string_view bytes);
  // The 32-byte digest. The object must not be used afterwards (asserted).
  std::array<uint8_t, 32> Finish();

 private:
  struct FreeContext {
    void operator()(evp_md_ctx_st* context) const;
  };
  std::unique_ptr<evp_md_ctx_st, FreeContext> context_;
  bool finished_ = false;
};

// Lowercase hex of SHA-256(bytes): 64 characters.
std::string Sha256Hex(std::string_view bytes);

// Incremental form of ContentHash(), for hashing frames as they arrive from a stream:
// call AddFrame() once per frame in order, then Finish() once.
class ContentHasher {
 public:
  void AddFrame(std::string_view frame);
  std::string Finish();

 private:
  Sha256 sha_;
};

// The content hash of an animation: lowercase hex SHA-256 of the concatenation, over the frames
// in order, of u64le(frame size in bytes) followed by the frame bytes. The length prefixes make
// frame boundaries part of the identity (["ab","c"] != ["a","bc"]) without needing the frame
// count up front, so a server can hash frames as they stream in.
std::string ContentHash(absl::Span<const std::string> frames);

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_CONTENT_HASH_H_
