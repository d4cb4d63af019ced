// The swept-gripper collision test shared by both execution modes (internal to sim/): samples
// along the plan's waypoints, probe boxes queried against the world, and the push that follows a
// first contact.
#pragma once

#include "world_impl.hpp"

#include <ostream>
#include <string>
#include <vector>

namespace binpick::sim {

/// One collision sample: gripper pose, arm boxes (world), position on the line.
struct Sample {
  Pose X_WG;
  std::vector<OrientedBox> arm_W;
  double fraction = 0.0;
  bool lift = false;
};

Pose interpolate(const Pose& a, const Pose& b, double s);
std::vector<OrientedBox> interpolate_boxes(const std::vector<OrientedBox>& a, const std::vector<OrientedBox>& b, double s);
double path_length(const std::vector<Waypoint>& w);
/// Samples a waypoint sequence so consecutive samples are at most max_step / max_angle apart;
/// fractions run from `offset` at the first waypoint in steps of path length * scale.
void sample_path(const std::vector<Waypoint>& w, double scale, double offset, bool lift, const ExecutionParams& params,
                 std::vector<Sample>& out);
/// Throws InputError for a plan execution cannot follow (non-finite poses, bad boxes, an opening
/// outside the gripper's).
void check_plan(const PickPlan& plan, const GripperModel& gripper);

/// The first thing a probe touches deeper than the tolerance.
struct Hit {
  const btCollisionObject* what = nullptr;
  double depth = 0.0;
  std::string part;
};

/// The gripper and arm probes swept along samples.
class Sweep {
 public:
  /// `ignore`: an object the probes do not see (kinematic mode: the captured target).
  /// `inner_depth` > 0 (physical mode): a contact of a finger's inner face with a part between
  /// the fingers, up to this depth, is what the jaws close on and no hit.
  Sweep(World::Impl& world, const GripperModel& gripper, double opening, const btCollisionObject* ignore, double tolerance,
        double inner_depth);
  ~Sweep();
  Sweep(const Sweep&) = delete;
  Sweep& operator=(const Sweep&) = delete;
  /// The deepest contact of any probe at this sample (none: hit.what == nullptr).
  Hit test(const Sample& sample);
  /// The gripper and arm boxes (world frame) at a sample: palm, finger -y, finger +y, links.
  [[nodiscard]] std::vector<OrientedBox> boxes_at(const Sample& sample) const;

 private:
  struct Probe;
  World::Impl& world_;
  std::vector<OrientedBox> gripper_G_;
  const btCollisionObject* ignore_;
  double tolerance_;
  double inner_depth_;
  std::vector<std::unique_ptr<Probe>> probes_;
  std::vector<std::unique_ptr<Probe>> arm_probes_;
};

/// Fills `outcome` as a collision at `sample` from the sweep's hit (what was hit, by which part,
/// where, how deep) and writes its log line to `detail`. Both modes record a swept contact so.
void record_collision(const Hit& hit, const Sample& sample, PickOutcome& outcome, std::ostream& detail);

/// After a first contact at samples[hit]: the hand's boxes, kinematic bodies in the world, keep
/// moving along the samples for push_distance with physics (the arm does not stop at once), then
/// are withdrawn.
void push_on(World::Impl& world, const Sweep& sweep, const std::vector<Sample>& samples, std::size_t hit, double push_distance);

/// World::execute_pick in ExecutionMode::kPhysical (physical_pick.cpp); the plan is checked.
PickOutcome execute_physical(World::Impl& world, const PickPlan& plan, const GripperModel& gripper,
                             const ExecutionParams& params);

}  // namespace binpick::sim
