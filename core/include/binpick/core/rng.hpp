// Seeded random streams. No global generator: every stochastic part gets its own generator,
// derived from (master seed, trial index, stream name), so same seed => same numbers.
#pragma once

#include <cstdint>
#include <random>
#include <string_view>

namespace binpick {

using Rng = std::mt19937_64;

/// A 64-bit seed mixed from (master, trial, stream) with SplitMix64 and FNV-1a; stable across
/// platforms and builds.
std::uint64_t derive_seed(std::uint64_t master, std::uint64_t trial, std::string_view stream);

/// A generator for one stream of one trial.
inline Rng make_rng(std::uint64_t master, std::uint64_t trial, std::string_view stream) {
  return Rng(derive_seed(master, trial, stream));
}

/// Uniform double in [0, 1) computed from the raw generator output (portable, unlike
/// std::uniform_real_distribution whose algorithm is implementation-defined).
inline double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
/// Standard normal by Box-Muller on uniform01 (portable).
double standard_normal(Rng& rng);

}  // namespace binpick
