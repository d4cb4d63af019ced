// The range finder: offscreen OpenGL rendering (Mesa's llvmpipe through OSMesa or EGL) of the bin and
// its objects into ideal z-depth, label and normal images, and the triangulation sensor model on top (DESIGN.md §4).
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/geometry.hpp"
#include "binpick/core/mesh.hpp"
#include "binpick/core/rng.hpp"
#include "binpick/core/scene.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace binpick {

/// The OpenGL back end a RangeFinder renders with; both give Mesa's llvmpipe here and the same
/// images. OSMesa is the default; EGL (surfaceless platform) is for Mesa builds without OSMesa.
enum class RenderBackend { kOsMesa, kEgl };
const char* to_string(RenderBackend backend);
/// Whether this build has the back end (OSMesa is optional at build time; EGL is always there).
bool render_backend_available(RenderBackend backend);
/// "osmesa" or "egl"; null or empty = OSMesa when the build has it, else EGL.
/// @throws InputError naming BINPICK_RENDER_BACKEND for another value or a back end the build lacks.
RenderBackend parse_render_backend(const char* value);
/// The back end the environment variable BINPICK_RENDER_BACKEND selects (see parse_render_backend).
RenderBackend render_backend_from_environment();

/// One object to draw: a mesh registered with RangeFinder::add_mesh, its label (k+1 for object k;
/// labels should be unique per frame for visibility counts) and its pose in the world.
struct RenderInstance {
  int mesh = 0;
  int label = 1;
  Pose X_WO = Pose::Identity();
};

/// What an ideal sensor sees from one camera pose.
struct Frame {
  DepthImage depth;                        ///< exact z-depth (m), NaN = nothing seen / inside a solid
  LabelImage label;                        ///< 0 = bin or nothing; otherwise the instance label
  std::vector<Eigen::Vector3f> normals_C;  ///< unit outward normal per pixel in C; zero where depth is NaN
};

/// Ground-truth visibility of one instance.
struct Visibility {
  int label = 0;
  std::size_t visible_pixels = 0;     ///< pixels with this label in the full scene render
  std::size_t unoccluded_pixels = 0;  ///< pixels it covers when rendered alone (no bin, no other object)
  double fraction = 0.0;              ///< visible / unoccluded (0 when unoccluded is 0)
};

/// An instance rendered alone (no bin, no other object), clipped to the image: the pixels of a
/// window that it covers. Its pixel count is what Visibility::unoccluded_pixels counts.
struct Silhouette {
  int x = 0, y = 0, width = 0, height = 0;  ///< the window, in image pixels
  std::vector<std::uint8_t> covered;        ///< row-major over the window: 1 = covered, else 0
  /// Whether image pixel (u, v) is covered (false outside the window).
  [[nodiscard]] bool at(int u, int v) const {
    return u >= x && v >= y && u < x + width && v < y + height &&
           covered[static_cast<std::size_t>(v - y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u - x)] != 0;
  }
};

/// Bin floor and four walls (outward triangles, world frame): the floor's top face is z = 0, the
/// walls stand around `inner_size` with `wall_thickness`. Throws InputError on non-positive sizes.
TriangleMesh make_bin_mesh(const BinParams& bin);

/// Owns one GL context with the meshes uploaded once (GPU buffers); per frame only poses change.
/// Not thread-safe: use each RangeFinder from one thread (its context stays bound to the thread
/// that used it last until another RangeFinder is used there).
///
/// Defined behaviour for degenerate views: surfaces nearer than 1 cm or farther than 100 m are not seen;
/// a pixel whose nearest surface is seen from behind (the camera is inside a solid) gets NaN depth,
/// a zero normal and the label of that solid; an empty scene gives an all-NaN image.
class RangeFinder {
 public:
  /// @throws InputError on invalid intrinsics (sizes, focal lengths, principal point) or bin sizes.
  /// @throws std::runtime_error when the back end cannot create an OpenGL 3.3 core context.
  RangeFinder(const CameraIntrinsics& intrinsics, const BinParams& bin,
              RenderBackend backend = render_backend_from_environment());
  ~RangeFinder();
  RangeFinder(const RangeFinder&) = delete;
  RangeFinder& operator=(const RangeFinder&) = delete;
  RangeFinder(RangeFinder&&) noexcept;
  RangeFinder& operator=(RangeFinder&&) noexcept;

