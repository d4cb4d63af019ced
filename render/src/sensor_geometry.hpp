// Private to render/: the sensor model's passes over one image row in float lanes (an SSE2 build of
// 4 lanes and an AVX2 build of 8, equal bit for bit; avx2_enabled() picks): the jitter, the
// geometry (where each ray lands, edge holes, emitter shadow, grazing ramp, specular) and the draws.
#pragma once

#include "noise_stream.hpp"

#include <cstdint>

namespace binpick::render_detail {

/// What the geometry pass reads; the effects' switches and constants come from SensorParams.
struct GeometryArgs {
  int width = 0, height = 0;
  const float* depth = nullptr;        ///< ideal z per pixel, NaN = none
  const float* normals = nullptr;      ///< ideal n_C per pixel, 3 floats each
  const std::uint8_t* edge = nullptr;  ///< 1 at depth jumps; null = no edge holes
  float cx = 0, cy = 0, inv_fx = 0, inv_fy = 0;
  bool jitter = false;
  float interp_jump = 0.01f;             ///< no plane extrapolation across a larger jump
  bool emitter_angle = false;            ///< compute the ray to the emitter (shadow, grazing, specular)
  float ex = 0, ey = 0, ez = 0;          ///< the emitter in C
  const float* emitter_depth = nullptr;  ///< the emitter's window depth (1 = nothing); null = nothing lit
  int emitter_width = 0, emitter_height = 0;
  float efx = 0, efy = 0, ecx = 0, ecy = 0, inv_efx = 0, inv_efy = 0;
  float shadow_tolerance = 0;
  bool shadow = false;  ///< the shadow test (needs emitter_depth)
  bool grazing = false;
  float cos2_start = 0, grazing_start = 0, grazing_end = 1;
  bool specular = false;
  float cos2_cone = 0;
  bool cos_c = false;  ///< write the camera incidence cosine (Nguyen model)
};

/// What the jitter and noise passes need besides the row's Philox words.
struct NoiseArgs {
  int width = 0;
  NoiseKey key;
  std::uint32_t first = 0;  ///< pixel index of the row's column 0
  float sigma_lateral = 0;  ///< jitter on when > 0
  bool axial = false;
  bool nguyen = false;
  float axial_k = 0;  ///< σ = axial_k·z² (triangulation)
  bool grazing = false;
  float outlier_bias = 0;
  bool quantization = false;
  float step = 0, inv_step = 0;
};

/// Sample positions of row v: su = u + σ·N, sv = v + σ·N from words w0, w1 (padding lanes get
/// su = width, outside the image); the same as pass 1 of every build.
void row_jitter(const NoiseArgs& a, int v, int padded_width, const std::uint32_t* w0, const std::uint32_t* w1, float* su,
                float* sv);
/// The draws on a row's geometry: grazing dropout (word w3 against keep), axial noise (word w2),
/// the outliers' bias (bias[u] in U(0.5, 1.5) or 0) and quantization; NaN where nothing returns.
void row_noise(const NoiseArgs& a, int padded_width, const float* z, const float* keep, const float* cos_c,
               const std::uint32_t* w2, const std::uint32_t* w3, const float* bias, float* out);
/// Widens bounds (xmin, xmax, ymin, ymax) by the emitter-plane coordinates (x/z, y/z, emitter
/// frame) of row z_row's points, for points in front of the emitter within |x|, |y| <= max_tan.
/// v_ray = (v - cy)/fy of the row; the emitter is at (ex, ey, ez) in C.
void row_emitter_bounds(const float* z_row, int width, float v_ray, float cx, float inv_fx, float ex, float ey, float ez,
                        float max_tan, float bounds[4]);
/// The 4-lane builds (for tests that compare them with the 8-lane ones).
void row_jitter_sse2(const NoiseArgs& a, int v, int padded_width, const std::uint32_t* w0, const std::uint32_t* w1, float* su,
                     float* sv);
void row_noise_sse2(const NoiseArgs& a, int padded_width, const float* z, const float* keep, const float* cos_c,
                    const std::uint32_t* w2, const std::uint32_t* w3, const float* bias, float* out);

/// One row: sample positions su, sv in, per pixel z (NaN when dropped), grazing survival
/// probability `keep` and (when asked) the camera incidence cosine out. Arrays hold
/// `padded_width` entries, a multiple of 8 (padding lanes are dropped: su = width).
void row_geometry(const GeometryArgs& a, int padded_width, const float* su, const float* sv, float* z, float* keep, float* cos_c);

}  // namespace binpick::render_detail
