// The run-coded PNG writer for windowed 8-bit images (masks): what libpng reads back is the image,
// pixel for pixel, for windows at the edges, short and long runs and every byte value.
#include "binpick/core/error.hpp"
#include "binpick/core/png_io.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

namespace binpick {
namespace {

/// Writes the window, reads the PNG back with libpng and compares every pixel of the image.
void round_trip(int width, int height, int x, int y, int w, int h, const std::vector<std::uint8_t>& window) {
  // One file per test and process: ctest runs the tests of this file side by side.
  const auto path = std::filesystem::temp_directory_path() /
                    ("binpick_png_window_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
                     "_" + std::to_string(::getpid()) + ".png");
  write_png_gray8_window(width, height, x, y, w, h, window, path);
  int rw = 0, rh = 0;
  const std::vector<std::uint16_t> back = read_png_gray16(path, rw, rh);
  std::filesystem::remove(path);
  ASSERT_EQ(rw, width);
  ASSERT_EQ(rh, height);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const bool inside = u >= x && v >= y && u < x + w && v < y + h;
      const int want = inside ? window[static_cast<std::size_t>((v - y) * w + (u - x))] : 0;
      ASSERT_EQ(back[static_cast<std::size_t>(v * width + u)], want) << "pixel " << u << ", " << v;
    }
}

TEST(PngWindow, MaskInTheMiddle) {
  std::vector<std::uint8_t> m(30 * 20, 0);
  for (int v = 3; v < 17; ++v)
    for (int u = 5 + v % 3; u < 25; ++u) m[static_cast<std::size_t>(v * 30 + u)] = 255;
  round_trip(640, 480, 300, 200, 30, 20, m);
}

TEST(PngWindow, WindowsAtTheEdgesAndEmpty) {
  std::vector<std::uint8_t> m(7 * 5, 255);
  round_trip(7, 5, 0, 0, 7, 5, m);      // the whole image, one run of 255 per row
  round_trip(40, 9, 33, 4, 7, 5, m);    // bottom-right corner
  round_trip(40, 9, 0, 0, 0, 0, {});    // nothing set
  round_trip(1, 1, 0, 0, 1, 1, {255});  // one pixel
}

TEST(PngWindow, EveryValueAndEveryRunLength) {
  // Runs of 1 to 300 bytes (literals, each match length and more than one 258-byte match) of
  // every value, across row ends.
  const int width = 997, height = 60;
  std::vector<std::uint8_t> img(static_cast<std::size_t>(width) * height);
  std::size_t p = 0;
  for (int run = 1; p < img.size(); ++run)
    for (int k = 0; k < run % 301 && p < img.size(); ++k) img[p++] = static_cast<std::uint8_t>((run * 37) % 256);
  round_trip(width, height, 0, 0, width, height, img);
}

TEST(PngWindow, BadWindowIsAnInputError) {
  // Checked before anything is written.
  const auto path = std::filesystem::temp_directory_path() / ("binpick_png_window_bad_" + std::to_string(::getpid()) + ".png");
  EXPECT_THROW(write_png_gray8_window(10, 10, 5, 5, 6, 1, std::vector<std::uint8_t>(6), path), InputError);
  EXPECT_THROW(write_png_gray8_window(10, 10, 0, 0, 2, 2, std::vector<std::uint8_t>(3), path), InputError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace binpick
