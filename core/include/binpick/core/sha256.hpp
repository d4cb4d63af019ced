// SHA-256 (FIPS 180-4) of bytes and files: the content hash that ties a batch's shards to the
// scene and files they were run from, so a changed model or mesh is seen on resume and merge.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace binpick {

/// Incremental SHA-256: update() any number of times, then hex() once.
class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t bytes);
  void update(std::string_view text) { update(text.data(), text.size()); }
  /// The digest as 64 lower-case hex digits. Ends the hash: update() after it is a logic error.
  std::string hex();

 private:
  void compress(const unsigned char* block);
  std::uint32_t state_[8];
  unsigned char buffer_[64];
  std::size_t buffered_ = 0;
  std::uint64_t total_bytes_ = 0;
  bool finished_ = false;
};

/// SHA-256 of `text`, as hex.
std::string sha256_hex(std::string_view text);

/// SHA-256 of the file's bytes, as hex. Throws InputError naming the file when it cannot be read.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace binpick
