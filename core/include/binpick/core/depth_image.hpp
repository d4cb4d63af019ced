// Organized depth images (float metres of z-depth, NaN = no return) and label images, with their
// on-disk forms: 16-bit PNG + camera JSON (BOP depth_scale convention), PLY clouds, colour maps.
#pragma once

#include "binpick/core/camera.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <utility>
#include <vector>

namespace binpick {

/// Row-major organized depth image. Invariant: depth.size() == width * height.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;  ///< z-depth in metres, NaN where the sensor gave no return

  DepthImage() = default;
  DepthImage(int w, int h)
      : width(w), height(h), depth(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::quiet_NaN()) {}
  [[nodiscard]] float at(int u, int v) const { return depth[static_cast<std::size_t>(v) * width + u]; }
  float& at(int u, int v) { return depth[static_cast<std::size_t>(v) * width + u]; }
  [[nodiscard]] bool valid(int u, int v) const { return std::isfinite(at(u, v)); }
  [[nodiscard]] std::size_t valid_count() const;
  /// Nearest and farthest valid depth; {+inf, -inf} when no pixel is valid.
  [[nodiscard]] std::pair<float, float> finite_range() const;
};

/// Per-pixel object id: 0 = background/bin, k+1 = object k. Same layout as DepthImage.
struct LabelImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> label;
  LabelImage() = default;
  LabelImage(int w, int h) : width(w), height(h), label(static_cast<std::size_t>(w) * h, 0) {}
  [[nodiscard]] std::uint16_t at(int u, int v) const { return label[static_cast<std::size_t>(v) * width + u]; }
};

/// Writes depth as a 16-bit PNG: value = round(depth_mm / depth_scale), 0 = no return.
/// Throws InputError when a depth does not fit in 16 bits at this scale.
void write_depth_png(const DepthImage& image, const std::filesystem::path& path, double depth_scale_mm = 0.1);
/// Reads a 16-bit PNG depth image; 0 becomes NaN. Throws InputError naming the file.
DepthImage read_depth_png(const std::filesystem::path& path, double depth_scale_mm);

/// Camera JSON: {"fx","fy","cx","cy","width","height","depth_scale"} and optionally
/// "X_WC": 4x4 row-major (16 numbers). Unknown keys are errors.
void write_camera_json(const Camera& camera, double depth_scale_mm, const std::filesystem::path& path);
struct CameraFile {
  Camera camera;
  double depth_scale_mm = 1.0;
};
CameraFile read_camera_json(const std::filesystem::path& path);

/// Reads depth PNG + camera JSON and checks that the sizes agree.
DepthImage read_depth_with_camera(const std::filesystem::path& depth_png, const CameraFile& camera);

/// ASCII PLY of the valid pixels back-projected into the camera frame (or world when to_world).
void write_ply(const DepthImage& image, const Camera& camera, const std::filesystem::path& path, bool to_world = false);
/// Reads an organized or unorganized PLY (x y z vertex properties). Points in camera frame are
/// projected into an organized image with `camera` (points behind the camera are dropped).
DepthImage read_ply_as_depth(const std::filesystem::path& path, const Camera& camera);

/// Colour-mapped depth PNG for people (near = warm, far = cool; no return = black).
void write_depth_colormap_png(const DepthImage& image, const std::filesystem::path& path);
/// Label PNG, 16-bit.
void write_label_png(const LabelImage& image, const std::filesystem::path& path);

}  // namespace binpick
