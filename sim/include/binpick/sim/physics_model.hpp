// The physics of a batch's object models, compiled once (MuJoCo's const mjModel): convex parts,
// primitive fits, mass properties and the Bullet collision shapes, shared read-only by every World.
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/core/scene.hpp"

#include <memory>
#include <vector>

namespace binpick::sim {

/// Compiled once from the models and the two drop parameters their shapes depend on (margin,
/// decompose), then only read: every World of a batch, on any thread, uses the same shapes.
/// Bullet's narrow phase only queries a collision shape (its own multi-threaded dispatcher runs
/// pairs that share one shape on several threads at once); everything that writes to one (margins,
/// children, cached boxes, polyhedral features) happens here, before any World exists.
class PhysicsModel {
 public:
  /// Throws InputError for a model without positive mass, without volume, or without convex parts
  /// when drop.decompose is off, naming the model.
  PhysicsModel(std::vector<ObjectModel> models, const DropParams& drop);
  ~PhysicsModel();
  PhysicsModel(const PhysicsModel&) = delete;
  PhysicsModel& operator=(const PhysicsModel&) = delete;

  [[nodiscard]] const std::vector<ObjectModel>& models() const;
  [[nodiscard]] double margin() const;
  [[nodiscard]] bool decompose() const;
  /// Vertices of model `model`'s collision hulls (its convex parts that are hulls).
  [[nodiscard]] int hull_vertex_count(int model) const;
  /// Convex parts of model `model` simulated as a box (see primitive_fit.hpp).
  [[nodiscard]] int primitive_part_count(int model) const;

  /// The compiled shapes (defined in sim/src, for the World's sources).
  struct Impl;
  [[nodiscard]] const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<const Impl> impl_;
};

/// Compiles the physics of a scene's models (one per scene.objects entry) for sharing.
std::shared_ptr<const PhysicsModel> compile_physics(const Scene& scene, std::vector<ObjectModel> models_per_spec);

}  // namespace binpick::sim
