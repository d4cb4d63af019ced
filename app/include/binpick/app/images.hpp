// Pictures for people: depth overlays with environment boxes (white = detected, gray = possible,
// as the paper's Figs. 8, 9, 16) and the orientation Hough space (Fig. 6 analogue).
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
/// Depth with the environment boxes: reliable white, uncertain gray, known green; the chosen
/// target (plan.target, if found) in orange; the scene features' outlines in faint colours.
void write_overlay_png(const std::filesystem::path& path, const DepthImage& depth, const Camera& camera, const Environment& env,
                       const recognition::RecognitionResult& result, const PickPlan* plan);
/// Three projections of the orientation Hough space (rx-ry, rx-rz, ry-rz): each occupied cell a
/// square whose side grows with its votes; high peaks red, low peaks gray.
void write_hough_png(const std::filesystem::path& path, const std::vector<recognition::HoughCell>& cells, int model = -1);

}  // namespace binpick::app
