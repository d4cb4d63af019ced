// simd_level(): what the CPU offers (asked once), what the environment and the caller allow.
#include "simd_level.hpp"

#include "binpick/core/error.hpp"

#include <atomic>
#include <cstdlib>
#include <string>

namespace binpick::recognition::detail {

namespace {

SimdLevel cpu_level() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx2"))
    return SimdLevel::kAvx512;
  if (__builtin_cpu_supports("avx2")) return SimdLevel::kAvx2;
#endif
  return SimdLevel::kSse2;
}

std::atomic<int>& cap() {
  static std::atomic<int> c{static_cast<int>(SimdLevel::kAvx512)};
  return c;
}

}  // namespace

SimdLevel parse_simd_cap(const char* v) {
  if (v == nullptr || *v == '\0') return SimdLevel::kAvx512;
  const std::string s(v);
  if (s == "sse2") return SimdLevel::kSse2;
  if (s == "avx2") return SimdLevel::kAvx2;
  if (s == "avx512") return SimdLevel::kAvx512;
  throw InputError("environment variable BINPICK_SIMD: expected sse2, avx2 or avx512, got '" + s + "'");
}

SimdLevel simd_level() {
  static const int offered = static_cast<int>(cpu_level());
  static const int allowed = static_cast<int>(parse_simd_cap(std::getenv("BINPICK_SIMD")));
  int level = offered < allowed ? offered : allowed;
  const int c = cap().load(std::memory_order_relaxed);
  if (c < level) level = c;
  return static_cast<SimdLevel>(level);
}

void set_simd_cap(SimdLevel c) { cap().store(static_cast<int>(c), std::memory_order_relaxed); }

ScopedSimdCap::ScopedSimdCap(SimdLevel c) : previous_(static_cast<SimdLevel>(cap().load())) { set_simd_cap(c); }
ScopedSimdCap::~ScopedSimdCap() { set_simd_cap(previous_); }

}  // namespace binpick::recognition::detail
