// The sensor model. Every random draw is keyed by (frame key, pixel) (noise_stream.hpp), so a pixel's
// noise does not depend on which other pixels are drawn or in which order. Angles are compared
// through cosines where possible; the grazing ramp's angle comes from a polynomial arccosine.
#include "sensor_model.hpp"

#include "binpick/core/error.hpp"
#include "gl_renderer.hpp"
#include "noise_stream.hpp"
#include "sensor_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace binpick {

namespace {

void require_range(double value, double lo, double hi, const char* key) {
  require_input(std::isfinite(value) && value >= lo && value <= hi, std::string("sensor.") + key + ": expected a value in [" +
                                                                        std::to_string(lo) + ", " + std::to_string(hi) +
                                                                        "], got " + std::to_string(value));
}

}  // namespace

void validate_sensor_params(const SensorParams& p) {
  require_input(p.emitter_offset_C.allFinite(), "sensor.emitter_offset_C: expected finite coordinates");
  const double b = p.emitter_offset_C.norm();
  require_input(b <= 10.0, "sensor.emitter_offset_C: baseline above 10 m, got " + std::to_string(b));
  if (p.shadow) {
    require_range(p.shadow_tolerance, 0.0, 1.0, "shadow_tolerance");
  }
  if (p.grazing_dropout) {
    require_range(p.grazing_start, 0.0, M_PI / 2, "grazing_start");
    require_range(p.grazing_end, 0.0, M_PI / 2, "grazing_end");
    require_input(p.grazing_end > p.grazing_start, "sensor.grazing_end: expected grazing_end > grazing_start, got " +
                                                       std::to_string(p.grazing_end) + " <= " + std::to_string(p.grazing_start));
  }
  if (p.axial_noise) {
    require_range(p.sigma_disparity, 0.0, 100.0, "sigma_disparity");
    require_input(p.nguyen_model || b > 0.0,
                  "sensor.emitter_offset_C: triangulation noise needs a non-zero baseline (or nguyen_model)");
  }
  if (p.lateral_noise) require_range(p.sigma_lateral_px, 0.0, 10.0, "sigma_lateral_px");
  if (p.quantization) {
    require_input(std::isfinite(p.quantization_step) && p.quantization_step > 0.0 && p.quantization_step <= 1.0,
                  "sensor.quantization_step: expected a value in (0, 1] m, got " + std::to_string(p.quantization_step));
  }
  if (p.edge_holes) {
    require_input(std::isfinite(p.edge_jump) && p.edge_jump > 0.0,
                  "sensor.edge_jump: expected a positive value (m), got " + std::to_string(p.edge_jump));
  }
  if (p.specular) require_range(p.specular_cone, 0.0, M_PI / 2, "specular_cone");
  require_range(p.outlier_rate, 0.0, 1.0, "outlier_rate");
  require_range(p.outlier_bias, 0.0, 1.0, "outlier_bias");
}

