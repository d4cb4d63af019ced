#include "sim_sensor_view.hpp"

#include <algorithm>

namespace binpick::app {

std::vector<std::pair<int, Pose>> WorldSnapshot::known_objects() const {
  std::vector<std::pair<int, Pose>> known;
  for (std::size_t i = 0; i < instances.size(); ++i) known.emplace_back(model[i], instances[i].X_WO);
  return known;
}

SensorView::SensorView(const Scene& scene, const std::vector<ObjectModel>& models)
    : range_finder_(scene.camera.intrinsics, scene.bin), camera_(scene.make_camera()), sensor_(scene.sensor) {
  X_WC_ = camera_.X_WC;
  for (const auto& m : models) mesh_of_model_.push_back(range_finder_.add_mesh(m.mesh));
}

WorldSnapshot SensorView::snapshot(const sim::World& world) const {
  WorldSnapshot view;
  for (const auto& s : world.ground_truth()) {
    if (!s.in_bin) continue;
    view.instances.push_back({mesh_of_model_[s.model], s.id + 1, s.X_WO});
    view.model.push_back(s.model);
  }
  return view;
}

std::vector<recognition::GroundTruthObject> SensorView::ground_truth(const Frame& frame, const WorldSnapshot& view) const {
  const auto visibility = range_finder_.visibility(frame, view.instances, X_WC_);
  std::vector<recognition::GroundTruthObject> gt;
  for (std::size_t i = 0; i < view.instances.size(); ++i)
    gt.push_back({view.instances[i].label - 1, view.model[i], view.instances[i].X_WO, visibility[i].fraction});
  return gt;
}

std::vector<bop::GtObject> SensorView::bop_objects(const Frame& frame, const WorldSnapshot& view) const {
  const std::vector<Silhouette> alone = range_finder_.silhouettes(view.instances, X_WC_);
  const Pose X_CW = X_WC_.inverse();
  std::vector<bop::GtObject> objects(view.instances.size());
  for (std::size_t i = 0; i < view.instances.size(); ++i) {
    bop::GtObject& o = objects[i];
    o.obj_id = view.model[i] + 1;
    o.X_CO = X_CW * view.instances[i].X_WO;
    const Silhouette& s = alone[i];
    o.x = s.x;
    o.y = s.y;
    o.width = s.width;
    o.height = s.height;
    o.mask = s.covered;
    // Where the object is visible it is the nearest surface, so inside its lone render's window.
    o.visible = bop::label_mask(frame.label, static_cast<std::uint16_t>(view.instances[i].label), o);
  }
  return objects;
}

}  // namespace binpick::app
