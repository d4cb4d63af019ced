// Internal to recognize*.cpp: recognize_features() without copying the features into the result,
// for recognize(), which moves its own features there instead.
#pragma once

#include "binpick/recognition/recognize.hpp"

namespace binpick::recognition::detail {

/// recognize_features() with result.features left empty.
RecognitionResult recognize_without_features(const std::vector<ObjectModel>& models, const SceneFeatures& features,
                                             const Camera& camera, const RecognitionParams& params, const DepthImage* depth);

}  // namespace binpick::recognition::detail
