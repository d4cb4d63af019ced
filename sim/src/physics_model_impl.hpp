// PhysicsModel::Impl: the Bullet shapes and mass properties of each object model (internal to
// sim/). Built once by PhysicsModel's constructor; afterwards nothing writes to them.
#pragma once

#include "binpick/sim/physics_model.hpp"

#include <btBulletCollisionCommon.h>

#include <memory>
#include <vector>

namespace binpick::sim {

/// The collision shape and mass properties of one model, shared by all its bodies in every World.
/// Body frame B: centre of mass and principal axes (Bullet requires it); X_OB locates it in the
/// object frame.
struct ModelShape {
  std::vector<std::unique_ptr<btConvexInternalShape>> children;  ///< hulls, or boxes (primitive_fit.hpp)
  std::unique_ptr<btCompoundShape> compound;
  Pose X_OB = Pose::Identity();
  Pose X_BO = Pose::Identity();
  btVector3 local_inertia{0, 0, 0};
  double mass = 0.0;
  double volume = 0.0;
  double bounding_radius = 0.0;           ///< max distance of a hull vertex from the centre of mass
  std::vector<Eigen::Vector3d> points_O;  ///< hull vertices of every part (object frame)
};

struct PhysicsModel::Impl {
  std::vector<ObjectModel> models;
  std::vector<ModelShape> shapes;  ///< index = model index
  double margin = 0.0;
  bool decompose = true;
};

}  // namespace binpick::sim
