// Minimal PNG reading/writing over libpng (8-bit RGB, 8- and 16-bit gray). Writes go to a temporary
// name and are renamed, so no half-written file is left behind.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace binpick {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< 3 bytes per pixel, row-major
  RgbImage() = default;
  RgbImage(int w, int h, std::uint8_t fill = 0) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3, fill) {}
  void set(int u, int v, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    if (u < 0 || v < 0 || u >= width || v >= height) return;
    auto* p = &rgb[(static_cast<std::size_t>(v) * width + u) * 3];
    p[0] = r;
    p[1] = g;
    p[2] = b;
  }
};

/// Writers: InputError naming the file when it cannot be created, std::runtime_error naming it
/// when a write fails (disk full, I/O error); no file is left behind then.
void write_png_rgb(const RgbImage& image, const std::filesystem::path& path);
/// An 8-bit gray image that is 0 outside the window (x, y, w, h) and `window` (w*h bytes, row-major)
/// inside it, such as an object's mask. Its zlib stream codes runs of equal bytes directly (fixed
/// Huffman codes, distance-1 matches) with the checksum computed per run, so the cost grows with
/// the window and the number of rows, not with the image: a few microseconds for a small mask.
/// The PNG file's bytes; throws InputError when the window does not fit the image.
std::string encode_png_gray8_window(int width, int height, int x, int y, int w, int h, const std::vector<std::uint8_t>& window);
/// The same written to `path` (through a temporary name, like the other writers).
void write_png_gray8_window(int width, int height, int x, int y, int w, int h, const std::vector<std::uint8_t>& window,
                            const std::filesystem::path& path);
void write_png_gray16(int width, int height, const std::vector<std::uint16_t>& pixels, const std::filesystem::path& path);
/// Reads a grayscale PNG (8 or 16 bit) as 16-bit values. Throws InputError naming the file.
std::vector<std::uint16_t> read_png_gray16(const std::filesystem::path& path, int& width, int& height);

/// Draws a line (Bresenham) into an RGB image, clipped.
void draw_line(RgbImage& image, double u0, double v0, double u1, double v1, std::uint8_t r, std::uint8_t g, std::uint8_t b);

}  // namespace binpick
