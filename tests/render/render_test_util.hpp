// Shared helpers for the render tests: a camera looking down at the bin, sensor settings with
// exactly one effect switched on, and the Kolmogorov-Smirnov statistic.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/scene.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace binpick::test {

inline CameraIntrinsics default_intrinsics() { return CameraIntrinsics{}; }  // 640x480, f = 1000

/// Every effect off (what the ideal preset must be), so a test can switch on only what it measures.
inline SensorParams all_effects_off() {
  SensorParams p;
  p.preset = SensorPreset::kIdeal;
  p.shadow = false;
  p.grazing_dropout = false;
  p.axial_noise = false;
  p.nguyen_model = false;
  p.lateral_noise = false;
  p.quantization = false;
  p.edge_holes = false;
  p.specular = false;
  p.outlier_rate = 0.0;
  return p;
}

/// Camera 1 m above the floor centre looking straight down (image x = world x).
inline Pose camera_above(double height = 1.0) { return camera_pose_looking_down({0.0, 0.0, height}); }

/// Standard normal CDF.
inline double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

/// Kolmogorov-Smirnov statistic D = sup |F_n(x) - F(x)| of `samples` against the CDF `cdf`.
template <typename Cdf>
double ks_statistic(std::vector<double> samples, Cdf cdf) {
  std::sort(samples.begin(), samples.end());
  const double n = static_cast<double>(samples.size());
  double d = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double f = cdf(samples[i]);
    d = std::max({d, (static_cast<double>(i) + 1.0) / n - f, f - static_cast<double>(i) / n});
  }
  return d;
}

/// The KS critical value at significance 0.001 for n samples (asymptotic: sqrt(-ln(0.0005)/2)/sqrt(n)):
/// a correct sampler exceeds it once in a thousand seeds.
inline double ks_critical_001(std::size_t n) { return 1.9495 / std::sqrt(static_cast<double>(n)); }

}  // namespace binpick::test
