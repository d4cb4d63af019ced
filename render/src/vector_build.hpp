// Private to render/: whether the sensor model's AVX2 builds (Philox words, row kernels) run, or
// the portable SSE2 ones they agree with bit for bit (tests and benchmarks compare the two).
#pragma once

namespace binpick::render_detail {

/// True when the CPU has AVX2, the environment variable BINPICK_SIMD does not cap it (sse2 does;
/// avx2 and avx512 do not; another value is an InputError naming it) and no
/// ScopedPortableVectors is alive.
bool avx2_enabled();

/// Runs the portable builds for its lifetime (process-wide; for tests and benchmarks).
class ScopedPortableVectors {
 public:
  ScopedPortableVectors();
  ~ScopedPortableVectors();
  ScopedPortableVectors(const ScopedPortableVectors&) = delete;
  ScopedPortableVectors& operator=(const ScopedPortableVectors&) = delete;
};

}  // namespace binpick::render_detail
