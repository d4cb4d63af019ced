// How the simulator executes a pick plan (DESIGN.md §5): physically (jaws that close, a lift the
// physics engine judges) or by the kinematic verdict, and the motion parameters of each.
#pragma once

namespace binpick {

/// kPhysical: the fingers close in the physics world and the lift is simulated; the outcome is
/// what happened to the part. kKinematic: the geometric verdict (sweep, capture tolerances, the
/// part removed at the grasp), kept for comparison and for the paper's simulations.
enum class ExecutionMode { kPhysical, kKinematic };
const char* to_string(ExecutionMode mode);

struct ExecutionParams {
  ExecutionMode mode = ExecutionMode::kPhysical;
  /// Physical mode: the hand follows plan.lift with a trapezoidal speed profile (the grip must
  /// hold m·(g + a) while it accelerates).
  double lift_speed = 0.5;         ///< m/s, top speed along the lift
  double lift_acceleration = 4.0;  ///< m/s², acceleration and deceleration along the lift
  /// Collision sampling along the approach (both modes) and the lift (kinematic mode).
  double max_step = 0.002;         ///< m between collision samples along the line
  double max_step_angle = 0.02;    ///< rad between samples
  double push_distance = 0.004;    ///< m the hand keeps moving after a first contact (it pushes)
  double contact_tolerance = 0.0;  ///< m: a contact counts when penetration > this
  /// Physical mode: a part touching a finger's inner face during the approach is what the jaws
  /// close on (they push it as they close), not a collision, up to this penetration (m); deeper,
  /// the finger came down onto the part.
  double inner_contact_depth = 0.005;
};

}  // namespace binpick
