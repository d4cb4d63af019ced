// Private to render/: the triangulation sensor model as a pure function of the ideal frame, the
// emitter's depth pass and the parameters (DESIGN.md §4). No GL here, so it is plain CPU code.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/rng.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/render/range_finder.hpp"

#include <optional>
#include <vector>

namespace binpick::render_detail {

/// The emitter's view: a pinhole at e_C with the camera's orientation, and its z-buffer's window
/// depth per pixel (1 = nothing, i.e. not lit; emitter-frame z = z_from_window_depth).
struct EmitterView {
  CameraIntrinsics K;
  std::vector<float> depth;
};

/// Intrinsics for the emitter pass that cover every valid point of `ideal` (as seen from the
/// emitter at e_C) at about the camera's angular resolution, shrunk to fit `max_size` (and 2048)
/// pixels. The emitter's field is +-76° from its axis: points beyond it are not lit.
/// Empty when no valid point lies in front of the emitter.
std::optional<CameraIntrinsics> emitter_intrinsics_covering(const Frame& ideal, const CameraIntrinsics& K,
                                                            const Eigen::Vector3d& e_C, int max_size);

/// Applies the effects enabled in `params`. `emitter` is required when params.shadow is set.
DepthImage apply_sensor_model(const Frame& ideal, const CameraIntrinsics& K, const SensorParams& params,
                              const EmitterView* emitter, Rng& rng);
/// The same into `out`, reusing its storage.
void apply_sensor_model(const Frame& ideal, const CameraIntrinsics& K, const SensorParams& params, const EmitterView* emitter,
                        Rng& rng, DepthImage& out);

}  // namespace binpick::render_detail
