// libpng wrapped: 8-bit RGB and 16-bit gray, written atomically.
#include "binpick/core/png_io.hpp"

#include "binpick/core/error.hpp"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <unistd.h>

namespace binpick {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};

void write_png(const std::filesystem::path& path, int width, int height, int bit_depth, int color_type,
               const std::vector<png_bytep>& rows) {
  const std::filesystem::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(tmp.c_str(), "wb"));
  require_input(file != nullptr, path.string() + ": cannot write (folder missing or not writable)");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {  // libpng reports a short fwrite (a full disk) here
    png_destroy_write_struct(&png, &info);
    file.reset();
    std::filesystem::remove(tmp);
    throw std::runtime_error(path.string() + ": write failed (disk full or I/O error)");
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, width, height, bit_depth, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);  // our buffers are little-endian host order
  png_write_image(png, const_cast<png_bytepp>(rows.data()));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  // fclose flushes the stdio buffer: a full disk may only show here.
  const bool flushed = std::fflush(file.get()) == 0 && std::ferror(file.get()) == 0;
  const bool closed = std::fclose(file.release()) == 0;
  if (!flushed || !closed) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(path.string() + ": write failed (disk full or I/O error)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(path.string() + ": cannot rename temporary file: " + ec.message());
  }
}

}  // namespace

void write_png_rgb(const RgbImage& image, const std::filesystem::path& path) {
  std::vector<png_bytep> rows(image.height);
  for (int v = 0; v < image.height; ++v)
    rows[v] = const_cast<png_bytep>(&image.rgb[static_cast<std::size_t>(v) * image.width * 3]);
  write_png(path, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, rows);
}

void write_png_gray8(int width, int height, const std::vector<std::uint8_t>& pixels, const std::filesystem::path& path) {
  std::vector<png_bytep> rows(height);
  for (int v = 0; v < height; ++v) rows[v] = const_cast<png_bytep>(&pixels[static_cast<std::size_t>(v) * width]);
  write_png(path, width, height, 8, PNG_COLOR_TYPE_GRAY, rows);
}

void write_png_gray16(int width, int height, const std::vector<std::uint16_t>& pixels, const std::filesystem::path& path) {
  std::vector<png_bytep> rows(height);
  for (int v = 0; v < height; ++v)
    rows[v] = reinterpret_cast<png_bytep>(const_cast<std::uint16_t*>(&pixels[static_cast<std::size_t>(v) * width]));
  write_png(path, width, height, 16, PNG_COLOR_TYPE_GRAY, rows);
}

std::vector<std::uint16_t> read_png_gray16(const std::filesystem::path& path, int& width, int& height) {
  const std::string name = path.string();
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(name.c_str(), "rb"));
  require_input(file != nullptr, name + ": image file not found or not readable");
  unsigned char sig[8] = {};
  require_input(std::fread(sig, 1, 8, file.get()) == 8 && png_sig_cmp(sig, 0, 8) == 0, name + ": not a PNG file");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  std::vector<std::uint16_t> pixels;
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(name + ": corrupt or truncated PNG");
  }
  png_init_io(png, file.get());
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const int color = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (color != PNG_COLOR_TYPE_GRAY) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(name + ": depth PNG must be single-channel grayscale (8 or 16 bit)");
  }
  width = static_cast<int>(png_get_image_width(png, info));
  height = static_cast<int>(png_get_image_height(png, info));
  if (depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (depth == 16) png_set_swap(png);
  png_read_update_info(png, info);
  const std::size_t row_bytes = png_get_rowbytes(png, info);
  std::vector<unsigned char> buffer(row_bytes * height);
  rows.resize(height);
  for (int v = 0; v < height; ++v) rows[v] = &buffer[row_bytes * v];
  png_read_image(png, rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  pixels.resize(static_cast<std::size_t>(width) * height);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      pixels[static_cast<std::size_t>(v) * width + u] =
          depth == 16 ? reinterpret_cast<const std::uint16_t*>(rows[v])[u] : rows[v][u];
  return pixels;
}

void draw_line(RgbImage& image, double u0, double v0, double u1, double v1, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  const double len = std::max(std::abs(u1 - u0), std::abs(v1 - v0));
  const int steps = static_cast<int>(std::ceil(len)) + 1;
  if (!std::isfinite(len) || steps > 100000) return;
  for (int i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    image.set(static_cast<int>(std::lround(u0 + t * (u1 - u0))), static_cast<int>(std::lround(v0 + t * (v1 - v0))), r, g, b);
  }
}

}  // namespace binpick
