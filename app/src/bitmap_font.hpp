// A 5×7 bitmap font (with two rows of descenders) for the labels, legends and axes of the PNGs the
// CLI writes (overlays, Hough projections): printable ASCII, drawn without a font library.
#pragma once

#include "binpick/core/png_io.hpp"

#include <cstdint>
#include <string_view>

namespace binpick::app {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 9;   ///< 7 rows above the baseline, 2 below (g, j, p, q, y, comma)
inline constexpr int kGlyphAdvance = 6;  ///< glyph plus one column of spacing

/// Width in pixels of `text` drawn at `scale` (no trailing spacing).
int text_width(std::string_view text, int scale = 1);

/// Draws `text` left to right with its top-left corner at (x, y); each font pixel is a
/// scale × scale square. Characters outside printable ASCII draw as '?'. Clipped to the image.
void draw_text(RgbImage& image, int x, int y, std::string_view text, Rgb colour, int scale = 1);

/// The same turned a quarter counter-clockwise (reading bottom to top), for vertical axis labels:
/// (x, y) is the top-left corner of the turned text's box, which is 9·scale wide.
void draw_text_up(RgbImage& image, int x, int y, std::string_view text, Rgb colour, int scale = 1);

/// A filled rectangle [x0, x1) × [y0, y1), clipped.
void fill_rect(RgbImage& image, int x0, int y0, int x1, int y1, Rgb colour);

}  // namespace binpick::app