namespace render_detail {
namespace {

/// Per-row values handed from one pass of the sensor loop to the next, padded to whole lanes.
struct RowBuffers {
  std::vector<std::uint32_t> w0, w1, w2, w3;  // the pixels' Philox words: jitter u, jitter v, axial, grazing
  std::vector<float> su, sv, z, keep, cos_c, bias, out;
  int padded = 0;
  void resize(int w) {
    padded = (w + 7) / 8 * 8;
    for (auto* b : {&w0, &w1, &w2, &w3}) b->resize(static_cast<std::size_t>(padded));
    for (auto* b : {&su, &sv, &z, &keep, &cos_c, &bias, &out}) b->resize(static_cast<std::size_t>(padded));
  }
};

/// Pixels with a 4-neighbour more than `jump` away in depth (both sides of every jump), as 0/1; the
/// difference is taken in single precision, like the depths. NaN compares false, so pixels without
/// depth mark nothing. Branch-free loops over raw pointers: byte stores through a vector's own
/// pointer could alias it, and the loops would not vectorize.
void mark_edges(const DepthImage& d, double jump, std::vector<std::uint8_t>& edge) {
  const int W = d.width, H = d.height;
  edge.resize(static_cast<std::size_t>(W) * H);
  // The largest float <= jump: for a float x, x > j exactly when x > jump.
  float j = static_cast<float>(jump);
  if (static_cast<double>(j) > jump) j = std::nextafter(j, 0.0f);
  thread_local std::vector<std::uint8_t> right_buf, down_buf, down_above_buf;  // jump to the right / below a pixel
  right_buf.assign(static_cast<std::size_t>(W) + 1, 0);                        // right[u + 1] is pixel u's
  down_buf.assign(static_cast<std::size_t>(W), 0);
  down_above_buf.assign(static_cast<std::size_t>(W), 0);
  std::uint8_t* __restrict right = right_buf.data();
  std::uint8_t* __restrict down = down_buf.data();
  std::uint8_t* __restrict down_above = down_above_buf.data();
  const float* __restrict z = d.depth.data();
  std::uint8_t* __restrict edges = edge.data();
  for (int v = 0; v < H; ++v) {
    const float* __restrict row = z + static_cast<std::size_t>(v) * W;
    for (int u = 0; u + 1 < W; ++u) right[u + 1] = std::abs(row[u] - row[u + 1]) > j ? 1 : 0;
    if (v + 1 < H) {
      const float* __restrict below = row + W;
      for (int u = 0; u < W; ++u) down[u] = std::abs(row[u] - below[u]) > j ? 1 : 0;
    } else {
      std::fill(down, down + W, std::uint8_t{0});
    }
    std::uint8_t* __restrict e = edges + static_cast<std::size_t>(v) * W;
    // right[u] is the jump between u - 1 and u (0 for u = 0), right[u + 1] the one between u and u + 1.
    right[W] = 0;
    for (int u = 0; u < W; ++u) e[u] = right[u] | right[u + 1] | down[u] | down_above[u];
    std::swap(down, down_above);
  }
}

}  // namespace

std::optional<CameraIntrinsics> emitter_intrinsics_covering(const Frame& ideal, const CameraIntrinsics& K,
                                                            const Eigen::Vector3d& e_C, int max_size) {
  // The projector's field of view is limited to +-76° (tan = 4): a point nearly beside the emitter
  // would otherwise force a huge, coarse emitter image for everything else.
  constexpr double kMaxTan = 4.0;
  const float inf = std::numeric_limits<float>::infinity();
  float bounds[4] = {inf, -inf, inf, -inf};
  const DepthImage& d = ideal.depth;
  for (int v = 0; v < d.height; ++v)
    row_emitter_bounds(d.depth.data() + static_cast<std::size_t>(v) * d.width, d.width, static_cast<float>((v - K.cy) / K.fy),
                       static_cast<float>(K.cx), static_cast<float>(1.0 / K.fx), static_cast<float>(e_C.x()),
                       static_cast<float>(e_C.y()), static_cast<float>(e_C.z()), static_cast<float>(kMaxTan), bounds);
  const double xmin = bounds[0], xmax = bounds[1], ymin = bounds[2], ymax = bounds[3];
  if (!(xmin <= xmax)) return std::nullopt;
  // Lateral jitter can move a sample a few pixels: keep a margin.
  constexpr double kMarginPx = 8.0;
  const int limit = std::min(max_size, 2048);  // <= 100 MB of emitter buffers
  double scale = 1.0;
  const double need_w = (xmax - xmin) * K.fx + 2 * kMarginPx + 1, need_h = (ymax - ymin) * K.fy + 2 * kMarginPx + 1;
  scale = std::min({1.0, (limit - 1) / need_w, (limit - 1) / need_h});
  CameraIntrinsics E;
  E.fx = K.fx * scale;
  E.fy = K.fy * scale;
  E.width = std::clamp(static_cast<int>(std::ceil((xmax - xmin) * E.fx + 2 * kMarginPx + 1)), 1, limit);
  E.height = std::clamp(static_cast<int>(std::ceil((ymax - ymin) * E.fy + 2 * kMarginPx + 1)), 1, limit);
  E.cx = -xmin * E.fx + kMarginPx;
  E.cy = -ymin * E.fy + kMarginPx;
  return E;
}

DepthImage apply_sensor_model(const Frame& ideal, const CameraIntrinsics& K, const SensorParams& params,
                              const EmitterView* emitter, Rng& rng) {
  DepthImage out;
  apply_sensor_model(ideal, K, params, emitter, rng, out);
  return out;
}

void apply_sensor_model(const Frame& ideal, const CameraIntrinsics& K, const SensorParams& params, const EmitterView* emitter,
                        Rng& rng, DepthImage& out) {
  const DepthImage& d = ideal.depth;
  const int W = d.width, H = d.height;
  const std::size_t n_px = static_cast<std::size_t>(W) * H;
  out.width = W;
  out.height = H;
  out.depth.resize(n_px);  // every row is written below
  // One draw of the caller's generator keys every draw of the image.
  const std::uint64_t seed = rng();
  const NoiseKey key{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
  const double inv_fx = 1.0 / K.fx, inv_fy = 1.0 / K.fy;
  const double axial_k =
      params.axial_noise && !params.nguyen_model ? params.sigma_disparity / (K.fx * params.emitter_offset_C.norm()) : 0.0;
  const double inv_step = params.quantization ? 1.0 / params.quantization_step : 0.0;
  const bool outliers = params.outlier_rate > 0.0;  // independent of `specular` (kinect-like uses it alone)
  const bool jitter = params.lateral_noise && params.sigma_lateral_px > 0.0;
  const bool pixel_draws = jitter || params.axial_noise || params.grazing_dropout;

  thread_local std::vector<std::uint8_t> edge;
  if (params.edge_holes) mark_edges(d, params.edge_jump, edge);

  GeometryArgs g;
  g.width = W;
  g.height = H;
  g.depth = d.depth.data();
  g.normals = ideal.normals_C.empty() ? nullptr : ideal.normals_C.front().data();
  g.edge = params.edge_holes ? edge.data() : nullptr;
  g.cx = static_cast<float>(K.cx);
  g.cy = static_cast<float>(K.cy);
  g.inv_fx = static_cast<float>(inv_fx);
  g.inv_fy = static_cast<float>(inv_fy);
  g.jitter = jitter;
  // Any depth jump beyond this is a different surface: never extrapolate across it.
  g.interp_jump = static_cast<float>(params.edge_holes ? params.edge_jump : 0.01);
  g.emitter_angle = params.grazing_dropout || params.specular || params.shadow;
  g.ex = static_cast<float>(params.emitter_offset_C.x());
  g.ey = static_cast<float>(params.emitter_offset_C.y());
  g.ez = static_cast<float>(params.emitter_offset_C.z());
  g.shadow = params.shadow;
  if (params.shadow && emitter != nullptr) {
    const CameraIntrinsics& E = emitter->K;
    g.emitter_depth = emitter->depth.data();
    g.emitter_width = E.width;
    g.emitter_height = E.height;
    g.efx = static_cast<float>(E.fx);
    g.efy = static_cast<float>(E.fy);
    g.ecx = static_cast<float>(E.cx);
    g.ecy = static_cast<float>(E.cy);
    g.inv_efx = static_cast<float>(1.0 / E.fx);
    g.inv_efy = static_cast<float>(1.0 / E.fy);
    g.shadow_tolerance = static_cast<float>(params.shadow_tolerance);
  }
  g.grazing = params.grazing_dropout;
  if (g.grazing) {
    const double c = std::cos(params.grazing_start);
    g.cos2_start = static_cast<float>(c * c);
    g.grazing_start = static_cast<float>(params.grazing_start);
    g.grazing_end = static_cast<float>(params.grazing_end);
  }
  g.specular = params.specular;
  if (g.specular) {
    const double c = std::cos(params.specular_cone);
    g.cos2_cone = static_cast<float>(c * c);
  }
  g.cos_c = params.nguyen_model;

  NoiseArgs na;
  na.width = W;
  na.key = key;
  na.sigma_lateral = jitter ? static_cast<float>(params.sigma_lateral_px) : 0.0f;
  na.axial = params.axial_noise;
  na.nguyen = params.nguyen_model;
  na.axial_k = static_cast<float>(axial_k);
  na.grazing = params.grazing_dropout;
  na.outlier_bias = static_cast<float>(params.outlier_bias);
  na.quantization = params.quantization;
  na.step = static_cast<float>(params.quantization ? params.quantization_step : 0.0);
  na.inv_step = static_cast<float>(inv_step);

  // A row is done in three passes over vector lanes: the jitter, the geometry (everything that
  // needs no draw) and the remaining draws.
  thread_local RowBuffers row;
  row.resize(W);
  for (int v = 0; v < H; ++v) {
    const std::uint32_t first = static_cast<std::uint32_t>(v) * static_cast<std::uint32_t>(W);
    na.first = first;
    // Padding lanes get the words of the next row's first pixels; their results are never used.
    if (pixel_draws)
      philox_pixel_words(key, NoiseDomain::kPixel, first, row.padded, row.w0.data(), row.w1.data(), row.w2.data(), row.w3.data());
    row_jitter(na, v, row.padded, row.w0.data(), row.w1.data(), row.su.data(), row.sv.data());
    row_geometry(g, row.padded, row.su.data(), row.sv.data(), row.z.data(), row.keep.data(), row.cos_c.data());
    // Outlier positions are drawn for the whole row, so whether a pixel is one does not depend on
    // its neighbours' survival.
    const float* bias = nullptr;
    if (outliers) {
      std::fill(row.bias.begin(), row.bias.end(), 0.0f);
      RowOutliers row_outliers(key, static_cast<std::uint32_t>(v), params.outlier_rate);
      while (row_outliers.next_column() < W) {
        const long u = row_outliers.next_column();
        row.bias[static_cast<std::size_t>(u)] = static_cast<float>(row_outliers.take_bias());
      }
      bias = row.bias.data();
    }
    // Straight into the image when rows are whole lanes; otherwise through the padded row.
    float* dst = row.padded == W ? out.depth.data() + first : row.out.data();
    row_noise(na, row.padded, row.z.data(), row.keep.data(), row.cos_c.data(), row.w2.data(), row.w3.data(), bias, dst);
    if (dst != out.depth.data() + first)
      std::copy(row.out.begin(), row.out.begin() + W, out.depth.begin() + static_cast<std::ptrdiff_t>(first));
  }
}

}  // namespace render_detail
}  // namespace binpick
