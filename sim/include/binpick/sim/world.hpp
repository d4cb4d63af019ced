// The simulated world (DESIGN.md §5): a Bullet bin with dynamic objects, drop and settle in the
// scene's layout, ground truth, and pick execution (physical or kinematic). Bullet stays behind the pimpl.
#pragma once

#include "binpick/core/execution.hpp"
#include "binpick/core/geometry.hpp"
#include "binpick/core/gripper.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/pick_plan.hpp"
#include "binpick/core/rng.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/sim/physics_model.hpp"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace binpick::sim {

/// Ground truth of one object. Ids are fixed at population: spec by spec in scene order (heap,
/// paper-sim) or the index into drop.placed (explicit). Removed objects keep their last pose.
struct ObjectState {
  int id = -1;
  int model = -1;  ///< index into the models given to World (= scene.objects index)
  Pose X_WO = Pose::Identity();
  bool in_bin = false;
};

struct SettleReport {
  double settle_time = 0.0;       ///< simulated seconds this settle (or populate) took
  bool settled = false;           ///< every body below the thresholds for the whole window
  std::vector<int> left_bin;      ///< ids removed because they left the bin (sorted)
  std::vector<int> still_moving;  ///< ids above the thresholds when max_time ran out (sorted)
  int steps = 0;
  int overflow = 0;  ///< objects that could not be spawned collision-free (heap)
};

/// What became of one pick attempt, judged against the simulator's ground truth.
struct PickOutcome {
  /// kCollision: the gripper or the arm hit something (approach, or lift in kinematic mode).
  /// Physical mode only: kSlipped (the grip let go while closing or lifting), kEntangled (other
  /// parts came up with it), kCarriedCollision (the held part struck the bin or a part),
  /// kBelowRim (still held, but not above the rim at the end of the lift).
  enum Kind { kSuccess, kCollision, kGraspMiss, kSlipped, kEntangled, kCarriedCollision, kBelowRim, kNotExecuted };
  Kind kind = kNotExecuted;
  ExecutionMode mode = ExecutionMode::kPhysical;
  int grasped = -1;          ///< kinematic: object captured at the grasp pose; physical: the part both fingers held; -1 = none
  int hit_object = -1;       ///< first object hit (collision, carried-part collision), -1 = none
  bool hit_bin = false;      ///< first thing hit was the bin
  std::string hit_part;      ///< "palm", "finger", "link_<i>" (index into arm_boxes_W); "carried" for the held part
  double at_fraction = 0.0;  ///< where: 0 = approach start, 1 = grasp pose, 1 + s/L_approach on the lift
  double penetration = 0.0;  ///< depth of the first contact (m)
  /// Physical mode. Closing: what each finger (-y, +y) stopped on (object id, -1 nothing, -2 the
  /// bin) and the distance between the fingers' inner faces where they stopped.
  int finger_touch[2] = {-1, -1};
  double closed_opening = 0.0;
  std::string slip_phase;        ///< "closing" or "lift" (kSlipped)
  double slip_height = 0.0;      ///< m the hand had risen along the lift when the grip let go
  double carried_force = 0.0;    ///< N the held part's contact pressed with (kCarriedCollision)
  std::vector<int> entangled;    ///< ids raised >= 2 cm with the held part at the end of the lift
  std::vector<int> carried_out;  ///< ids released outside the bin (the held part, and what hung on it above the rim)
  std::vector<int> disturbed;    ///< other parts this pick moved > 5 mm or turned > 5° (before it vs after the resettle)
  std::string detail;        ///< one line for the logs
  SettleReport resettle;     ///< the pile's resettle after the attempt
};
const char* to_string(PickOutcome::Kind kind);

/// Contacts in the world now (for tests and benchmarks: how deep bodies interpenetrate, how much
/// collision work a step has).
struct ContactStats {
  int broadphase_pairs = 0;  ///< pairs the broadphase hands to the narrow phase (its fattened boxes overlap)
  int object_pairs = 0;      ///< object-object pairs with at least one contact point
  int bin_pairs = 0;         ///< object-bin pairs with at least one contact point
  int contact_points = 0;
  double max_penetration = 0.0;      ///< deepest interpenetration of two objects (m, >= 0)
  double max_bin_penetration = 0.0;  ///< deepest interpenetration of an object and the bin (m, >= 0)
  int awake_bodies = 0;              ///< bodies Bullet still simulates (not asleep)
};

