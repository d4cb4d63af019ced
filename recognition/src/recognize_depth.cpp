// recognize(): features from the depth image, then recognize_features(), then (params.verify)
// rejection of detections that the depth image contradicts.
#include "binpick/recognition/recognize.hpp"

#include "binpick/core/error.hpp"
#include "binpick/recognition/refine.hpp"

#include <chrono>
#include <string>

namespace binpick::recognition {

namespace {
constexpr double kSeeThroughMargin = 0.005;   // m: measured farther than the model by more than this
constexpr double kMaxSeeThrough = 0.25;       // fraction of compared samples
constexpr int kMinSamples = 20;
}  // namespace

RecognitionResult recognize(const std::vector<ObjectModel>& models, const DepthImage& depth, const Camera& camera,
                            const RecognitionParams& params) {
  camera.intrinsics.validate("camera");
  require_input(depth.width == camera.intrinsics.width && depth.height == camera.intrinsics.height &&
                    depth.depth.size() == static_cast<std::size_t>(depth.width) * depth.height,
                "depth image: expected " + std::to_string(camera.intrinsics.width) + "x" +
                    std::to_string(camera.intrinsics.height) + " (the camera's size), got " +
                    std::to_string(depth.width) + "x" + std::to_string(depth.height));
  const auto t0 = std::chrono::steady_clock::now();
  SceneFeatures features = extract_features(depth, camera.intrinsics, params);
  const double features_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  RecognitionResult result = recognize_features(models, features, camera, params);
  result.stats.features_ms = features_ms;
  result.stats.total_ms += features_ms;
  if (params.verify) {
    const auto t1 = std::chrono::steady_clock::now();
    const Pose X_CW = camera.X_WC.inverse();
    std::vector<DetectedObject> kept;
    for (const auto& d : result.detected) {
      int samples = 0;
      const double f = see_through_fraction(models[d.model], X_CW * d.X_WO, depth, camera.intrinsics,
                                            kSeeThroughMargin, &samples);
      if (samples >= kMinSamples && f > kMaxSeeThrough) ++result.stats.rejected_by_verify;
      else kept.push_back(d);
    }
    result.detected = std::move(kept);
    result.stats.detected = static_cast<int>(result.detected.size());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    result.stats.refine_ms += ms;
    result.stats.total_ms += ms;
  }
  return result;
}

}  // namespace binpick::recognition
