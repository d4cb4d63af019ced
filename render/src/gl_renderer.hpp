// Private to render/: the shader programs, the meshes on the GPU and the passes (camera: which
// triangle each pixel sees; emitter and lone objects: z only). No GL type leaks out of this header.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/geometry.hpp"
#include "binpick/core/mesh.hpp"
#include "binpick/render/range_finder.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

namespace binpick::render_detail {

struct DrawItem {
  int mesh = 0;
  int label = 0;
  Pose X_WO = Pose::Identity();
};

/// Which triangle each pixel sees, image rows top-down (see projection()).
struct IdPass {
  int width = 0;
  int height = 0;
  /// Per pixel: 0 = nothing drawn; otherwise first_id[k] + t for triangle t of item k.
  std::vector<std::uint32_t> id;
  std::vector<std::uint32_t> first_id;  ///< per item, then one past the last id
};

/// Pixels [x, x + width) x [y, y + height) of the image.
struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
};

class GlRenderer {
 public:
  /// Creates the context. @throws std::runtime_error when the back end or the GL setup fails.
  GlRenderer(int width, int height, RenderBackend backend);
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  /// Uploads once; the mesh must already be validated. Degenerate triangles are left out.
  int upload(const TriangleMesh& mesh);
  [[nodiscard]] int mesh_count() const;
  /// Per triangle as the GPU numbers them: the plane n·p = w (unit outward n, object frame) as (n, w).
  [[nodiscard]] const std::vector<Eigen::Vector4d>& planes_O(int mesh) const;

  /// Renders `items` seen from X_WC through K over the whole image and reads back triangle ids.
  void draw_ids(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, IdPass& out);

  /// Depth only: the z-buffer's window depth d per pixel of `region` (1 = nothing drawn; camera z
  /// is z_from_window_depth(d)); no colour is shaded or read, so front and back faces are not told apart.
  void draw_depth(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, const PixelRect& region,
                  std::vector<float>& depth);

  /// Largest framebuffer side the context supports.
  [[nodiscard]] int max_size() const;
  [[nodiscard]] RenderBackend backend() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

/// Near and far clip distances (m). Surfaces nearer than kNear to the camera are not seen.
inline constexpr double kNear = 0.01;
inline constexpr double kFar = 100.0;

/// Camera z of window depth d < 1: d = (f/(f - n))(1 - n/z), so z = n / (1 - d (f - n)/f). With the
/// 32-bit float z-buffer the error is ~z²·6e-8/n, 6 µm at 1 m.
inline float z_from_window_depth(float d) {
  return static_cast<float>(kNear) / (1.0f - d * static_cast<float>((kFar - kNear) / kFar));
}

}  // namespace binpick::render_detail
