// World::Impl: the Bullet objects behind binpick::sim::World, shared by the world, layout and
// pick-execution sources (internal to sim/).
#pragma once

#include "binpick/sim/world.hpp"
#include "physics_model_impl.hpp"

#include <btBulletCollisionCommon.h>
#include <btBulletDynamicsCommon.h>

#include <memory>
#include <vector>

namespace binpick::sim {

/// Collision filter groups: the bin, the objects, and gripper/arm probes.
enum FilterGroup : int { kGroupObject = 1, kGroupBin = 2, kGroupGripper = 64 };
/// btCollisionObject::getUserIndex2() tells what a collision object is.
enum ObjectKind : int { kKindObject = 0, kKindBin = 1, kKindGripper = 2 };

struct Body {
  int id = -1;
  int model = -1;
  std::unique_ptr<btRigidBody> rigid;  ///< null when removed or never spawned
  Pose last_X_WO = Pose::Identity();
  bool frozen = false;  ///< settled and held fixed during settle() (see World::Impl::freeze)
};

/// Bullet's discrete world with its sleeping time held per world. Bullet reads the time a body must
/// be slow before it sleeps from one process-wide variable (gDeactivationTime), which every World
/// would have to write from its own thread; this world never reads it.
class DynamicsWorld : public btDiscreteDynamicsWorld {
 public:
  using btDiscreteDynamicsWorld::btDiscreteDynamicsWorld;
  /// Seconds below the sleeping thresholds before a body sleeps; 0 = never (as Bullet's 0).
  btScalar deactivation_time = 2.0f;

 protected:
  void updateActivationState(btScalar time_step) override;
};

struct World::Impl {
  Impl(const Scene& scene, std::shared_ptr<const PhysicsModel> physics);
  ~Impl();

  Scene scene;
  std::shared_ptr<const PhysicsModel> physics;
  const std::vector<ObjectModel>& models;  ///< physics->models()
  const std::vector<ModelShape>& shapes;   ///< physics' shapes, read only
  bool populated = false;
  double time = 0.0;

  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  DynamicsWorld world{&dispatcher, &broadphase, &solver, &configuration};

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
  /// fixed body would take the whole impact and the one hit would not move). A `carried` body
  /// (held by the hand) is left to the caller, which knows where the hand goes: its fattened
  /// broadphase box at the lift's speed spans bodies it passes centimetres away.
  void thaw_threatened(const btCollisionObject* carried = nullptr);
  /// Bodies a removal can move: `seeds` and, repeatedly, every body touching one of them that it
  /// does not simply rest on (resting on it or leaning on it). Sorted ids.
  [[nodiscard]] std::vector<int> dependents(std::vector<int> seeds) const;
  /// (upper, lower) pairs of objects in contact (within 0.5 mm), upper resting on lower.
  [[nodiscard]] std::vector<std::pair<int, int>> resting_pairs() const;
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
