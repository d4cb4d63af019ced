// The geometry pass as one kernel over GCC vector lanes (sensor_geometry_kernel.inc), compiled as a
// 4-lane (SSE2) and an 8-lane (AVX2, no FMA) build. Lanes never interact and every operation is an
// IEEE single-precision one done the same way in both widths, so the two builds agree bit for bit;
// neighbour data (depth, normal, edge, emitter z) is read lane by lane.
#include "sensor_geometry.hpp"

#include "gl_renderer.hpp"
#include "vector_build.hpp"

#include <immintrin.h>

#include <cstring>
#include <limits>

namespace binpick::render_detail {
namespace {

#define BINPICK_KERNEL_INLINE __attribute__((always_inline)) inline

namespace lanes4 {
constexpr int N = 4;
typedef float F __attribute__((vector_size(16)));
typedef std::int32_t I __attribute__((vector_size(16)));
BINPICK_KERNEL_INLINE F sqrt_lanes(F x) { return reinterpret_cast<F>(_mm_sqrt_ps(reinterpret_cast<__m128>(x))); }
BINPICK_KERNEL_INLINE int movemask_lanes(I m) { return _mm_movemask_ps(reinterpret_cast<__m128>(m)); }
#include "sensor_geometry_kernel.inc"
}  // namespace lanes4

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#pragma GCC push_options
#pragma GCC target("avx2")
namespace lanes8 {
constexpr int N = 8;
typedef float F __attribute__((vector_size(32)));
typedef std::int32_t I __attribute__((vector_size(32)));
BINPICK_KERNEL_INLINE F sqrt_lanes(F x) { return reinterpret_cast<F>(_mm256_sqrt_ps(reinterpret_cast<__m256>(x))); }
BINPICK_KERNEL_INLINE int movemask_lanes(I m) { return _mm256_movemask_ps(reinterpret_cast<__m256>(m)); }
#include "sensor_geometry_kernel.inc"
void row_avx2(const GeometryArgs& a, int padded_width, const float* su, const float* sv, float* z, float* keep, float* cos_c) {
  Kernel::row(a, padded_width, su, sv, z, keep, cos_c);
}
void jitter_avx2(const NoiseArgs& a, int v, int padded_width, const std::uint32_t* w0, const std::uint32_t* w1, float* su,
                 float* sv) {
  Kernel::jitter(a, v, padded_width, w0, w1, su, sv);
}
void emitter_bounds_avx2(const float* z_row, int width, float v_ray, float cx, float inv_fx, float ex, float ey, float ez,
                         float max_tan, float bounds[4]) {
  Kernel::emitter_bounds(z_row, width, v_ray, cx, inv_fx, ex, ey, ez, max_tan, bounds);
}
void noise_avx2(const NoiseArgs& a, int padded_width, const float* z, const float* keep, const float* cos_c,
                const std::uint32_t* w2, const std::uint32_t* w3, const float* bias, float* out) {
  Kernel::noise(a, padded_width, z, keep, cos_c, w2, w3, bias, out);
}
}  // namespace lanes8
#pragma GCC pop_options
#endif

}  // namespace

void row_geometry(const GeometryArgs& a, int padded_width, const float* su, const float* sv, float* z, float* keep,
                  float* cos_c) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (avx2_enabled()) {
    lanes8::row_avx2(a, padded_width, su, sv, z, keep, cos_c);
    return;
  }
#endif
  lanes4::Kernel::row(a, padded_width, su, sv, z, keep, cos_c);
}

void row_jitter(const NoiseArgs& a, int v, int padded_width, const std::uint32_t* w0, const std::uint32_t* w1, float* su,
                float* sv) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (avx2_enabled()) {
    lanes8::jitter_avx2(a, v, padded_width, w0, w1, su, sv);
    return;
  }
#endif
  lanes4::Kernel::jitter(a, v, padded_width, w0, w1, su, sv);
}

void row_emitter_bounds(const float* z_row, int width, float v_ray, float cx, float inv_fx, float ex, float ey, float ez,
                        float max_tan, float bounds[4]) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (avx2_enabled()) {
    lanes8::emitter_bounds_avx2(z_row, width, v_ray, cx, inv_fx, ex, ey, ez, max_tan, bounds);
    return;
  }
#endif
  lanes4::Kernel::emitter_bounds(z_row, width, v_ray, cx, inv_fx, ex, ey, ez, max_tan, bounds);
}

void row_noise(const NoiseArgs& a, int padded_width, const float* z, const float* keep, const float* cos_c,
               const std::uint32_t* w2, const std::uint32_t* w3, const float* bias, float* out) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (avx2_enabled()) {
    lanes8::noise_avx2(a, padded_width, z, keep, cos_c, w2, w3, bias, out);
    return;
  }
#endif
  lanes4::Kernel::noise(a, padded_width, z, keep, cos_c, w2, w3, bias, out);
}

}  // namespace binpick::render_detail
