// FNV-1a (64 bit) over raw bytes: the byte hash of the project, for seed-stream names (part of
// every log, never to change); hash_words() for in-memory lookups of large or hot keys. Neither is
// for anything adversarial.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace binpick {

inline constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ULL;

/// Hash of `bytes` bytes at `data`, continuing from `h` (pass a previous result to hash several
/// buffers as one).
inline std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = kFnv1aOffset) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ b[i]) * 0x100000001b3ULL;
  return h;
}

/// A lookup hash of `bytes` bytes at `data`, continuing from `h`: eight bytes per multiply and
/// shift (FNV-1a takes one per multiply, a chain of dependent multiplies on long keys), the tail
/// by FNV-1a. Well spread for table lookups; its values are not stable across versions: never
/// store or log them.
inline std::uint64_t hash_words(const void* data, std::size_t bytes, std::uint64_t h = kFnv1aOffset) {
  const auto* b = static_cast<const unsigned char*>(data);
  std::size_t i = 0;
  for (; i + 8 <= bytes; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, b + i, sizeof(w));
    h = (h ^ w) * 0xff51afd7ed558ccdULL;
    h ^= h >> 32;
  }
  return fnv1a(b + i, bytes - i, h);
}

}  // namespace binpick
