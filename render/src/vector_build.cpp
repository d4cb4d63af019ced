// avx2_enabled(): the CPU asked once, BINPICK_SIMD read once, the scoped cap read every time.
#include "vector_build.hpp"

#include "binpick/core/error.hpp"

#include <atomic>
#include <cstdlib>
#include <string>

namespace binpick::render_detail {
namespace {

bool cpu_has_avx2() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}

// The same values as recognition's reading of BINPICK_SIMD, so one variable caps both.
bool environment_allows_avx2() {
  const char* v = std::getenv("BINPICK_SIMD");
  if (v == nullptr || *v == '\0') return true;
  const std::string s(v);
  if (s == "sse2") return false;
  if (s == "avx2" || s == "avx512") return true;
  throw InputError("environment variable BINPICK_SIMD: expected sse2, avx2 or avx512, got '" + s + "'");
}

std::atomic<int>& portable_scopes() {
  static std::atomic<int> n{0};
  return n;
}

}  // namespace

bool avx2_enabled() {
  static const bool offered = cpu_has_avx2();
  static const bool allowed = environment_allows_avx2();
  return offered && allowed && portable_scopes().load(std::memory_order_relaxed) == 0;
}

ScopedPortableVectors::ScopedPortableVectors() { portable_scopes().fetch_add(1); }
ScopedPortableVectors::~ScopedPortableVectors() { portable_scopes().fetch_sub(1); }

}  // namespace binpick::render_detail
