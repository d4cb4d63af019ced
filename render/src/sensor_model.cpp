// The sensor model. Every random draw happens in a fixed pixel order and only for effects that
// are on, so one Rng state gives one image. Angles are compared through cosines where possible:
// acos per pixel would cost more than the whole rest of the loop.
#include "sensor_model.hpp"

#include "binpick/core/error.hpp"
#include "gl_renderer.hpp"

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

/// Ziggurat tables (Marsaglia & Tsang 2000, 128 layers), computed once.
struct ZigguratTables {
  std::uint32_t k[128];
  double w[128];
  double f[128];
  ZigguratTables() {
    constexpr double m1 = 2147483648.0;  // 2^31
    double dn = 3.442619855899, tn = dn;
    constexpr double vn = 9.91256303526217e-3;
    const double q = vn / std::exp(-0.5 * dn * dn);
    k[0] = static_cast<std::uint32_t>((dn / q) * m1);
    k[1] = 0;
    w[0] = q / m1;
    w[127] = dn / m1;
    f[0] = 1.0;
    f[127] = std::exp(-0.5 * dn * dn);
    for (int i = 126; i >= 1; --i) {
      dn = std::sqrt(-2.0 * std::log(vn / dn + std::exp(-0.5 * dn * dn)));
      k[i + 1] = static_cast<std::uint32_t>((dn / tn) * m1);
      tn = dn;
      f[i] = std::exp(-0.5 * dn * dn);
      w[i] = dn / m1;
    }
  }
};

/// The per-row stream: SplitMix64 (Steele, Lea, Flood 2014). One add and three xor-shift-multiplies
/// per 64-bit draw, passes BigCrush, and a row needs ~2 000 draws: the Mersenne Twister's 2.5 KB
/// state would cost more to seed and refill than the row's noise itself.
class RowRng {
 public:
  explicit RowRng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t operator()() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

inline double uniform01(RowRng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Standard normals by the ziggurat method on the raw 64-bit draws: ~98.8 % of values cost one draw
/// and a multiply, against a log, a sqrt and a division per value for Box-Muller or polar; with three
/// normals per pixel this is most of the sensor loop. The layer index and the value come from
/// different bits of the draw (avoids the correlation of the original 32-bit version). Portable:
/// only integer draws, uniform01 and libm.
class Normals {
 public:
  explicit Normals(RowRng& rng) : rng_(rng) {}
  double next() {
    for (;;) {
      const std::uint64_t bits = rng_();
      const int iz = static_cast<int>(bits & 127u);
      const auto hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(bits >> 32));
      const std::uint32_t mag =
          hz < 0 ? static_cast<std::uint32_t>(-static_cast<std::int64_t>(hz)) : static_cast<std::uint32_t>(hz);
      const double x = hz * t_.w[iz];
      if (mag < t_.k[iz]) return x;
      if (iz == 0) {  // the tail beyond r
        constexpr double r = 3.442619855899;
        double a = 0, b = 0;
        do {
          a = -std::log(1.0 - uniform01(rng_)) / r;
          b = -std::log(1.0 - uniform01(rng_));
        } while (b + b < a * a);
        return hz > 0 ? r + a : -r - a;
      }
      if (t_.f[iz] + uniform01(rng_) * (t_.f[iz - 1] - t_.f[iz]) < std::exp(-0.5 * x * x)) return x;
    }
  }

 private:
  static inline const ZigguratTables t_{};
  RowRng& rng_;
};

/// Number of pixels to skip before the next outlier (geometric distribution).
std::size_t outlier_skip(RowRng& rng, double rate) {
  if (rate >= 1.0) return 0;
  const double u = uniform01(rng);  // in [0, 1)
  const double k = std::floor(std::log1p(-u) / std::log1p(-rate));
  return k > 1e15 ? static_cast<std::size_t>(1e15) : static_cast<std::size_t>(k);
}

// Inline floor/round: std::lround and std::round are out-of-line libm calls, measurable at 300k pixels.
inline long floor_to_long(double x) {
  const long r = static_cast<long>(x);
  return (x < static_cast<double>(r)) ? r - 1 : r;
}
inline long round_to_long(double x) { return floor_to_long(x + 0.5); }

/// Per-row values handed from one pass of the sensor loop to the next.
struct RowBuffers {
  std::vector<double> su, sv, z, keep, cos_c;
  void resize(int w) {
    for (auto* b : {&su, &sv, &z, &keep, &cos_c}) b->resize(static_cast<std::size_t>(w));
  }
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Pixels with a 4-neighbour more than `jump` away in depth (both sides of every jump), as 0/1.
void mark_edges(const DepthImage& d, double jump, std::vector<std::uint8_t>& edge) {
  const int W = d.width, H = d.height;
  edge.assign(static_cast<std::size_t>(W) * H, 0);
  const float* z = d.depth.data();
  const auto far_apart = [jump](float a, float b) {
    return std::isfinite(a) && std::isfinite(b) && std::abs(static_cast<double>(a) - static_cast<double>(b)) > jump;
  };
  for (int v = 0; v < H; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * W;
    for (int u = 0; u + 1 < W; ++u)
      if (far_apart(z[row + u], z[row + u + 1])) edge[row + u] = edge[row + u + 1] = 1;
    if (v + 1 < H)
      for (int u = 0; u < W; ++u)
        if (far_apart(z[row + u], z[row + W + u])) edge[row + u] = edge[row + W + u] = 1;
  }
}

}  // namespace

double grazing_drop_probability(double theta, double start, double end) {
  if (theta <= start) return 0.0;
  if (theta >= end) return 1.0;
  return (theta - start) / (end - start);
}

double axial_sigma(const SensorParams& params, double z, double theta, double f_px) {
  if (params.nguyen_model) {
    // Nguyen, Izadi, Lovell 2012 (Kinect v1), z in m, theta in rad.
    const double t = std::min(theta, 1.55);
    const double a = t / (M_PI / 2 - t);
    return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) + 0.0001 / std::sqrt(z) * a * a;
  }
  return z * z * params.sigma_disparity / (f_px * params.emitter_offset_C.norm());
}

