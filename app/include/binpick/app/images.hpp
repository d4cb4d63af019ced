// Pictures for people: depth overlays with environment boxes (white = detected, gray = possible,
// as the paper's Figs. 8, 9, 16) and the orientation Hough space (Fig. 6 analogue), each with
// its legend drawn in (bitmap_font.hpp).
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/pick_plan.hpp"
#include "binpick/core/png_io.hpp"
#include "binpick/recognition/recognize.hpp"

#include <filesystem>
#include <vector>

namespace binpick::app {

/// Depth as a gray image (near = bright), no return = dark blue.
RgbImage depth_to_gray(const DepthImage& depth);
/// Draws the 12 edges of a world box projected through the camera.
void draw_box(RgbImage& image, const Camera& camera, const OrientedBox& box_W, std::uint8_t r, std::uint8_t g, std::uint8_t b);
/// Depth with the environment boxes: reliable white, uncertain gray, known green, bin walls blue;
/// the chosen target (plan.target, if found) in orange; the scene features tinted. A strip below
/// the image is the legend (colours, counts).
void write_overlay_png(const std::filesystem::path& path, const DepthImage& depth, const Camera& camera, const Environment& env,
                       const recognition::RecognitionResult& result, const PickPlan* plan);
/// Three projections of the orientation Hough space (rx-ry, rx-rz, ry-rz), with titled and
/// labelled axes: each occupied cell a square whose side grows with its votes; high peaks red,
/// the other cells gray; a legend strip below.
void write_hough_png(const std::filesystem::path& path, const std::vector<recognition::HoughCell>& cells, int model = -1);

}  // namespace binpick::app
