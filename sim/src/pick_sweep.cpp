// The swept-gripper collision test of pick execution: samples, probes, the push after a contact.
#include "pick_sweep.hpp"

#include "binpick/core/error.hpp"
#include "bullet_conversions.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace binpick::sim {

using sim_detail::to_bt;
using sim_detail::to_eigen;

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

void check_plan(const PickPlan& plan, const GripperModel& gripper) {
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
}

namespace {

/// Collects the deepest penetration per collision object touched by a probe.
struct ProbeCallback : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* probe = nullptr;
  const btCollisionObject* ignore = nullptr;
  const btCollisionObject* deepest = nullptr;
  double depth = 0.0;
  double tolerance = 0.0;
  /// A finger probe (-1: the -y finger, +1: the +y finger, 0: palm or link) and, when
  /// inner_depth > 0, the gripper's rotation: contacts of a part pressing on the finger's inner
  /// face from between the fingers, up to inner_depth, are not hits.
  int side = 0;
  double inner_depth = 0.0;
  Eigen::Matrix3d R_GW = Eigen::Matrix3d::Identity();
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int, const btCollisionObjectWrapper* w1,
                           int, int) override {
    const bool probe_is_a = w0->getCollisionObject() == probe;
    const btCollisionObject* other = probe_is_a ? w1->getCollisionObject() : w0->getCollisionObject();
    if (other == ignore || other->getUserIndex2() == kKindGripper) return 0;
    const double d = -static_cast<double>(cp.getDistance());
    if (side != 0 && inner_depth > 0.0 && d <= inner_depth && other->getUserIndex2() == kKindObject) {
      // m_normalWorldOnB points from B to A: here turned to point from the part to the finger.
      const Eigen::Vector3d n_W = to_eigen(cp.m_normalWorldOnB) * (probe_is_a ? 1.0 : -1.0);
      // Within 45° of the closing axis, pushing the finger outwards: the part is between the jaws.
      if (side * (R_GW * n_W).y() > std::cos(M_PI / 4)) return 0;
    }
    // Ties go to the lower (bin before object, then lower id) for a deterministic answer.
    if (d > tolerance && (deepest == nullptr || d > depth)) {
      deepest = other;
      depth = d;
    }
    return 0;
  }
};

}  // namespace

/// A probe box: a collision object that is never added to the world, only queried.
struct Sweep::Probe {
  std::unique_ptr<btBoxShape> shape;
  btCollisionObject object;
  std::string part;
  int side = 0;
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

Sweep::Sweep(World::Impl& world, const GripperModel& gripper, double opening, const btCollisionObject* ignore, double tolerance,
             double inner_depth)
    : world_(world),
      gripper_G_(gripper_boxes_G(gripper, opening)),
      ignore_(ignore),
      tolerance_(tolerance),
      inner_depth_(inner_depth) {
  for (std::size_t i = 0; i < gripper_G_.size(); ++i) {
    probes_.push_back(std::make_unique<Probe>());
    probes_.back()->part = i == 0 ? "palm" : "finger";
    probes_.back()->side = i == 0 ? 0 : i == 1 ? -1 : 1;
  }
}

Sweep::~Sweep() = default;

Hit Sweep::test(const Sample& s) {
  Hit hit;
  const Eigen::Matrix3d R_GW = s.X_WG.linear().transpose();
  const auto query = [&](Probe& probe, const std::string& part) {
    ProbeCallback cb;
    cb.probe = &probe.object;
    cb.ignore = ignore_;
    cb.tolerance = tolerance_;
    cb.side = probe.side;
    cb.inner_depth = inner_depth_;
    cb.R_GW = R_GW;
    cb.m_collisionFilterGroup = kGroupGripper;
    cb.m_collisionFilterMask = kGroupObject | kGroupBin;
    world_.world.contactTest(&probe.object, cb);
    if (cb.deepest != nullptr && (hit.what == nullptr || cb.depth > hit.depth)) hit = {cb.deepest, cb.depth, part};
  };
  for (std::size_t i = 0; i < probes_.size(); ++i) {
    probes_[i]->set(gripper_G_[i].transformed(s.X_WG));
    query(*probes_[i], probes_[i]->part);
  }
  while (arm_probes_.size() < s.arm_W.size()) arm_probes_.push_back(std::make_unique<Probe>());
  for (std::size_t i = 0; i < s.arm_W.size(); ++i) {
    arm_probes_[i]->set(s.arm_W[i]);
    query(*arm_probes_[i], "link_" + std::to_string(i));
  }
  return hit;
}

std::vector<OrientedBox> Sweep::boxes_at(const Sample& s) const {
  std::vector<OrientedBox> boxes;
  for (const auto& g : gripper_G_) boxes.push_back(g.transformed(s.X_WG));
  boxes.insert(boxes.end(), s.arm_W.begin(), s.arm_W.end());
  return boxes;
}

void record_collision(const Hit& hit, const Sample& sample, PickOutcome& outcome, std::ostream& detail) {
  outcome.kind = PickOutcome::kCollision;
  outcome.hit_part = hit.part;
  outcome.penetration = hit.depth;
  outcome.at_fraction = sample.fraction;
  if (hit.what->getUserIndex2() == kKindBin) {
    outcome.hit_bin = true;
  } else {
    outcome.hit_object = hit.what->getUserIndex();
  }
  detail << to_string(outcome.kind) << ": " << hit.part << " hit "
         << (outcome.hit_bin ? std::string("the bin") : "object " + std::to_string(outcome.hit_object)) << " at fraction "
         << outcome.at_fraction << " (depth " << hit.depth << " m)";
}

void push_on(World::Impl& w, const Sweep& sweep, const std::vector<Sample>& samples, std::size_t hit_sample,
             double push_distance) {
  std::vector<std::unique_ptr<btDefaultMotionState>> states;
  std::vector<std::unique_ptr<btRigidBody>> kinematic;
  std::vector<std::unique_ptr<btBoxShape>> shapes;
  const std::vector<OrientedBox> first = sweep.boxes_at(samples[hit_sample]);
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
  for (std::size_t i = hit_sample + 1; i < samples.size() && pushed < push_distance; ++i) {
    pushed += (samples[i].X_WG.translation() - samples[i - 1].X_WG.translation()).norm();
    const std::vector<OrientedBox> boxes = sweep.boxes_at(samples[i]);
    for (std::size_t k = 0; k < kinematic.size() && k < boxes.size(); ++k) states[k]->setWorldTransform(to_bt(boxes[k].X_AB));
    w.step();
  }
  for (auto& k : kinematic) w.world.removeRigidBody(k.get());
}

}  // namespace binpick::sim