std::optional<CameraIntrinsics> emitter_intrinsics_covering(const Frame& ideal, const CameraIntrinsics& K,
                                                            const Eigen::Vector3d& e_C, int max_size) {
  // The projector's field of view is limited to +-76° (tan = 4): a point nearly beside the emitter
  // would otherwise force a huge, coarse emitter image for everything else.
  constexpr double kMaxTan = 4.0;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  const DepthImage& d = ideal.depth;
  const double inv_fx = 1.0 / K.fx, inv_fy = 1.0 / K.fy;
  for (int v = 0; v < d.height; ++v) {
    const double ry = (v - K.cy) * inv_fy;
    const float* z_row = d.depth.data() + static_cast<std::size_t>(v) * d.width;
    for (int u = 0; u < d.width; ++u) {
      const double z = z_row[u];
      if (!std::isfinite(z)) continue;
      // The point in the emitter frame: the camera ray (rx, ry, 1) times z, minus the offset.
      const double qz = z - e_C.z();
      if (qz <= kNear) continue;
      const double inv_qz = 1.0 / qz;
      const double x = ((u - K.cx) * inv_fx * z - e_C.x()) * inv_qz, y = (ry * z - e_C.y()) * inv_qz;
      if (std::abs(x) > kMaxTan || std::abs(y) > kMaxTan) continue;  // outside the emitter's field
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      ymin = std::min(ymin, y);
      ymax = std::max(ymax, y);
    }
  }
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
  out.depth.assign(n_px, std::numeric_limits<float>::quiet_NaN());
  // One stream per row, seeded from a single draw of the caller's generator: the image depends only
  // on that draw, and rows can be processed in any order (or in parallel) with identical results.
  const std::uint64_t base_seed = rng();
  const double inv_fx = 1.0 / K.fx, inv_fy = 1.0 / K.fy;
  const double axial_k =
      params.axial_noise && !params.nguyen_model ? params.sigma_disparity / (K.fx * params.emitter_offset_C.norm()) : 0.0;
  const double inv_step = params.quantization ? 1.0 / params.quantization_step : 0.0;
  const Eigen::Vector3d e_C = params.emitter_offset_C;
  const bool need_emitter_angle = params.grazing_dropout || params.specular || params.shadow;
  const double cos_start = params.grazing_dropout ? std::cos(params.grazing_start) : -1.0;
  const double cos_cone = params.specular ? std::cos(params.specular_cone) : 2.0;
  const bool outliers = params.outlier_rate > 0.0;  // independent of `specular` (kinect-like uses it alone)
  const bool jitter = params.lateral_noise && params.sigma_lateral_px > 0.0;
  // Any depth jump beyond this is a different surface: never interpolate across it.
  const double interp_jump = params.edge_holes ? params.edge_jump : 0.01;
  const double inv_efx = emitter ? 1.0 / emitter->K.fx : 0.0, inv_efy = emitter ? 1.0 / emitter->K.fy : 0.0;

  // Per image, once: 1/z (interpolated below instead of four divisions a pixel) and the edge mask.
  thread_local std::vector<double> inv_z;
  thread_local std::vector<std::uint8_t> edge;
  if (jitter) {
    inv_z.resize(n_px);
    for (std::size_t i = 0; i < n_px; ++i) inv_z[i] = 1.0 / static_cast<double>(d.depth[i]);
  }
  if (params.edge_holes) mark_edges(d, params.edge_jump, edge);

  // A row is done in three passes. Each pass is a short loop whose pixels do not wait on each
  // other, so the divisions and square roots of neighbouring pixels overlap; one long pass per
  // pixel spent most of its time waiting on them. The jitter has its own stream, so the geometry
  // pass needs no random draws; the last pass draws, in pixel order, what is left.
  thread_local RowBuffers row;
  row.resize(W);
  for (int v = 0; v < H; ++v) {
    // --- pass 1: where each pixel's ray lands, jittered
    if (jitter) {
      RowRng jitter_rng(derive_seed(base_seed, static_cast<std::uint64_t>(v), "sensor-jitter"));
      Normals jitter_normals(jitter_rng);
      for (int u = 0; u < W; ++u) {
        row.su[u] = u + params.sigma_lateral_px * jitter_normals.next();
        row.sv[u] = v + params.sigma_lateral_px * jitter_normals.next();
      }
    } else {
      for (int u = 0; u < W; ++u) {
        row.su[u] = u;
        row.sv[u] = v;
      }
    }

    // --- pass 2: depth, angles, shadow and specular: everything that needs no draw. A pixel
    // dropped here gets NaN; `keep` is its survival probability under grazing dropout.
    for (int u = 0; u < W; ++u) {
      row.z[u] = kNaN;
      const double su = row.su[u], sv = row.sv[u];
      const int iu = static_cast<int>(round_to_long(su)), iv = static_cast<int>(round_to_long(sv));
      if (iu < 0 || iv < 0 || iu >= W || iv >= H) continue;
      const std::size_t i_near = static_cast<std::size_t>(iv) * W + iu;
      const float z_nearest = d.depth[i_near];
      if (!std::isfinite(z_nearest)) continue;
      if (params.edge_holes && edge[i_near]) continue;
      const double rx = (su - K.cx) * inv_fx, ry = (sv - K.cy) * inv_fy;  // the ray, z = 1
      const double r2 = rx * rx + ry * ry + 1.0;
      double z = z_nearest;
      if (jitter) {
        // 1/z is affine in (u, v) on a plane, so interpolating it is exact on flat faces.
        const int u0 = static_cast<int>(floor_to_long(su)), v0 = static_cast<int>(floor_to_long(sv));
        if (u0 >= 0 && v0 >= 0 && u0 + 1 < W && v0 + 1 < H) {
          const std::size_t i00 = static_cast<std::size_t>(v0) * W + u0;
          const float z00 = d.depth[i00], z10 = d.depth[i00 + 1], z01 = d.depth[i00 + W], z11 = d.depth[i00 + W + 1];
          if (std::isfinite(z00) && std::isfinite(z10) && std::isfinite(z01) && std::isfinite(z11) &&
              std::max(std::max(z00, z10), std::max(z01, z11)) - std::min(std::min(z00, z10), std::min(z01, z11)) < interp_jump) {
            const double a = su - u0, b = sv - v0;
            const double top = inv_z[i00] + a * (inv_z[i00 + 1] - inv_z[i00]);
            const double bottom = inv_z[i00 + W] + a * (inv_z[i00 + W + 1] - inv_z[i00 + W]);
            z = 1.0 / (top + b * (bottom - top));
          }
        }
      }

      const Eigen::Vector3f& nf = ideal.normals_C[i_near];
      const double nx = nf.x(), ny = nf.y(), nz = nf.z();
      const double px = rx * z, py = ry * z, pz = z;
      // The angles to the camera and to the emitter stay unnormalized: cos_c = n_c / |r| and
      // cos_e = n_w / |w|. Every test below compares squares instead, with no square root or
      // division; only the grazing ramp normalizes, for its acos.
      const double n_c = -(nx * rx + ny * ry + nz);
      double wx = 0.0, wy = 0.0, wz = 0.0, n_w = 1.0, w2 = 1.0;  // w: from the point to the emitter
      if (need_emitter_angle) {
        wx = e_C.x() - px;
        wy = e_C.y() - py;
        wz = e_C.z() - pz;
        w2 = wx * wx + wy * wy + wz * wz;
        n_w = nx * wx + ny * wy + nz * wz;
      }

      if (params.shadow) {
        if (n_w <= 0.0 || emitter == nullptr) continue;                        // faces away from the emitter
        const double qx = px - e_C.x(), qy = py - e_C.y(), qz = pz - e_C.z();  // p in the emitter frame
        if (qz <= kNear) continue;
        const CameraIntrinsics& E = emitter->K;
        const double inv_qz = 1.0 / qz;
        const double qu_f = E.fx * qx * inv_qz + E.cx, qv_f = E.fy * qy * inv_qz + E.cy;
        if (!(std::abs(qu_f) < 1e9 && std::abs(qv_f) < 1e9)) continue;  // keeps the integer cast defined
        const long qu = round_to_long(qu_f), qv = round_to_long(qv_f);
        if (qu < 0 || qv < 0 || qu >= E.width || qv >= E.height) continue;
        const float ez = emitter->z[static_cast<std::size_t>(qv) * E.width + qu];
        if (!(ez > 0.0f)) continue;
        // Compare against this surface's plane through the emitter pixel centre: a slanted face
        // changes depth within one emitter pixel by more than the tolerance.
        // That depth is t = num / den; the tests on it are multiplied through by |den|.
        const double erx = (qu - E.cx) * inv_efx, ery = (qv - E.cy) * inv_efy;
        const double den = nx * erx + ny * ery + nz;
        const double limit = ez + params.shadow_tolerance;
        const double t_num = den < 0.0 ? -(nx * qx + ny * qy + nz * qz) : nx * qx + ny * qy + nz * qz, t_den = std::abs(den);
        const bool on_plane = t_den > 1e-9 && t_num > 0.0 && std::abs(t_num - qz * t_den) < 0.05 * qz * t_den;
        if (on_plane ? t_num > limit * t_den : qz > limit) continue;
      }

      double keep = 1.0;
      // cos = dot / sqrt(len2) below c (>= 0 here: grazing_start <= pi/2).
      const auto below = [](double dot, double len2, double c) { return dot < 0.0 || dot * dot < c * c * len2; };
      const bool grazing_c = params.grazing_dropout && below(n_c, r2, cos_start);
      const bool grazing_e = params.grazing_dropout && below(n_w, w2, cos_start);
      if (grazing_c || grazing_e) {
        // acos only where the ramp can be non-zero (cos below cos(grazing_start)).
        const double pc = grazing_c ? grazing_drop_probability(std::acos(std::clamp(n_c / std::sqrt(r2), -1.0, 1.0)),
                                                               params.grazing_start, params.grazing_end)
                                    : 0.0;
        const double pe = grazing_e ? grazing_drop_probability(std::acos(std::clamp(n_w / std::sqrt(w2), -1.0, 1.0)),
                                                               params.grazing_start, params.grazing_end)
                                    : 0.0;
        keep = (1.0 - pc) * (1.0 - pe);
        if (keep <= 0.0) continue;
      }

      if (params.specular) {
        // Mirror of the emitter ray e = w/|w| about the normal, m = -e + 2 (e.n) n, against the direction
        // to the camera c = -r/|r|: m.c = -e.c + 2 cos_e cos_c, here times |w| |r| (both positive),
        // against cos_cone >= 0. Near the camera direction the spot saturates.
        const double m_c = wx * rx + wy * ry + wz + 2.0 * n_w * n_c;
        if (m_c > 0.0 && m_c * m_c > cos_cone * cos_cone * w2 * r2) continue;
      }
      row.z[u] = z;
      row.keep[u] = keep;
      if (params.nguyen_model) row.cos_c[u] = n_c / std::sqrt(r2);
    }

    // --- pass 3: the draws, in pixel order: grazing dropout, axial noise, outliers
    RowRng row_rng(derive_seed(base_seed, static_cast<std::uint64_t>(v), "sensor-row"));
    Normals normals(row_rng);
    std::size_t skip = outliers ? outlier_skip(row_rng, params.outlier_rate) : 0;
    float* out_row = out.depth.data() + static_cast<std::size_t>(v) * W;
    for (int u = 0; u < W; ++u) {
      double z = row.z[u];
      if (std::isnan(z)) continue;
      if (row.keep[u] < 1.0 && uniform01(row_rng) >= row.keep[u]) continue;
      if (params.axial_noise) {
        const double sigma =
            params.nguyen_model ? axial_sigma(params, z, std::acos(std::clamp(row.cos_c[u], 0.0, 1.0)), K.fx) : axial_k * z * z;
        z += sigma * normals.next();
      }
      if (outliers) {
        if (skip == 0) {
          z += params.outlier_bias * (0.5 + uniform01(row_rng));
          skip = outlier_skip(row_rng, params.outlier_rate);
        } else {
          --skip;
        }
      }
      if (params.quantization) z = static_cast<double>(round_to_long(z * inv_step)) * params.quantization_step;
      if (z > kNear) out_row[u] = static_cast<float>(z);
    }
  }
}

}  // namespace render_detail
}  // namespace binpick
