// recognize(): features from the depth image, then recognize_features() with the image, which
// (params.verify) checks every hypothesis against it before duplicate suppression.
#include "binpick/recognition/recognize.hpp"

#include "binpick/core/error.hpp"
#include "recognize_detail.hpp"

#include <chrono>
#include <string>
#include <utility>

namespace binpick::recognition {

RecognitionResult recognize(const std::vector<ObjectModel>& models, const DepthImage& depth, const Camera& camera,
                            const RecognitionParams& params) {
  camera.intrinsics.validate("camera");
  require_input(depth.width == camera.intrinsics.width && depth.height == camera.intrinsics.height &&
                    depth.depth.size() == static_cast<std::size_t>(depth.width) * depth.height,
                "depth image: expected " + std::to_string(camera.intrinsics.width) + "x" +
                    std::to_string(camera.intrinsics.height) + " (the camera's size), got " + std::to_string(depth.width) + "x" +
                    std::to_string(depth.height));
  const auto t0 = std::chrono::steady_clock::now();
  SceneFeatures features = extract_features(depth, camera.intrinsics, params);
  const double features_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  RecognitionResult result = detail::recognize_without_features(models, features, camera, params, &depth);
  result.features = std::move(features);  // a per-pixel map: a copy would cost a frame's page faults
  result.stats.features_ms = features_ms;
  result.stats.total_ms += features_ms;
  return result;
}

}  // namespace binpick::recognition
