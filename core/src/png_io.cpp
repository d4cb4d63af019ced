// libpng wrapped: 8-bit RGB and 16-bit gray, written atomically.
#include "binpick/core/png_io.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"

#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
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
  if (bit_depth == 16) {
    // Depth images: one filter (Sub) instead of trying all five per row, and zlib's fastest level:
    // a depth image is written every frame, so write time counts for more than a slightly larger file.
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_compression_level(png, 1);
  } else {
    png_set_compression_level(png, 3);
  }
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
  rename_into_place(tmp, path);
}

}  // namespace

void write_png_rgb(const RgbImage& image, const std::filesystem::path& path) {
  std::vector<png_bytep> rows(image.height);
  for (int v = 0; v < image.height; ++v)
    rows[v] = const_cast<png_bytep>(&image.rgb[static_cast<std::size_t>(v) * image.width * 3]);
  write_png(path, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, rows);
}

namespace {

/// Deflate (RFC 1951) of a byte stream given as runs, in one block with the fixed Huffman codes;
/// a run is one literal and distance-1 matches. Also keeps the stream's Adler-32 (RFC 1950).
class RunDeflater {
 public:
  void add(std::uint8_t value, std::size_t count) {
    if (count == 0) return;
    if (pending_ > 0 && value == value_) {
      pending_ += count;
      return;
    }
    flush_run();
    value_ = value;
    pending_ = count;
  }
  /// The zlib stream: header, the block, the Adler-32.
  std::string finish() {
    flush_run();
    put_code(0, 7);  // end of block (256)
    if (nbits_ > 0) out_.push_back(static_cast<char>(bitbuf_ & 0xFF));
    std::string z = "\x78\x01";
    z += out_;
    const std::uint32_t adler = (static_cast<std::uint32_t>(b_) << 16) | static_cast<std::uint32_t>(a_);
    for (int k = 3; k >= 0; --k) z.push_back(static_cast<char>((adler >> (8 * k)) & 0xFF));
    return z;
  }
  RunDeflater() { put_bits(1, 1), put_bits(1, 2); }  // BFINAL = 1, BTYPE = 01 (fixed codes)

 private:
  void put_bits(std::uint32_t value, int n) {  // LSB first
    bitbuf_ |= static_cast<std::uint64_t>(value) << nbits_;
    nbits_ += n;
    while (nbits_ >= 8) {
      out_.push_back(static_cast<char>(bitbuf_ & 0xFF));
      bitbuf_ >>= 8;
      nbits_ -= 8;
    }
  }
  void put_code(std::uint32_t code, int n) {  // Huffman codes go most significant bit first
    std::uint32_t r = 0;
    for (int k = 0; k < n; ++k) r |= ((code >> k) & 1U) << (n - 1 - k);
    put_bits(r, n);
  }
  void literal(std::uint8_t v) {
    if (v < 144) put_code(0x30U + v, 8);
    else put_code(0x190U + (v - 144U), 9);
  }
  void match(std::size_t length) {  // 3..258, distance 1
    static constexpr int kBase[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                      31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
    static constexpr int kExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    int i = 28;
    while (kBase[i] > static_cast<int>(length)) --i;
    const std::uint32_t symbol = 257U + static_cast<std::uint32_t>(i);
    if (symbol < 280) put_code(symbol - 256U, 7);
    else put_code(0xC0U + (symbol - 280U), 8);
    if (kExtra[i] > 0) put_bits(static_cast<std::uint32_t>(length) - static_cast<std::uint32_t>(kBase[i]), kExtra[i]);
    put_code(0, 5);  // distance code 0: distance 1
  }
  void flush_run() {
    if (pending_ == 0) return;
    // Adler-32 over n bytes of value v: B += n A + v n (n + 1) / 2, A += n v (mod 65521).
    constexpr std::uint64_t kMod = 65521;
    const std::uint64_t n = pending_, v = value_;
    b_ = (b_ + (n % kMod) * a_ + v * ((n * (n + 1) / 2) % kMod)) % kMod;
    a_ = (a_ + (n % kMod) * v) % kMod;
    std::size_t left = pending_;
    if (last_ != static_cast<int>(value_)) {
      literal(value_);
      --left;
    }
    while (left >= 3) {
      const std::size_t m = std::min<std::size_t>(left, 258);
      match(m);
      left -= m;
    }
    for (; left > 0; --left) literal(value_);
    last_ = value_;
    pending_ = 0;
  }

  std::string out_;
  std::uint64_t bitbuf_ = 0;
  int nbits_ = 0;
  std::uint8_t value_ = 0;
  std::size_t pending_ = 0;
  int last_ = -1;  // the last byte written, -1 before the first
  std::uint64_t a_ = 1, b_ = 0;
};

void put_chunk(std::string& png, const char* type, const std::string& data) {
  const std::uint32_t n = static_cast<std::uint32_t>(data.size());
  for (int k = 3; k >= 0; --k) png.push_back(static_cast<char>((n >> (8 * k)) & 0xFF));
  const std::string body = std::string(type, 4) + data;
  png += body;
  const auto crc = static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
  for (int k = 3; k >= 0; --k) png.push_back(static_cast<char>((crc >> (8 * k)) & 0xFF));
}

std::string be32(std::uint32_t v) {
  std::string s;
  for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  return s;
}

}  // namespace

std::string encode_png_gray8_window(int width, int height, int x, int y, int w, int h, const std::vector<std::uint8_t>& window) {
  require_input(width > 0 && height > 0 && x >= 0 && y >= 0 && w >= 0 && h >= 0 && x + w <= width && y + h <= height &&
                    window.size() == static_cast<std::size_t>(w) * static_cast<std::size_t>(h),
                "PNG: the window (" + std::to_string(x) + ", " + std::to_string(y) + ", " + std::to_string(w) + ", " +
                    std::to_string(h) + ") does not fit a " + std::to_string(width) + "x" + std::to_string(height) + " image");
  const std::size_t row = static_cast<std::size_t>(width) + 1;  // a filter byte (0, none), then the pixels
  RunDeflater z;
  z.add(0, row * static_cast<std::size_t>(y));
  for (int v = 0; v < h; ++v) {
    z.add(0, 1 + static_cast<std::size_t>(x));
    const std::uint8_t* in = &window[static_cast<std::size_t>(v) * static_cast<std::size_t>(w)];
    for (int u = 0; u < w;) {
      int e = u + 1;
      while (e < w && in[e] == in[u]) ++e;
      z.add(in[u], static_cast<std::size_t>(e - u));
      u = e;
    }
    z.add(0, static_cast<std::size_t>(width - x - w));
  }
  z.add(0, row * static_cast<std::size_t>(height - y - h));
  std::string png = "\x89PNG\r\n\x1a\n";
  put_chunk(png, "IHDR", be32(static_cast<std::uint32_t>(width)) + be32(static_cast<std::uint32_t>(height)) + std::string("\x08\x00\x00\x00\x00", 5));
  put_chunk(png, "IDAT", z.finish());
  put_chunk(png, "IEND", "");
  return png;
}

void write_png_gray8_window(int width, int height, int x, int y, int w, int h, const std::vector<std::uint8_t>& window,
                            const std::filesystem::path& path) {
  const std::string png = encode_png_gray8_window(width, height, x, y, w, h, window);
  write_atomically(path, [&](std::ostream& os) { os.write(png.data(), static_cast<std::streamsize>(png.size())); });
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
