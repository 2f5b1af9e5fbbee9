// Content hashes on OpenSSL's SHA-256 (EVP interface: the low-level SHA256_* calls are
// deprecated in OpenSSL 3).
#include "storage/content_hash.h"

#include <openssl/evp.h>

#include <cassert>
#include <cstdlib>

namespace gallop::storage {
namespace {

std::string ToHex(const std::array<uint8_t, 32>& digest) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex(64, '0');
  for (size_t i = 0; i < digest.size(); ++i) {
    hex[2 * i] = kDigits[digest[i] >> 4];
    hex[2 * i + 1] = kDigits[digest[i] & 0xf];
  }
  return hex;
}

std::string LittleEndian64(uint64_t v) {
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((v >> (8 * i)) & 0xff);
  return out;
}

}  // namespace

void Sha256::FreeContext::operator()(evp_md_ctx_st* context) const { EVP_MD_CTX_free(context); }

Sha256::Sha256() : context_(EVP_MD_CTX_new()) {
  // Only allocation can fail here; there is no way on from that.
  if (context_ == nullptr || EVP_DigestInit_ex(context_.get(), EVP_sha256(), nullptr) != 1) {
    std::abort();
  }
}

void Sha256::Update(std::string_view bytes) {
  assert(!finished_ && "Sha256::Update after Finish");
  EVP_DigestUpdate(context_.get(), bytes.data(), bytes.size());
}

std::array<uint8_t, 32> Sha256::Finish() {
  assert(!finished_ && "Sha256::Finish called twice");
  finished_ = true;
  std::array<uint8_t, 32> digest{};
  unsigned int length = 0;
  EVP_DigestFinal_ex(context_.get(), digest.data(), &length);
  assert(length == digest.size());
  return digest;
}

std::string Sha256Hex(std::string_view bytes) {
  Sha256 sha;
  sha.Update(bytes);
  return ToHex(sha.Finish());
}

void ContentHasher::AddFrame(std::string_view frame) {
  sha_.Update(LittleEndian64(frame.size()));
  sha_.Update(frame);
}

std::string ContentHasher::Finish() { return ToHex(sha_.Finish()); }

std::string ContentHash(absl::Span<const std::string> frames) {
  ContentHasher hasher;
  for (const std::string& frame : frames) hasher.AddFrame(frame);
  return hasher.Finish();
}

}  // namespace gallop::storage
