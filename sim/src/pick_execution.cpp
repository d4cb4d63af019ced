// World::execute_pick: the gripper (and arm) boxes swept kinematically along the plan, collision
// attribution, ground-truth grasp capture, lift-out, and the pile's resettle.
#include "binpick/core/error.hpp"
#include "binpick/sim/grasp_capture.hpp"
#include "bullet_conversions.hpp"
#include "world_impl.hpp"

#include <Eigen/Geometry>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace binpick::sim {

using sim_detail::to_bt;

namespace {

/// One collision sample: gripper pose, arm boxes (world), position on the line.
struct Sample {
  Pose X_WG;
  std::vector<OrientedBox> arm_W;
  double fraction = 0.0;
  bool lift = false;
};

Pose interpolate(const Pose& a, const Pose& b, double s) {
  Pose X = Pose::Identity();
  X.translation() = (1 - s) * a.translation() + s * b.translation();
  X.linear() = Eigen::Quaterniond(a.linear()).slerp(s, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return X;
}

std::vector<OrientedBox> interpolate_boxes(const std::vector<OrientedBox>& a, const std::vector<OrientedBox>& b, double s) {
  if (a.size() != b.size()) return s < 0.5 ? a : b;
  std::vector<OrientedBox> out(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out[i] = {interpolate(a[i].X_AB, b[i].X_AB, s), a[i].half_extents};
  return out;
}

double path_length(const std::vector<Waypoint>& w) {
  double length = 0.0;
  for (std::size_t i = 1; i < w.size(); ++i) length += (w[i].X_WG.translation() - w[i - 1].X_WG.translation()).norm();
  return length;
}

/// Samples a waypoint sequence so consecutive samples are at most max_step / max_angle apart.
void sample_path(const std::vector<Waypoint>& w, double scale, double offset, bool lift, const ExecutionParams& params,
                 std::vector<Sample>& out) {
  double s_along = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (i == 0) {
      out.push_back({w[0].X_WG, w[0].arm_boxes_W, offset, lift});
      continue;
    }
    const Pose& a = w[i - 1].X_WG;
    const Pose& b = w[i].X_WG;
    const double dist = (b.translation() - a.translation()).norm();
    const double angle = rotation_angle_between(a.linear(), b.linear());
    const int n = std::max(
        {1, static_cast<int>(std::ceil(dist / params.max_step)), static_cast<int>(std::ceil(angle / params.max_step_angle))});
    for (int k = 1; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      out.push_back({interpolate(a, b, s), interpolate_boxes(w[i - 1].arm_boxes_W, w[i].arm_boxes_W, s),
                     offset + (s_along + s * dist) * scale, lift});
    }
    s_along += dist;
  }
}

/// Collects the deepest penetration per collision object touched by a probe.
struct ProbeCallback : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* probe = nullptr;
  const btCollisionObject* ignore = nullptr;
  const btCollisionObject* deepest = nullptr;
  double depth = 0.0;
  double tolerance = 0.0;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int, const btCollisionObjectWrapper* w1,
                           int, int) override {
    const btCollisionObject* other = w0->getCollisionObject() == probe ? w1->getCollisionObject() : w0->getCollisionObject();
    if (other == ignore || other->getUserIndex2() == kKindGripper) return 0;
    const double d = -static_cast<double>(cp.getDistance());
    // Ties go to the lower (bin before object, then lower id) for a deterministic answer.
    if (d > tolerance && (deepest == nullptr || d > depth)) {
      deepest = other;
      depth = d;
    }
    return 0;
  }
};

