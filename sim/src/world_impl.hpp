// World::Impl: the Bullet objects behind binpick::sim::World, shared by the world, layout and
// pick-execution sources (internal to sim/).
#pragma once

#include "binpick/sim/world.hpp"

#include <btBulletCollisionCommon.h>
#include <btBulletDynamicsCommon.h>

#include <memory>
#include <vector>

namespace binpick::sim {

/// Collision filter groups: the bin, the objects, and gripper/arm probes.
enum FilterGroup : int { kGroupObject = 1, kGroupBin = 2, kGroupGripper = 64 };
/// btCollisionObject::getUserIndex2() tells what a collision object is.
enum ObjectKind : int { kKindObject = 0, kKindBin = 1, kKindGripper = 2 };

/// The collision shape and mass properties of one model, shared by all its bodies. Body frame B:
/// centre of mass and principal axes (Bullet requires it); X_OB locates it in the object frame.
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

struct Body {
  int id = -1;
  int model = -1;
  std::unique_ptr<btRigidBody> rigid;  ///< null when removed or never spawned
  Pose last_X_WO = Pose::Identity();
  bool frozen = false;  ///< settled and held fixed during settle() (see World::Impl::freeze)
};

struct World::Impl {
  Impl(const Scene& scene, std::vector<ObjectModel> models);
  ~Impl();

  Scene scene;
  std::vector<ObjectModel> models;
  std::vector<ModelShape> shapes;
  bool populated = false;
  double time = 0.0;

  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &configuration};

  std::unique_ptr<btTriangleMesh> bin_triangles;  ///< a mesh bin's triangles (before the shape using them)
  std::vector<std::unique_ptr<btCollisionShape>> bin_shapes;
  std::vector<std::unique_ptr<btCollisionObject>> bin_objects;
  std::vector<Body> bodies;  ///< index = object id
  /// The last settle() settled and since then bodies were only removed (no step, push or spawn):
  /// the next settle needs to simulate only the bodies those removals can move.
  bool at_rest = false;
  /// Ids of bodies that touched a body removed while at_rest (unsorted, may repeat).
  std::vector<int> disturbed;

  void step();
  /// Adds a body for object `id` (bodies[id] must exist) at X_WO.
  void spawn(int id, const Pose& X_WO);
  /// Creates a new object id of `model` at X_WO.
  int add(int model, const Pose& X_WO);
  void remove(int id);
  [[nodiscard]] Pose X_WO(const Body& body) const;
  [[nodiscard]] bool outside_bin(const btRigidBody& rigid) const;
  /// Removes bodies that left the bin, appending their ids.
  void remove_escaped(std::vector<int>& left_bin);
  void activate_all();
  /// Holds a body that has settled fixed (zero mass: static, asleep) for the rest of a settle, so
  /// the narrow phase skips its pairs with other frozen bodies and with the bin; thaw() restores it.
  void freeze(Body& body);
  void thaw(Body& body);
  void thaw_all();
  /// Freezes every body that was quiet over the last window (not in `movers`, sorted) and rests
  /// only on the bin and on frozen or freezing bodies.
  /// Returns the ids it froze.
  std::vector<int> freeze_quiet(const std::vector<int>& movers);
  /// Thaws frozen bodies that a moving body now supports or pushes harder than it weighs.
  void thaw_disturbed();
  /// Thaws frozen bodies that a fast body may reach in the next step (before it hits them: a
  /// fixed body would take the whole impact and the one hit would not move).
  void thaw_threatened();
  /// Bodies a removal can move: `seeds` and, repeatedly, every body touching one of them that it
  /// does not simply rest on (resting on it or leaning on it). Sorted ids.
  [[nodiscard]] std::vector<int> dependents(std::vector<int> seeds) const;
  /// No body can move without an outside cause: each is frozen or asleep in Bullet.
  [[nodiscard]] bool all_inactive() const;
  SettleReport settle();
  /// Highest point of any body's AABB (the bin floor when empty).
  [[nodiscard]] double pile_top() const;

  SettleReport populate_heap(Rng& rng);
  SettleReport populate_paper_sim(Rng& rng);
  SettleReport populate_explicit();
};

}  // namespace binpick::sim
