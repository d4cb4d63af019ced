// FNV-1a (64 bit) over raw bytes: the one byte hash of the project, for seed-stream names and
// cache keys. Fast and well spread for short keys; not for anything adversarial.
#pragma once

#include <cstddef>
#include <cstdint>

namespace binpick {

inline constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ULL;

/// Hash of `bytes` bytes at `data`, continuing from `h` (pass a previous result to hash several
/// buffers as one).
inline std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = kFnv1aOffset) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ b[i]) * 0x100000001b3ULL;
  return h;
}

}  // namespace binpick
