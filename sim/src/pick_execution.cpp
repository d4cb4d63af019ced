// World::execute_pick: the mode dispatch, the kinematic verdict (gripper boxes swept along the
// plan, ground-truth grasp capture, the target removed), and the pile disturbance of either mode.
#include "binpick/sim/grasp_capture.hpp"
#include "pick_sweep.hpp"
#include "world_impl.hpp"

#include <Eigen/Geometry>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace binpick::sim {

namespace {

/// Beyond these a part counts as disturbed by a pick (DESIGN.md §5: the pick's effect on the pile).
constexpr double kDisturbedDistance = 0.005;          // m
constexpr double kDisturbedAngle = 5.0 * M_PI / 180;  // rad

PickOutcome execute_kinematic(World::Impl& w, const PickPlan& plan, const GripperModel& gripper, const ExecutionParams& params) {
  PickOutcome outcome;
  outcome.mode = ExecutionMode::kKinematic;
  // Samples along approach (fraction 0..1) then lift (1 + s / L_approach).
  const double approach_length = path_length(plan.approach);
  const double scale = approach_length > 0.0 ? 1.0 / approach_length : 0.0;
  std::vector<Sample> samples;
  sample_path(plan.approach, scale, 0.0, false, params, samples);
  if (approach_length == 0.0) {
    for (auto& s : samples) s.fraction = 1.0;
  }
  std::vector<Waypoint> lift;
  lift.push_back(plan.approach.back());
  lift.insert(lift.end(), plan.lift.begin(), plan.lift.end());
  const std::size_t grasp_sample = samples.size() - 1;
  if (lift.size() > 1) {
    std::vector<Sample> lift_samples;
    sample_path(lift, approach_length > 0.0 ? scale : 1.0, 1.0, true, params, lift_samples);
    samples.insert(samples.end(), lift_samples.begin() + 1, lift_samples.end());
  }

  // The target is decided by the physics ground truth at the grasp pose.
  const Pose& X_WG_grasp = plan.approach.back().X_WG;
  CaptureResult best;
  int target = -1;
  int nearest = -1;
  CaptureResult nearest_result;
  for (const auto& b : w.bodies) {
    if (!b.rigid) continue;
    const CaptureResult r =
        evaluate_capture(w.models[static_cast<std::size_t>(b.model)], w.X_WO(b), X_WG_grasp, plan.jaw_opening, gripper);
    if (r.captured && (target < 0 || r.score < best.score)) {
      best = r;
      target = b.id;
    }
    if (r.grasp >= 0 && (nearest < 0 || r.score < nearest_result.score)) {
      nearest_result = r;
      nearest = b.id;
    }
  }
  const btCollisionObject* target_object = target >= 0 ? w.bodies[static_cast<std::size_t>(target)].rigid.get() : nullptr;

  // Before the grasp closes a capturable target may be touched; after closing it rides in the
  // hand, so the sweep ignores it throughout (its own contacts while lifting are not checked).
  Sweep sweep(w, gripper, plan.jaw_opening, target_object, params.contact_tolerance, 0.0);
  std::size_t hit_sample = samples.size();
  Hit hit;
  const std::size_t sweep_end = target >= 0 ? samples.size() : grasp_sample + 1;
  w.world.getDispatchInfo().m_enableSatConvex = true;
  for (std::size_t i = 0; i < sweep_end; ++i) {
    hit = sweep.test(samples[i]);
    if (hit.what != nullptr) {
      hit_sample = i;
      break;
    }
  }
  w.world.getDispatchInfo().m_enableSatConvex = false;

  std::ostringstream detail;
  if (hit_sample < samples.size()) {
    record_collision(hit, samples[hit_sample], outcome, detail);
    outcome.grasped = samples[hit_sample].lift ? target : -1;
    push_on(w, sweep, samples, hit_sample, params.push_distance);
  } else if (target < 0) {
    outcome.kind = PickOutcome::kGraspMiss;
    detail << to_string(outcome.kind) << ": no object within the capture tolerance at the grasp pose";
    if (nearest >= 0) {
      detail << "; nearest object " << nearest << " (along " << nearest_result.along_jaw << " m, across "
             << nearest_result.across_jaw << " m, angle " << nearest_result.angle << " rad, width "
             << nearest_result.contact_width << " m)";
    }
    outcome.at_fraction = 1.0;
  } else {
    outcome.kind = PickOutcome::kSuccess;
    outcome.grasped = target;
    outcome.at_fraction = samples.back().fraction;
    // Where the target ends up when carried to the end of the lift (rigidly in the hand).
    const Pose X_GO = X_WG_grasp.inverse() * w.X_WO(w.bodies[static_cast<std::size_t>(target)]);
    const Pose X_WO_end = samples.back().X_WG * X_GO;
    detail << "success: object " << target << " grasped (along " << best.along_jaw << " m, across " << best.across_jaw
           << " m, angle " << best.angle << " rad) and lifted to " << binpick::to_string(X_WO_end);
    if (X_WO_end.translation().z() < w.scene.bin.inner_size.z()) detail << " (still below the bin rim)";
    w.remove(target);
    w.bodies[static_cast<std::size_t>(target)].last_X_WO = X_WO_end;
    outcome.carried_out = {target};
  }
  outcome.resettle = w.settle();
  outcome.detail = detail.str();
  return outcome;
}

}  // namespace

PickOutcome World::execute_pick(const PickPlan& plan, const GripperModel& gripper, const ExecutionParams& params) {
  Impl& w = *impl_;
  if (!plan.found || plan.approach.empty()) {
    PickOutcome outcome;
    outcome.mode = params.mode;
    outcome.kind = PickOutcome::kNotExecuted;
    outcome.detail = plan.found ? "plan has no approach waypoints" : "no plan found";
    return outcome;
  }
  check_plan(plan, gripper);
  std::vector<Pose> before;
  std::vector<char> present;
  for (const auto& b : w.bodies) {
    before.push_back(w.X_WO(b));
    present.push_back(b.rigid ? 1 : 0);
  }
  PickOutcome outcome = params.mode == ExecutionMode::kKinematic ? execute_kinematic(w, plan, gripper, params)
                                                                 : execute_physical(w, plan, gripper, params);
  for (std::size_t i = 0; i < before.size(); ++i) {
    const int id = static_cast<int>(i);
    if (!present[i] || id == outcome.grasped) continue;
    const Pose after = w.X_WO(w.bodies[i]);
    if ((after.translation() - before[i].translation()).norm() > kDisturbedDistance ||
        rotation_angle_between(before[i].linear(), after.linear()) > kDisturbedAngle)
      outcome.disturbed.push_back(id);
  }
  spdlog::debug("sim: {}", outcome.detail);
  return outcome;
}

}  // namespace binpick::sim
