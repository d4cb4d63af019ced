// SHA-256 against the FIPS 180-4 / NIST example digests, in one piece and fed in uneven chunks.
#include "binpick/core/error.hpp"
#include "binpick/core/sha256.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace binpick {
namespace {

TEST(Sha256Test, NistExamples) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256Test, ChunksAndPaddingBoundaries) {
  // Lengths around the 55/56/64-byte padding boundaries, fed whole and in chunks of 1, 7 and 63 bytes.
  for (const std::size_t length : {55u, 56u, 63u, 64u, 65u, 119u, 120u, 1000u}) {
    std::string text(length, '\0');
    for (std::size_t i = 0; i < length; ++i) text[i] = static_cast<char>('a' + (i * 7) % 26);
    const std::string whole = sha256_hex(text);
    for (const std::size_t chunk : {1u, 7u, 63u}) {
      Sha256 h;
      for (std::size_t i = 0; i < length; i += chunk) h.update(std::string_view(text).substr(i, chunk));
      EXPECT_EQ(h.hex(), whole) << length << " in chunks of " << chunk;
    }
  }
  EXPECT_NE(sha256_hex(std::string(56, 'a')), sha256_hex(std::string(55, 'a')));
}

TEST(Sha256Test, FilesAndMissingFiles) {
  const auto path = std::filesystem::temp_directory_path() / "binpick_sha256_test.txt";
  { std::ofstream(path, std::ios::binary) << "abc"; }
  EXPECT_EQ(sha256_file(path), sha256_hex("abc"));
  std::filesystem::remove(path);
  EXPECT_THROW((void)sha256_file(path), InputError);
}

}  // namespace
}  // namespace binpick