/// A probe box: a collision object that is never added to the world, only queried.
struct Probe {
  std::unique_ptr<btBoxShape> shape;
  btCollisionObject object;
  std::string part;
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  void set(const OrientedBox& box_W) {
    if (!shape || box_W.half_extents != half) {
      half = box_W.half_extents;
      shape = std::make_unique<btBoxShape>(to_bt(half));
      shape->setMargin(static_cast<btScalar>(std::min(0.0005, 0.5 * half.minCoeff())));
      // Polyhedral, and the sweep runs with the separating-axis test on: GJK's normal alone
      // misses a face lying exactly parallel under a fingertip until the finger is centimetres deep.
      shape->initializePolyhedralFeatures();
      object.setCollisionShape(shape.get());
    }
    object.setWorldTransform(to_bt(box_W.X_AB));
  }
};

struct Hit {
  const btCollisionObject* what = nullptr;
  double depth = 0.0;
  std::string part;
};

}  // namespace

PickOutcome World::execute_pick(const PickPlan& plan, const GripperModel& gripper, const ExecutionParams& params) {
  Impl& w = *impl_;
  PickOutcome outcome;
  if (!plan.found || plan.approach.empty()) {
    outcome.kind = PickOutcome::kNotExecuted;
    outcome.detail = plan.found ? "plan has no approach waypoints" : "no plan found";
    return outcome;
  }
  const auto check_waypoints = [](const std::vector<Waypoint>& ws, const char* name) {
    for (std::size_t i = 0; i < ws.size(); ++i) {
      require_input(is_valid_pose(ws[i].X_WG), std::string("pick plan: ") + name + "[" + std::to_string(i) + "].X_WG = " +
                                                   binpick::to_string(ws[i].X_WG) + ": expected a finite rigid pose");
      for (const auto& box : ws[i].arm_boxes_W) {
        require_input(is_valid_pose(box.X_AB) && box.half_extents.allFinite() && (box.half_extents.array() > 0).all(),
                      std::string("pick plan: ") + name + "[" + std::to_string(i) +
                          "] arm box: expected a finite pose and positive half extents");
      }
    }
  };
  check_waypoints(plan.approach, "approach");
  check_waypoints(plan.lift, "lift");
  require_input(std::isfinite(plan.jaw_opening) && plan.jaw_opening > 0.0 && plan.jaw_opening <= gripper.max_opening + 1e-9,
                "pick plan: jaw_opening = " + std::to_string(plan.jaw_opening) + ": expected within (0, " +
                    std::to_string(gripper.max_opening) + "] m");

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

  // Sweep: gripper boxes and arm boxes; the first sample with a contact is the collision.
  const std::vector<OrientedBox> gripper_G = gripper_boxes_G(gripper, plan.jaw_opening);
  std::vector<Probe> probes(gripper_G.size());
  for (std::size_t i = 0; i < probes.size(); ++i) probes[i].part = i == 0 ? "palm" : "finger";
  std::vector<Probe> arm_probes;
  const auto test_sample = [&](const Sample& s) {
    Hit hit;
    const auto query = [&](Probe& probe, const std::string& part) {
      ProbeCallback cb;
      cb.probe = &probe.object;
      cb.ignore = target_object;
      cb.tolerance = params.contact_tolerance;
      cb.m_collisionFilterGroup = kGroupGripper;
      cb.m_collisionFilterMask = kGroupObject | kGroupBin;
      w.world.contactTest(&probe.object, cb);
      if (cb.deepest != nullptr && (hit.what == nullptr || cb.depth > hit.depth)) hit = {cb.deepest, cb.depth, part};
    };
    for (std::size_t i = 0; i < probes.size(); ++i) {
      probes[i].set(gripper_G[i].transformed(s.X_WG));
      query(probes[i], probes[i].part);
    }
    if (arm_probes.size() < s.arm_W.size()) arm_probes.resize(s.arm_W.size());
    for (std::size_t i = 0; i < s.arm_W.size(); ++i) {
      arm_probes[i].set(s.arm_W[i]);
      query(arm_probes[i], "link_" + std::to_string(i));
    }
    return hit;
  };
  // Before the grasp closes a capturable target may be touched; after closing it rides in the
  // hand, so the sweep ignores it throughout (its own contacts while lifting are not checked).
  std::size_t hit_sample = samples.size();
  Hit hit;
  const std::size_t sweep_end = target >= 0 ? samples.size() : grasp_sample + 1;
  w.world.getDispatchInfo().m_enableSatConvex = true;
  for (std::size_t i = 0; i < sweep_end; ++i) {
    hit = test_sample(samples[i]);
    if (hit.what != nullptr) {
      hit_sample = i;
      break;
    }
  }
  w.world.getDispatchInfo().m_enableSatConvex = false;

  std::ostringstream detail;
  if (hit_sample < samples.size()) {
    outcome.kind = PickOutcome::kCollision;
    outcome.hit_part = hit.part;
    outcome.penetration = hit.depth;
    outcome.at_fraction = samples[hit_sample].fraction;
    outcome.grasped = samples[hit_sample].lift ? target : -1;
    if (hit.what->getUserIndex2() == kKindBin) {
      outcome.hit_bin = true;
    } else {
      outcome.hit_object = hit.what->getUserIndex();
    }
    detail << to_string(outcome.kind) << ": " << hit.part << " hit "
           << (outcome.hit_bin ? std::string("the bin") : "object " + std::to_string(outcome.hit_object)) << " at fraction "
           << outcome.at_fraction << " (depth " << hit.depth << " m)";
    // The arm does not stop instantly: the gripper pushes on for push_distance with physics.
    std::vector<std::unique_ptr<btDefaultMotionState>> states;
    std::vector<std::unique_ptr<btRigidBody>> kinematic;
    const auto boxes_at = [&](const Sample& s) {
      std::vector<OrientedBox> boxes;
      for (const auto& g : gripper_G) boxes.push_back(g.transformed(s.X_WG));
      boxes.insert(boxes.end(), s.arm_W.begin(), s.arm_W.end());
      return boxes;
    };
    std::vector<std::unique_ptr<btBoxShape>> shapes;
    const std::vector<OrientedBox> first = boxes_at(samples[hit_sample]);
    for (const auto& box : first) {
      shapes.push_back(std::make_unique<btBoxShape>(to_bt(box.half_extents)));
      shapes.back()->setMargin(static_cast<btScalar>(std::min(0.0005, 0.5 * box.half_extents.minCoeff())));
      states.push_back(std::make_unique<btDefaultMotionState>(to_bt(box.X_AB)));
      btRigidBody::btRigidBodyConstructionInfo ci(0, states.back().get(), shapes.back().get());
      ci.m_friction = static_cast<btScalar>(w.scene.drop.friction);
      kinematic.push_back(std::make_unique<btRigidBody>(ci));
      kinematic.back()->setCollisionFlags(kinematic.back()->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      kinematic.back()->setActivationState(DISABLE_DEACTIVATION);
      kinematic.back()->setUserIndex2(kKindGripper);
      // The target in hand during a lift is carried, not pushed: keep the probes off it.
      w.world.addRigidBody(kinematic.back().get(), kGroupGripper, kGroupObject);
    }
    w.activate_all();
    double pushed = 0.0;
    for (std::size_t i = hit_sample + 1; i < samples.size() && pushed < params.push_distance; ++i) {
      pushed += (samples[i].X_WG.translation() - samples[i - 1].X_WG.translation()).norm();
      const std::vector<OrientedBox> boxes = boxes_at(samples[i]);
      for (std::size_t k = 0; k < kinematic.size() && k < boxes.size(); ++k) states[k]->setWorldTransform(to_bt(boxes[k].X_AB));
      w.step();
    }
    for (auto& k : kinematic) w.world.removeRigidBody(k.get());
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
  }
  outcome.resettle = w.settle();
  outcome.detail = detail.str();
  spdlog::debug("sim: {}", outcome.detail);
  return outcome;
}

}  // namespace binpick::sim
