// The simulated range finder looking at a world: the one place that turns ground truth into
// what the sensor renders (label = object id + 1) and, for evaluation only, into ground-truth
// records with visibility. Recognition never sees anything but the sensed depth image.
#pragma once

#include "binpick/app/bop.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/render/range_finder.hpp"
#include "binpick/sim/world.hpp"

#include <utility>
#include <vector>

namespace binpick::app {

/// The objects in the bin at one moment, as render instances.
struct WorldSnapshot {
  std::vector<RenderInstance> instances;
  std::vector<int> model;  ///< model index of each instance
  [[nodiscard]] std::vector<std::pair<int, Pose>> known_objects() const;
};

class SensorView {
 public:
  SensorView(const Scene& scene, const std::vector<ObjectModel>& models);
  [[nodiscard]] WorldSnapshot snapshot(const sim::World& world) const;
  [[nodiscard]] Frame render(const WorldSnapshot& view) const { return range_finder_.render(view.instances, X_WC_); }
  [[nodiscard]] DepthImage sense(const Frame& frame, const WorldSnapshot& view, Rng& rng) const {
    return range_finder_.sense(frame, view.instances, X_WC_, sensor_, rng);
  }
  /// The same two into buffers kept across the frames of a loop.
  void render(const WorldSnapshot& view, Frame& out) const { range_finder_.render(view.instances, X_WC_, out); }
  void sense(const Frame& frame, const WorldSnapshot& view, Rng& rng, DepthImage& out) const {
    range_finder_.sense(frame, view.instances, X_WC_, sensor_, rng, out);
  }
  /// Ground truth with visible fractions, for judging recognition afterwards.
  [[nodiscard]] std::vector<recognition::GroundTruthObject> ground_truth(const Frame& frame, const WorldSnapshot& view) const;
  /// The same as BOP ground truth (obj_id = model index + 1), in the order of view.instances: the
  /// model in the camera, the silhouette rendered alone and the visible pixels of the label image.
  [[nodiscard]] std::vector<bop::GtObject> bop_objects(const Frame& frame, const WorldSnapshot& view) const;
  [[nodiscard]] const Camera& camera() const { return camera_; }

 private:
  RangeFinder range_finder_;
  std::vector<int> mesh_of_model_;
  Camera camera_;
  Pose X_WC_;
  SensorParams sensor_;
};

}  // namespace binpick::app
