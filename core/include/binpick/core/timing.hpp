// Wall-clock timing of stages, for the statistics and timing logs (never for results).
#pragma once

#include <chrono>

namespace binpick {

using SteadyClock = std::chrono::steady_clock;

/// Milliseconds elapsed since t0.
inline double ms_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}

}  // namespace binpick
