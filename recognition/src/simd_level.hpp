// Which vector instructions the running CPU offers, for the hot loops that carry wider builds of
// themselves next to the portable SSE2 one (the reference: tests compare the paths bit for bit).
#pragma once

namespace binpick::recognition::detail {

enum class SimdLevel { kSse2 = 0, kAvx2 = 1, kAvx512 = 2 };

/// The widest level the CPU supports, capped by set_simd_cap() and by the environment variable
/// BINPICK_SIMD (sse2, avx2 or avx512; another value is an InputError naming it).
SimdLevel simd_level();

/// The cap a value of BINPICK_SIMD sets: none when null or empty; InputError for an unknown one.
SimdLevel parse_simd_cap(const char* value);

/// Caps simd_level() for this process (tests and benchmarks compare the paths); kAvx512 lifts it.
void set_simd_cap(SimdLevel cap);

/// Sets a cap for its lifetime and restores the previous one.
class ScopedSimdCap {
 public:
  explicit ScopedSimdCap(SimdLevel cap);
  ~ScopedSimdCap();
  ScopedSimdCap(const ScopedSimdCap&) = delete;
  ScopedSimdCap& operator=(const ScopedSimdCap&) = delete;

 private:
  SimdLevel previous_;
};

}  // namespace binpick::recognition::detail
