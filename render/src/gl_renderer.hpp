// Private to render/: the OSMesa context, the shader program, the meshes on the GPU and the two
// passes (camera: normal + z + label; emitter: z only). No GL type leaks out of this header.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/geometry.hpp"
#include "binpick/core/mesh.hpp"

#include <memory>
#include <vector>

namespace binpick::render_detail {

struct DrawItem {
  int mesh = 0;
  float label = 0.0f;
  Pose X_WO = Pose::Identity();
};

/// Raw output of one pass, bottom-up GL rows already mapped to image rows (see projection()).
struct RawPass {
  int width = 0;
  int height = 0;
  /// 4 floats per pixel: n_C.xyz and z. z = 0: nothing drawn; z < 0: a back face is nearest.
  std::vector<float> normal_z;
  std::vector<float> label;  ///< 1 float per pixel
};

/// Pixels [x, x + width) x [y, y + height) of the image.
struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
};

class GlRenderer {
 public:
  /// Creates the OSMesa context. @throws std::runtime_error when OSMesa or the GL setup fails.
  GlRenderer(int width, int height);
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  /// Uploads once; the mesh must already be validated.
  int upload(const TriangleMesh& mesh);
  [[nodiscard]] int mesh_count() const;

  /// Renders `items` seen from X_WC through K over the whole image and reads back normal + z and label.
  void draw(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, RawPass& out);

  /// Depth only: camera-frame z per pixel of `region` (0 = nothing drawn), from the z-buffer; no
  /// colour is shaded or read, so front and back faces are not told apart.
  void draw_depth(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, const PixelRect& region,
                  std::vector<float>& z);

  /// Largest framebuffer side the context supports.
  [[nodiscard]] int max_size() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

/// Near and far clip distances (m). Surfaces nearer than kNear to the camera are not seen.
inline constexpr double kNear = 0.01;
inline constexpr double kFar = 100.0;

}  // namespace binpick::render_detail
