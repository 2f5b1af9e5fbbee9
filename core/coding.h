// Fixed-width little-endian encoding of integers and IEEE-754 binary64 doubles, the byte layout
// of every stored blob, and the big-endian forms that some input formats (MDD, binary PLY) use.
// Values are written byte by byte, never by copying memory, so bytes read the same on every host
// whatever its byte order.
#ifndef GALLOP_CORE_CODING_H_
#define GALLOP_CORE_CODING_H_

#include <bit>
#include <cstdint>
#include <string>
#include <string_view>

namespace gallop {

// Appends the low `bytes` bytes of `value` to `dst`, least significant first. `bytes` is 1..8.
inline void PutLittleEndian(std::string* dst, uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) dst->push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

// Appends 4 (PutFixed32) or 8 (PutFixed64, PutDouble) bytes to `dst`.
inline void PutFixed32(std::string* dst, uint32_t value) { PutLittleEndian(dst, value, 4); }
inline void PutFixed64(std::string* dst, uint64_t value) { PutLittleEndian(dst, value, 8); }
inline void PutDouble(std::string* dst, double value) {
  PutFixed64(dst, std::bit_cast<uint64_t>(value));
}

// The value of the `bytes` bytes at `src`, least significant first. The caller guarantees that
// `bytes` (1..8) bytes are readable there.
inline uint64_t DecodeLittleEndian(const char* src, int bytes) {
  uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) value |= uint64_t{static_cast<uint8_t>(src[i])} << (8 * i);
  return value;
}

// Reads 4 (DecodeFixed32) or 8 (DecodeFixed64, DecodeDouble) bytes at `src`, which must be
// readable.
inline uint32_t DecodeFixed32(const char* src) {
  return static_cast<uint32_t>(DecodeLittleEndian(src, 4));
}
inline uint64_t DecodeFixed64(const char* src) { return DecodeLittleEndian(src, 8); }
inline double DecodeDouble(const char* src) { return std::bit_cast<double>(DecodeFixed64(src)); }

// Big-endian counterparts: `bytes` (1..8) bytes, most significant first.
inline void PutBigEndian(std::string* dst, uint64_t value, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) dst->push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}
inline uint64_t DecodeBigEndian(const char* src, int bytes) {
  uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) value = (value << 8) | static_cast<uint8_t>(src[i]);
  return value;
}

// Consumes a fixed-width value from the front of `input`. False, with `input` unchanged, when
// fewer bytes than the width remain.
inline bool GetFixed32(std::string_view* input, uint32_t* value) {
  if (input->size() < 4) return false;
  *value = DecodeFixed32(input->data());
  input->remove_prefix(4);
  return true;
}
inline bool GetFixed64(std::string_view* input, uint64_t* value) {
  if (input->size() < 8) return false;
  *value = DecodeFixed64(input->data());
  input->remove_prefix(8);
  return true;
}

}  // namespace gallop

#endif  // GALLOP_CORE_CODING_H_