/// One trial's world. Deterministic: same scene, models, Rng state and build => bit-identical poses.
class World {
 public:
  /// Builds the static bin over shapes compiled once for a batch (compile_physics(scene, models)),
  /// which any number of Worlds share on any thread. Throws InputError for bad scene values
  /// (counts, time step, bin size, placed poses) or a physics model compiled with other drop
  /// parameters (margin, decompose).
  World(const Scene& scene, std::shared_ptr<const PhysicsModel> physics);
  /// Compiles its own physics model first: `models_per_spec[i]` is the model of scene.objects[i].
  /// Also throws InputError for a model without mass or without convex parts when decomposition is off.
  World(const Scene& scene, std::vector<ObjectModel> models_per_spec);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  /// Spawns the objects per scene.drop.layout and settles (call once).
  /// heap: uniform-SO(3) collision-free poses above the bin, in waves of drop.wave_size.
  /// paper-sim: stable resting poses, apart on the floor (top-view footprints disjoint).
  /// explicit: drop.placed poses as given (ids = placed indices).
  SettleReport populate(Rng& rng);
  /// Steps until, over the last drop.settle_window (a sliding window, checked several times per window),
  /// every body moved less than settle_linear * window and turned less than settle_angular *
  /// window (net motion, so contact jiggle without drift counts as settled), or until
  /// drop.max_time; removes (and reports) bodies that left the bin (centre outside the bin's
  /// outer footprint or below the floor). Meanwhile bodies quiet over a window that rest on no
  /// moving body are held fixed (like Bullet's sleeping, but per body) until a moving body
  /// supports or hits them; all are dynamic again when it returns.
  SettleReport settle();
  /// Shakes the bin: every object in it gets a random horizontal velocity of `speed` (m/s) and a
  /// small hop, then the pile settles (settle()'s report). What a cell does when no part can be
  /// picked safely: the parts move apart from walls and from each other.
  SettleReport shake(Rng& rng, double speed);
  /// Adds one object of model `model` at X_WO (no settling); returns its id. For tests and tools.
  int add_object(int model, const Pose& X_WO);

  [[nodiscard]] std::vector<ObjectState> ground_truth() const;
  /// (upper, lower) pairs of objects in contact, upper resting on lower; sorted, unique.
  [[nodiscard]] std::vector<std::pair<int, int>> support_graph() const;
  /// Contact counts and the deepest interpenetration in the current state.
  [[nodiscard]] ContactStats contact_stats() const;
  /// Vertices of the collision hulls of model `model` (its convex parts that are hulls).
  [[nodiscard]] int hull_vertex_count(int model) const;
  /// Convex parts of model `model` simulated as a box or cylinder shape (see primitive_fit.hpp).
  [[nodiscard]] int primitive_part_count(int model) const;
  /// Ids of objects still in the bin, ascending.
  [[nodiscard]] std::vector<int> in_bin() const;

  /// Executes a plan. Both modes sweep the gripper boxes (and each waypoint's arm boxes) along the
  /// approach; a contact is a collision (the hand then pushes on for push_distance with physics,
  /// is withdrawn, the pile resettles).
  /// kKinematic: the sweep ignores the object evaluate_capture() accepts at the grasp pose (best
  /// score; none: grasp miss) and goes on through the lift; success removes it.
  /// kPhysical: a part pressing on a finger's inner face from between the fingers is no hit. At
  /// the grasp pose the palm, fingers and arm links become kinematic bodies; each finger closes
  /// at closing_speed until it touches something or meets the other (one part touched by both is
  /// held, anything else is a grasp miss); the hand follows plan.lift (ExecutionParams' speed
  /// profile) while the world steps: the held part meets the bin and its neighbours, which react.
  /// The grip holds while the wrench the fingers must supply lies within the soft-finger limit of
  /// two pads pressed with grip_force: tangential force f and torque about the jaw axis tau with
  /// (f / (2 mu F))^2 + (tau / tau_max)^2 <= 1, tau_max = mu F (r_a + r_b), r_i the mean distance of
  /// pad i's contact patch from its centre (mu = finger_friction, F = grip_force). Beyond it the part
  /// slips and is let go. A rigid grip constraint stands for the friction of the pads: with
  /// position-held (kinematic) fingers Bullet's contact forces do not follow the grip force, so
  /// its contact friction could not hold the 2 mu F the gripper does.
  /// Success: held, nothing else raised >= 2 cm with it, its lowest point above the rim at the end
  /// of the lift; it is then released outside the bin (removed). Every mode resettles the pile
  /// and reports which other parts the pick disturbed.
  PickOutcome execute_pick(const PickPlan& plan, const GripperModel& gripper, const ExecutionParams& params = {});

  /// Removes an object from the world (in_bin = false). Throws InputError for an unknown id.
  void remove(int id);

  [[nodiscard]] const Scene& scene() const;
  [[nodiscard]] const std::vector<ObjectModel>& models() const;
  /// Simulated time since construction (s).
  [[nodiscard]] double time() const;

  /// The Bullet world behind it (defined in sim/src, for the simulator's own sources).
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::sim