  /// Uploads a mesh (object frame, metres) once; returns its index for RenderInstance::mesh.
  /// @throws InputError when the mesh has no triangles, bad indices or non-finite vertices.
  int add_mesh(const TriangleMesh& mesh);
  [[nodiscard]] int mesh_count() const;
  [[nodiscard]] const CameraIntrinsics& intrinsics() const;
  [[nodiscard]] RenderBackend backend() const;

  /// Whether the bin is drawn (label 0). On by default.
  void set_draw_bin(bool draw);

  /// Ideal render from X_WC. @throws InputError on an unknown mesh index, a label outside
  /// 0..65535 or an invalid pose.
  [[nodiscard]] Frame render(const std::vector<RenderInstance>& instances, const Pose& X_WC) const;
  /// The same into `out`, reusing its storage (no page faults for fresh buffers in a loop).
  void render(const std::vector<RenderInstance>& instances, const Pose& X_WC, Frame& out) const;

  /// The sensor model applied to an ideal frame rendered from X_WC with the same instances
  /// (the emitter pass re-renders them). Per pixel, in this order, each only when switched on:
  /// - lateral: the sample point moves by N(0, sigma_lateral_px²) px on each axis; its depth is that
  ///   of the nearest pixel's face plane at the sample point (exact on every face), the nearest
  ///   pixel's own depth where that plane would move it by more than edge_jump (or 1 cm);
  /// - edge holes: dropped when a 4-neighbour of the ideal depth differs by > edge_jump (both sides);
  /// - shadow: the emitter is a pinhole at emitter_offset_C with the camera's orientation and a
  ///   +-76° field; a point is dropped unless the emitter's z-buffer at its projection is within
  ///   shadow_tolerance of the point's surface plane, or when its face looks away from the emitter;
  /// - grazing: drop probability p(θ) = clamp((θ - grazing_start) / (grazing_end - grazing_start), 0, 1)
  ///   for the incidence angles at camera and emitter independently, keep = (1 - p_c)(1 - p_e);
  /// - specular: dropped when the mirror of the emitter ray about the normal is within specular_cone
  ///   of the direction to the camera (every surface);
  /// - axial: z += N(0, σ²) with σ = z²·sigma_disparity/(fx·|emitter_offset_C|), or with nguyen_model
  ///   σ = 0.0012 + 0.0019 (z - 0.4)² + 0.0001/√z · θ²/(π/2 - θ)² (θ = incidence at the camera);
  /// - outliers (whenever outlier_rate > 0, with or without specular): each pixel independently with
  ///   probability outlier_rate gets + outlier_bias·U(0.5, 1.5);
  /// - quantization: z rounded to a multiple of quantization_step.
  /// Deterministic: one 64-bit draw from `rng` keys every draw, each a function of (key, pixel) or
  /// (key, row) (Philox4x32-10 counters), so the image does not depend on the order pixels are done in.
  /// The geometry is computed in single precision.
  /// @throws InputError on out-of-range sensor parameters (message names the key).
  [[nodiscard]] DepthImage sense(const Frame& ideal, const std::vector<RenderInstance>& instances, const Pose& X_WC,
                                 const SensorParams& params, Rng& rng) const;
  /// The same into `out`, reusing its storage.
  void sense(const Frame& ideal, const std::vector<RenderInstance>& instances, const Pose& X_WC, const SensorParams& params,
             Rng& rng, DepthImage& out) const;

  /// Visible pixel count and fraction per instance (same order as `instances`); an instance with
  /// label 0 shares its visible count with the bin.
  [[nodiscard]] std::vector<Visibility> visibility(const std::vector<RenderInstance>& instances, const Pose& X_WC) const;
  /// The same, reusing an ideal frame already rendered from X_WC.
  [[nodiscard]] std::vector<Visibility> visibility(const Frame& ideal, const std::vector<RenderInstance>& instances,
                                                   const Pose& X_WC) const;
  /// Each instance's silhouette rendered alone from X_WC (same order as `instances`).
  /// @throws InputError on an unknown mesh index or an invalid pose.
  [[nodiscard]] std::vector<Silhouette> silhouettes(const std::vector<RenderInstance>& instances, const Pose& X_WC) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Throws InputError naming the key when a sensor parameter is out of range.
void validate_sensor_params(const SensorParams& params);

}  // namespace binpick
