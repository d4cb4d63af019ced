// World::execute_pick in physical mode: the approach swept as in the kinematic mode, then the hand
// as kinematic bodies in the world: jaws that close, a grip held within the pads' friction limit,
// and a lift the world steps through (the held part meets the bin and its neighbours).
#include "binpick/core/error.hpp"
#include "bullet_conversions.hpp"
#include "pick_sweep.hpp"
#include "world_impl.hpp"

#include <Eigen/Geometry>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <sstream>

namespace binpick::sim {

using sim_detail::to_bt;
using sim_detail::to_eigen;

namespace {

/// A part that rose this much with the held one at the end of the lift came up with it.
constexpr double kEntangledRise = 0.02;  // m
/// Hand bodies are kinematic: a contact deeper than the solver's slop (World: m_linearSlop, the
/// depth Bullet leaves resting contacts at) means the hand is pressing into something.
constexpr double kHandContactSlop = 0.0005;  // m
/// A contact pressing on the held part harder than this many times its weight is a collision:
/// resting on a neighbour or dragging one along takes about its weight, an impact far more.
constexpr double kCarriedForceFactor = 2.0;
/// Contacts the held part rests in when the lift starts (the floor, parts below it) are no strike,
/// and the grip's load is not judged while it still touches one of them, until the hand has risen
/// this far: while they let go, the rigid grip and the resting contacts (two hard constraints on
/// one body) share its weight and the pile's reaction in no determined way, so the solver's split
/// says nothing about the pads. The hand is still accelerating when it has risen 1 cm (at 4 m/s^2
/// to 0.5 m/s it accelerates over 3 cm), so the grip is judged under m (g + a) all the same.
constexpr double kRestingContactGrace = 0.01;  // m
/// Pad compliance: the part's hull vertices within this distance of its closest approach to a pad
/// span the contact patch.
constexpr double kPadCompliance = 0.001;  // m
/// A finger stops on a contact whose normal pushes it back within 60° of its closing direction.
constexpr double kTouchCosine = 0.5;

/// The hand as kinematic bodies: palm, finger -y, finger +y, then the arm links.
class Hand {
 public:
  Hand(World::Impl& w, const GripperModel& gripper, double opening, const Pose& X_WG, const std::vector<OrientedBox>& arm_W)
      : w_(w), gripper_(gripper) {
    gap[0] = gap[1] = 0.5 * opening;
    X_WG_ = X_WG;
    const std::vector<OrientedBox> boxes = boxes_W(X_WG, arm_W);
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      auto shape = std::make_unique<btBoxShape>(to_bt(boxes[i].half_extents));
      shape->setMargin(static_cast<btScalar>(std::min(0.0005, 0.5 * boxes[i].half_extents.minCoeff())));
      auto state = std::make_unique<btDefaultMotionState>(to_bt(boxes[i].X_AB));
      btRigidBody::btRigidBodyConstructionInfo ci(0, state.get(), shape.get());
      ci.m_friction = static_cast<btScalar>(i == 1 || i == 2 ? gripper.finger_friction : w.scene.drop.friction);
      auto body = std::make_unique<btRigidBody>(ci);
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
      body->setUserIndex(static_cast<int>(i));
      body->setUserIndex2(kKindGripper);
      w.world.addRigidBody(body.get(), kGroupGripper, kGroupObject | kGroupBin);
      shapes_.push_back(std::move(shape));
      states_.push_back(std::move(state));
      bodies_.push_back(std::move(body));
    }
  }
  ~Hand() {
    for (auto& b : bodies_) w_.world.removeRigidBody(b.get());
  }
  Hand(const Hand&) = delete;
  Hand& operator=(const Hand&) = delete;

  /// Places the hand (with the fingers at gap[]) for the next step.
  void move(const Pose& X_WG, const std::vector<OrientedBox>& arm_W) {
    X_WG_ = X_WG;
    const std::vector<OrientedBox> boxes = boxes_W(X_WG, arm_W);
    for (std::size_t i = 0; i < bodies_.size() && i < boxes.size(); ++i) states_[i]->setWorldTransform(to_bt(boxes[i].X_AB));
  }
  [[nodiscard]] btRigidBody* palm() const { return bodies_[0].get(); }
  [[nodiscard]] std::vector<const btRigidBody*> bodies() const {
    std::vector<const btRigidBody*> out;
    for (const auto& b : bodies_) out.push_back(b.get());
    return out;
  }
  [[nodiscard]] btRigidBody* finger(int side) const { return bodies_[side < 0 ? 1 : 2].get(); }
  [[nodiscard]] const Pose& X_WG() const { return X_WG_; }
  static std::string part_name(int index) {
    return index == 0 ? "palm" : index <= 2 ? "finger" : "link_" + std::to_string(index - 3);
  }
  /// Inner face of finger -y (gap[0]) and +y (gap[1]) from the grasp centre along y_G (m).
  double gap[2] = {0.0, 0.0};

 private:
  std::vector<OrientedBox> boxes_W(const Pose& X_WG, const std::vector<OrientedBox>& arm_W) const {
    std::vector<OrientedBox> boxes;
    const std::vector<OrientedBox> minus = gripper_boxes_G(gripper_, 2.0 * gap[0]);
    const std::vector<OrientedBox> plus = gripper_boxes_G(gripper_, 2.0 * gap[1]);
    boxes.push_back(minus[0].transformed(X_WG));
    boxes.push_back(minus[1].transformed(X_WG));
    boxes.push_back(plus[2].transformed(X_WG));
    boxes.insert(boxes.end(), arm_W.begin(), arm_W.end());
    return boxes;
  }
  World::Impl& w_;
  const GripperModel& gripper_;
  Pose X_WG_ = Pose::Identity();
  std::vector<std::unique_ptr<btBoxShape>> shapes_;
  std::vector<std::unique_ptr<btDefaultMotionState>> states_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
};

/// What finger `side` (-1, +1) presses on now (a contact within `reach` of touching, its normal
/// against the closing): an object id, -2 for the bin, -1 for nothing.
int finger_touch(const World::Impl& w, const btRigidBody* finger, int side, const Eigen::Matrix3d& R_GW, double reach = 0.0) {
  int touched = -1;
  double deepest = 0.0;
  for (int m = 0; m < w.dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *w.dispatcher.getManifoldByIndexInternal(m);
    const bool finger_is_a = manifold.getBody0() == finger;
    if (!finger_is_a && manifold.getBody1() != finger) continue;
    const btCollisionObject* other = finger_is_a ? manifold.getBody1() : manifold.getBody0();
    if (other->getUserIndex2() == kKindGripper) continue;
    for (int c = 0; c < manifold.getNumContacts(); ++c) {
      const btManifoldPoint& p = manifold.getContactPoint(c);
      const double depth = -static_cast<double>(p.getDistance());
      if (depth < -reach) continue;
      // m_normalWorldOnB points from B to A: here from the other body to the finger.
      const Eigen::Vector3d n_W = to_eigen(p.m_normalWorldOnB) * (finger_is_a ? 1.0 : -1.0);
      if (side * (R_GW * n_W).y() < kTouchCosine) continue;
      if (touched == -1 || depth > deepest) {
        deepest = depth;
        touched = other->getUserIndex2() == kKindBin ? -2 : other->getUserIndex();
      }
    }
  }
  return touched;
}

/// The contact patch of one pad on the held part: where the part's hull comes within the pad
/// compliance of its closest approach to the pad plane, clipped to the pad.
struct Patch {
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  double mean_radius = 0.0;  ///< mean distance of the patch's area from its centre (m)
  double area = 0.0;
};

std::vector<Eigen::Vector2d> clip_to_rectangle(std::vector<Eigen::Vector2d> poly, const Eigen::Vector2d& lo,
                                               const Eigen::Vector2d& hi) {
  // Sutherland-Hodgman against the four sides; the input is convex, so is the output.
  for (int edge = 0; edge < 4 && !poly.empty(); ++edge) {
    const int axis = edge / 2;
    const bool lower = edge % 2 == 0;
    const double bound = lower ? lo[axis] : hi[axis];
    const auto inside = [&](const Eigen::Vector2d& p) { return lower ? p[axis] >= bound : p[axis] <= bound; };
    std::vector<Eigen::Vector2d> out;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d& a = poly[i];
      const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
      if (inside(a)) out.push_back(a);
      if (inside(a) != inside(b)) {
        const double t = (bound - a[axis]) / (b[axis] - a[axis]);
        out.push_back(a + t * (b - a));
      }
    }
    poly = std::move(out);
  }
  return poly;
}

/// Area, centroid and mean distance from the centroid of a convex polygon (counter-clockwise).
void polygon_moments(const std::vector<Eigen::Vector2d>& poly, double& area, Eigen::Vector2d& centre, double& mean_radius) {
  area = 0.0;
  centre = Eigen::Vector2d::Zero();
  mean_radius = 0.0;
  const auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
    const double t = 0.5 * cross(poly[i] - poly[0], poly[i + 1] - poly[0]);
    area += t;
    centre += t * (poly[0] + poly[i] + poly[i + 1]) / 3.0;
  }
  if (area <= 0.0) return;
  centre /= area;
  // The fan from the centroid, each triangle split into n^2 equal triangles evaluated at their
  // centroids (exact to a fraction of a percent for the pads' patches).
  constexpr int n = 6;
  double weighted = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d u = (poly[i] - centre) / n, v = (poly[(i + 1) % poly.size()] - centre) / n;
    const double t = 0.5 * std::abs(cross(u, v)) * n * n;
    double sum = 0.0;
    for (int r = 0; r < n; ++r) {
      for (int s = 0; r + s < n; ++s) {
        sum += ((r + 1.0 / 3) * u + (s + 1.0 / 3) * v).norm();
        if (r + s + 1 < n) sum += ((r + 2.0 / 3) * u + (s + 2.0 / 3) * v).norm();
      }
    }
    weighted += t * sum / (n * n);
  }
  mean_radius = weighted / area;
}

Patch pad_patch(const ModelShape& shape, const Pose& X_WO, const Pose& X_WG, const GripperModel& gripper, int side, double gap) {
  const Pose X_GO = X_WG.inverse() * X_WO;
  std::vector<Eigen::Vector3d> q_G;
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& p_O : shape.points_O) {
    q_G.push_back(X_GO * p_O);
    nearest = std::min(nearest, gap - side * q_G.back().y());
  }
  std::vector<Eigen::Vector2d> flat;  // (x, z) in G
  for (const auto& q : q_G)
    if (gap - side * q.y() <= nearest + kPadCompliance) flat.emplace_back(q.x(), q.z());
  const Eigen::Vector3d& f = gripper.finger_half_extents;
  const Eigen::Vector2d lo(-f.x(), gripper.finger_reach - 2.0 * f.z()), hi(f.x(), gripper.finger_reach);
  const std::vector<Eigen::Vector2d> poly = clip_to_rectangle(convex_hull_2d(flat), lo, hi);
  Patch patch;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  polygon_moments(poly, patch.area, centre, patch.mean_radius);
  if (patch.area <= 1e-10) {
    // A line or a point: the pad presses on an edge (mean distance L / 4 along it) or a corner.
    patch.area = 0.0;
    patch.mean_radius = 0.0;
    const std::vector<Eigen::Vector2d>& ends = poly.empty() ? flat : poly;
    double length = -1.0;
    for (std::size_t i = 0; i < ends.size(); ++i) {
      for (std::size_t j = i; j < ends.size(); ++j) {
        if ((ends[i] - ends[j]).norm() <= length) continue;
        length = (ends[i] - ends[j]).norm();
        centre = 0.5 * (ends[i] + ends[j]);
      }
    }
    patch.mean_radius = 0.25 * std::max(0.0, length);
  }
  patch.centre_W = X_WG * Eigen::Vector3d(centre.x(), side * gap, centre.y());
  return patch;
}

/// A box in the world: a hand body, or the bounding box of one convex part of a body in that part's frame.
struct PartBox {
  btTransform X_WA;
  btVector3 half;
  void aabb(btVector3& lo, btVector3& hi) const {
    const btMatrix3x3 abs_R = X_WA.getBasis().absolute();
    const btVector3 extent(abs_R[0].dot(half), abs_R[1].dot(half), abs_R[2].dot(half));
    lo = X_WA.getOrigin() - extent;
    hi = X_WA.getOrigin() + extent;
  }
  /// The boxes come within `reach` of each other, or might: the separating-axis test on the 15
  /// axes of two boxes, each side's extent grown by `reach` (conservative at edges and corners).
  [[nodiscard]] bool within(const PartBox& other, btScalar reach) const {
    const btMatrix3x3& A = X_WA.getBasis();
    const btMatrix3x3& B = other.X_WA.getBasis();
    const btVector3 d = other.X_WA.getOrigin() - X_WA.getOrigin();
    const auto separated = [&](const btVector3& axis) {
      const btScalar length = axis.length();
      if (length < btScalar(1e-6)) return false;  // parallel edges: the face axes decide
      btScalar ra = 0, rb = 0;
      for (int i = 0; i < 3; ++i) {
        ra += half[i] * btFabs(A.getColumn(i).dot(axis));
        rb += other.half[i] * btFabs(B.getColumn(i).dot(axis));
      }
      return btFabs(d.dot(axis)) > ra + rb + reach * length;
    };
    for (int i = 0; i < 3; ++i)
      if (separated(A.getColumn(i)) || separated(B.getColumn(i))) return false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (separated(A.getColumn(i).cross(B.getColumn(j)))) return false;
    return true;
  }
};

/// The bounding boxes of a body's convex parts, in the world.
void part_boxes(const btCollisionObject& body, std::vector<PartBox>& out) {
  const auto* compound = static_cast<const btCompoundShape*>(body.getCollisionShape());
  const btTransform& X_WB = body.getWorldTransform();
  for (int i = 0; i < compound->getNumChildShapes(); ++i) {
    btVector3 lo, hi;
    compound->getChildShape(i)->getAabb(btTransform::getIdentity(), lo, hi);
    btTransform X_WC = X_WB * compound->getChildTransform(i);
    X_WC.setOrigin(X_WC * (0.5 * (lo + hi)));
    out.push_back({X_WC, 0.5 * (hi - lo)});
  }
}

/// Steps the world while the hand works in it. Only what the pick can move is simulated: the rest
/// of the settled pile is held fixed (World::Impl::freeze, as settle() holds quiet bodies) until
/// the hand, the held part or a moving body comes near it, then thawed. A body the hand has passed
/// that is still where it rested goes back to being held (the rule of hold_rest, applied at every
/// step), and what the pile does after the hand has gone is settled only for the bodies that moved.
class PickStepper {
 public:
  PickStepper(World::Impl& w, const Hand& hand)
      : w_(w), hand_(hand), start_(poses()), window_steps_(std::max(1, static_cast<int>(std::ceil(
                                                                             w.scene.drop.settle_window / w.scene.drop.time_step)))) {}

  /// Freezes every body but those the hand may reach and what rests on them.
  void hold_rest() {
    std::vector<char> keep = near(nullptr);
    // A lifted part carries what lies on it, up the pile.
    const std::vector<std::pair<int, int>> rests = w_.resting_pairs();
    for (bool changed = true; changed;) {
      changed = false;
      for (const auto& [upper, lower] : rests) {
        if (keep[static_cast<std::size_t>(lower)] && !keep[static_cast<std::size_t>(upper)]) {
          keep[static_cast<std::size_t>(upper)] = 1;
          changed = true;
        }
      }
    }
    for (auto& body : w_.bodies)
      if (body.rigid && !keep[static_cast<std::size_t>(body.id)]) w_.freeze(body);
  }

  /// One step: fixed bodies the hand or the held part may reach in it are thawed first, those a
  /// moving body pushes, carries or is about to hit after it; then bodies out of reach that are
  /// still where they rested are held again.
  void step(const btCollisionObject* held) {
    const std::vector<char> wake = near(held);
    for (auto& body : w_.bodies)
      if (wake[static_cast<std::size_t>(body.id)]) w_.thaw(body);
    w_.thaw_threatened(held);
    w_.step();
    w_.thaw_disturbed();
    hold_unmoved(held);
    history_.push_back(poses());
    if (history_.size() > static_cast<std::size_t>(window_steps_) + 1) history_.pop_front();
  }

  /// Before the hand lets go: the bodies the resettle must simulate. A dynamic body counts unless
  /// settle()'s own test finds it at rest (net motion over the last window below the thresholds;
  /// a pick shorter than a window: still where it rested and slower than the thresholds); bodies
  /// touching the hand or the held part count always (they lose a support or a push).
  void end(const btCollisionObject* held) {
    const std::vector<char> touching_hand = near(held, 0.0f);
    const bool window = history_.size() == static_cast<std::size_t>(window_steps_) + 1;
    seeds_.clear();
    for (const auto& body : w_.bodies) {
      if (!body.rigid || body.frozen) continue;
      const auto i = static_cast<std::size_t>(body.id);
      const bool at_rest = window ? !moved(body, history_.front()[i]) : unmoved(body);
      if (body.rigid.get() == held || touching_hand[i] || !at_rest) seeds_.push_back(body.id);
    }
  }

  /// After the hand has left: the bodies end() chose (and what they can move) settle, the rest
  /// starts fixed where it rested (settle()'s resume from rest); `removed` leave the bin first.
  SettleReport resettle(const std::vector<int>& removed) {
    w_.thaw_all();
    w_.at_rest = true;
    w_.disturbed = seeds_;
    for (int id : removed) w_.remove(id);
    return w_.settle();
  }

 private:
  std::vector<btTransform> poses() const {
    std::vector<btTransform> out(w_.bodies.size(), btTransform::getIdentity());
    for (const auto& body : w_.bodies)
      if (body.rigid) out[static_cast<std::size_t>(body.id)] = body.rigid->getWorldTransform();
    return out;
  }
  /// settle()'s test: moved more than drop.settle_linear / settle_angular allow over a window since `from`.
  bool moved(const Body& body, const btTransform& from) const {
    const DropParams& d = w_.scene.drop;
    const double window = window_steps_ * d.time_step;
    const btTransform& now = body.rigid->getWorldTransform();
    btQuaternion q;
    (from.getBasis().transpose() * now.getBasis()).getRotation(q);
    const double angle = q.getAngle();
    return (now.getOrigin() - from.getOrigin()).length() > d.settle_linear * window ||
           std::min(angle, 2 * M_PI - angle) > d.settle_angular * window;
  }
  /// Where it rested when the pick began (within settle()'s allowance for a window) and slower than
  /// the settle thresholds (the bodies' sleeping thresholds) now.
  bool unmoved(const Body& body) const {
    const DropParams& d = w_.scene.drop;
    const btRigidBody& r = *body.rigid;
    return !moved(body, start_[static_cast<std::size_t>(body.id)]) && r.getLinearVelocity().length() < d.settle_linear &&
           r.getAngularVelocity().length() < d.settle_angular;
  }
  /// Freezes dynamic bodies out of the hand's reach that are still where they rested and rest
  /// only on the bin and held bodies (World::Impl::freeze_quiet: a body on a moving one stays dynamic).
  void hold_unmoved(const btCollisionObject* held) {
    const std::vector<char> reach = near(held);
    std::vector<int> movers;
    bool any = false;
    for (const auto& body : w_.bodies) {
      if (!body.rigid || body.frozen) continue;
      const bool keep = body.rigid.get() == held || reach[static_cast<std::size_t>(body.id)] || !unmoved(body);
      if (keep) {
        movers.push_back(body.id);
      } else {
        any = true;
      }
    }
    if (any) w_.freeze_quiet(movers);
  }
  /// Bodies that come within `reach` of a hand body or the held part: a box of one of their convex
  /// parts (the part's own bounding box, turned with it) within `reach` of a hand box or a box of
  /// the held part's parts. The default is ahead of the hand at the lift's top speed over a step
  /// (2 mm at 0.5 m/s and 240 Hz), with room. Boxes of the parts, not of the bodies: a tilted
  /// casting's world box holds several neighbours it is nowhere near.
  std::vector<char> near(const btCollisionObject* held, btScalar reach = 0.005f) const {
    std::vector<PartBox> movers;
    for (const btRigidBody* b : hand_.bodies()) {
      const auto* box = static_cast<const btBoxShape*>(b->getCollisionShape());
      movers.push_back({b->getWorldTransform(), box->getHalfExtentsWithMargin()});
    }
    if (held != nullptr) part_boxes(*held, movers);
    btVector3 lo_all(BT_LARGE_FLOAT, BT_LARGE_FLOAT, BT_LARGE_FLOAT), hi_all = -lo_all;
    for (const PartBox& m : movers) {
      btVector3 lo, hi;
      m.aabb(lo, hi);
      lo_all.setMin(lo);
      hi_all.setMax(hi);
    }
    const btVector3 pad(reach, reach, reach);
    lo_all -= pad;
    hi_all += pad;
    std::vector<char> out(w_.bodies.size(), 0);
    std::vector<PartBox> parts;
    for (const auto& body : w_.bodies) {
      if (!body.rigid || body.rigid.get() == held) continue;
      btVector3 lo, hi;
      body.rigid->getAabb(lo, hi);
      if (lo.x() > hi_all.x() || hi.x() < lo_all.x() || lo.y() > hi_all.y() || hi.y() < lo_all.y() || lo.z() > hi_all.z() ||
          hi.z() < lo_all.z())
        continue;
      parts.clear();
      part_boxes(*body.rigid, parts);
      bool hit = false;
      for (std::size_t i = 0; i < parts.size() && !hit; ++i)
        for (std::size_t j = 0; j < movers.size() && !hit; ++j) hit = parts[i].within(movers[j], reach);
      out[static_cast<std::size_t>(body.id)] = hit ? 1 : 0;
    }
    return out;
  }

  World::Impl& w_;
  const Hand& hand_;
  std::vector<btTransform> start_;  ///< poses when the pick began (the pile at rest)
  int window_steps_;
  std::deque<std::vector<btTransform>> history_;  ///< poses after each of the last window_steps_ + 1 steps
  std::vector<int> seeds_;
};

/// The grip on a part: a rigid constraint to the palm standing for the pads' friction, and the
/// soft-finger limit it holds within.
class Grip {
 public:
  Grip(World::Impl& w, Hand& hand, int target, const GripperModel& gripper) : w_(w), hand_(hand), target_(target) {
    Body& body = w.bodies[static_cast<std::size_t>(target)];
    part_ = body.rigid.get();
    const ModelShape& shape = w.shapes[static_cast<std::size_t>(body.model)];
    weight_ = shape.mass * 9.81;
    const Pose X_WO = w.X_WO(body);
    const Patch a = pad_patch(shape, X_WO, hand.X_WG(), gripper, -1, hand.gap[0]);
    const Patch b = pad_patch(shape, X_WO, hand.X_WG(), gripper, 1, hand.gap[1]);
    const double mu_F = gripper.finger_friction * gripper.grip_force;
    force_limit_ = 2.0 * mu_F;
    torque_limit_ = mu_F * (a.mean_radius + b.mean_radius);
    patch_radius_[0] = a.mean_radius;
    patch_radius_[1] = b.mean_radius;
    centre_P_ = sim_detail::to_bt(Eigen::Vector3d(0.5 * (a.centre_W + b.centre_W)));
    centre_P_ = hand.palm()->getWorldTransform().inverse() * centre_P_;
    // The pads press on the part: no finger contacts while it is held (they would fight the
    // grip constraint). The pairs' manifolds go too, or their last points would stay in the solve.
    btOverlappingPairCache* cache = w.broadphase.getOverlappingPairCache();
    for (int side : {-1, 1}) {
      part_->setIgnoreCollisionCheck(hand.finger(side), true);
      cache->removeOverlappingPair(part_->getBroadphaseHandle(), hand.finger(side)->getBroadphaseHandle(), &w.dispatcher);
    }
    const btTransform frame_in_palm = hand.palm()->getWorldTransform().inverse() * part_->getWorldTransform();
    constraint_ = std::make_unique<btFixedConstraint>(*hand.palm(), *part_, frame_in_palm, btTransform::getIdentity());
    constraint_->setJointFeedback(&feedback_);
    constraint_->enableFeedback(true);
    w.world.addConstraint(constraint_.get(), true);
    part_->setActivationState(DISABLE_DEACTIVATION);
  }
  ~Grip() { release(); }
  Grip(const Grip&) = delete;
  Grip& operator=(const Grip&) = delete;

  /// Lets go of the part: the constraint goes, the fingers touch it again.
  void release() {
    if (!constraint_) return;
    w_.world.removeConstraint(constraint_.get());
    constraint_.reset();
    for (int side : {-1, 1}) part_->setIgnoreCollisionCheck(hand_.finger(side), false);
    part_->forceActivationState(ACTIVE_TAG);
    part_->activate(true);
  }
  /// The load of the last step on the soft-finger limit: > 1 = beyond it (the part slips).
  [[nodiscard]] double load() const {
    double tangential = 0.0, twist = 0.0;
    return load(tangential, twist);
  }
  /// Also the tangential force (N) and the twist about the jaw axis (N m) the grip held.
  double load(double& tangential, double& twist) const {
    const btVector3 jaw = hand_.palm()->getWorldTransform().getBasis().getColumn(1);
    const btVector3 f = feedback_.m_appliedForceBodyB;
    const btVector3 centre = hand_.palm()->getWorldTransform() * centre_P_;
    // The constraint's wrench on the part, moved from its centre of mass to the grasp centre.
    const btVector3 torque = feedback_.m_appliedTorqueBodyB + (part_->getWorldTransform().getOrigin() - centre).cross(f);
    tangential = static_cast<double>((f - f.dot(jaw) * jaw).length());
    twist = std::abs(static_cast<double>(torque.dot(jaw)));
    const double f_ratio = tangential / force_limit_;
    const double t_ratio = torque_limit_ > 0.0 ? twist / torque_limit_ : (twist > 1e-9 ? 1e9 : 0.0);
    return std::sqrt(f_ratio * f_ratio + t_ratio * t_ratio);
  }
  [[nodiscard]] double weight() const { return weight_; }
  [[nodiscard]] int target() const { return target_; }
  [[nodiscard]] const btRigidBody* part() const { return part_; }
  [[nodiscard]] double force_limit() const { return force_limit_; }
  [[nodiscard]] double torque_limit() const { return torque_limit_; }
  [[nodiscard]] const double* patch_radius() const { return patch_radius_; }

 private:
  World::Impl& w_;
  Hand& hand_;
  int target_;
  btRigidBody* part_ = nullptr;
  double weight_ = 0.0;
  double force_limit_ = 0.0;
  double torque_limit_ = 0.0;
  double patch_radius_[2] = {0.0, 0.0};
  btVector3 centre_P_{0, 0, 0};  ///< grasp centre in the palm body's frame
  btJointFeedback feedback_{};
  std::unique_ptr<btFixedConstraint> constraint_;
};

/// The deepest contact of a hand body with anything but the held part, deeper than the slop.
struct HandHit {
  int part = -1;  ///< hand body index (0 palm, 1-2 fingers, 3+ links)
  int object = -1;
  bool bin = false;
  double depth = 0.0;
};

std::optional<HandHit> hand_hit(const World::Impl& w, const btCollisionObject* held) {
  std::optional<HandHit> hit;
  for (int m = 0; m < w.dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *w.dispatcher.getManifoldByIndexInternal(m);
    const btCollisionObject* a = manifold.getBody0();
    const btCollisionObject* b = manifold.getBody1();
    const bool a_hand = a->getUserIndex2() == kKindGripper, b_hand = b->getUserIndex2() == kKindGripper;
    if (a_hand == b_hand) continue;
    const btCollisionObject* hand = a_hand ? a : b;
    const btCollisionObject* other = a_hand ? b : a;
    if (other == held) continue;
    for (int c = 0; c < manifold.getNumContacts(); ++c) {
      const double depth = -static_cast<double>(manifold.getContactPoint(c).getDistance());
      if (depth <= kHandContactSlop || (hit && depth <= hit->depth)) continue;
      hit = HandHit{hand->getUserIndex(), other->getUserIndex2() == kKindBin ? -1 : other->getUserIndex(),
                    other->getUserIndex2() == kKindBin, depth};
    }
  }
  return hit;
}

/// The hardest push on the held part from the bin (`bin`) or from another part (N), when above `limit`.
struct CarriedHit {
  int object = -1;
  bool bin = false;
  double force = 0.0;
  double depth = 0.0;
};

/// What the held part touches now (within the slop), for carried_hit's `resting`.
std::vector<const btCollisionObject*> touching(const World::Impl& w, const btCollisionObject* held) {
  std::vector<const btCollisionObject*> out;
  for (int m = 0; m < w.dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *w.dispatcher.getManifoldByIndexInternal(m);
    if (manifold.getBody0() != held && manifold.getBody1() != held) continue;
    const btCollisionObject* other = manifold.getBody0() == held ? manifold.getBody1() : manifold.getBody0();
    for (int c = 0; c < manifold.getNumContacts(); ++c) {
      if (manifold.getContactPoint(c).getDistance() < static_cast<btScalar>(kHandContactSlop)) {
        out.push_back(other);
        break;
      }
    }
  }
  return out;
}

/// The held part touches (within the slop) one of `others` now.
bool touches_any(const World::Impl& w, const btCollisionObject* held, const std::vector<const btCollisionObject*>& others) {
  if (others.empty()) return false;
  for (const btCollisionObject* o : touching(w, held))
    if (std::find(others.begin(), others.end(), o) != others.end()) return true;
  return false;
}

std::optional<CarriedHit> carried_hit(const World::Impl& w, const btCollisionObject* held, double limit, bool bin,
                                      const std::vector<const btCollisionObject*>& resting) {
  std::optional<CarriedHit> hit;
  const double dt = w.scene.drop.time_step;
  for (int m = 0; m < w.dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *w.dispatcher.getManifoldByIndexInternal(m);
    const btCollisionObject* a = manifold.getBody0();
    const btCollisionObject* b = manifold.getBody1();
    if (a != held && b != held) continue;
    const btCollisionObject* other = a == held ? b : a;
    if (other->getUserIndex2() != (bin ? kKindBin : kKindObject)) continue;
    if (std::find(resting.begin(), resting.end(), other) != resting.end()) continue;
    double impulse = 0.0, depth = 0.0;
    for (int c = 0; c < manifold.getNumContacts(); ++c) {
      impulse += manifold.getContactPoint(c).getAppliedImpulse();
      depth = std::max(depth, -static_cast<double>(manifold.getContactPoint(c).getDistance()));
    }
    const double force = impulse / dt;
    if (force <= limit || (hit && force <= hit->force)) continue;
    hit = CarriedHit{other->getUserIndex2() == kKindBin ? -1 : other->getUserIndex(), other->getUserIndex2() == kKindBin, force,
                     depth};
  }
  return hit;
}

/// The lift as a time-parameterised path: trapezoidal speed along the waypoints' polyline.
class LiftPath {
 public:
  LiftPath(std::vector<Waypoint> waypoints, const ExecutionParams& params) : waypoints_(std::move(waypoints)) {
    cumulative_.push_back(0.0);
    for (std::size_t i = 1; i < waypoints_.size(); ++i)
      cumulative_.push_back(cumulative_.back() +
                            (waypoints_[i].X_WG.translation() - waypoints_[i - 1].X_WG.translation()).norm());
    length_ = cumulative_.back();
    accel_ = params.lift_acceleration;
    speed_ = std::min(params.lift_speed, std::sqrt(accel_ * length_));
    ramp_ = speed_ / accel_;
    duration_ = length_ > 0.0 ? 2.0 * ramp_ + (length_ - speed_ * ramp_) / speed_ : 0.0;
  }
  [[nodiscard]] double length() const { return length_; }
  [[nodiscard]] double duration() const { return duration_; }
  /// Distance along the path at time t (s).
  [[nodiscard]] double distance(double t) const {
    if (length_ <= 0.0) return 0.0;
    t = std::clamp(t, 0.0, duration_);
    if (t < ramp_) return 0.5 * accel_ * t * t;
    const double cruise_end = duration_ - ramp_;
    if (t <= cruise_end) return 0.5 * speed_ * ramp_ + speed_ * (t - ramp_);
    const double left = duration_ - t;
    return std::min(length_, length_ - 0.5 * accel_ * left * left);
  }
  /// Hand pose and arm boxes at distance s.
  void at(double s, Pose& X_WG, std::vector<OrientedBox>& arm_W) const {
    std::size_t i = 1;
    while (i + 1 < waypoints_.size() && cumulative_[i] < s) ++i;
    if (waypoints_.size() < 2) {
      X_WG = waypoints_.front().X_WG;
      arm_W = waypoints_.front().arm_boxes_W;
      return;
    }
    const double seg = cumulative_[i] - cumulative_[i - 1];
    const double u = seg > 0.0 ? std::clamp((s - cumulative_[i - 1]) / seg, 0.0, 1.0) : 1.0;
    X_WG = interpolate(waypoints_[i - 1].X_WG, waypoints_[i].X_WG, u);
    arm_W = interpolate_boxes(waypoints_[i - 1].arm_boxes_W, waypoints_[i].arm_boxes_W, u);
  }

 private:
  std::vector<Waypoint> waypoints_;
  std::vector<double> cumulative_;
  double length_ = 0.0, accel_ = 1.0, speed_ = 1.0, ramp_ = 0.0, duration_ = 0.0;
};

double lowest_point_z(const World::Impl& w, const Body& body) {
  const ModelShape& shape = w.shapes[static_cast<std::size_t>(body.model)];
  const Pose X_WO = w.X_WO(body);
  double low = std::numeric_limits<double>::infinity();
  for (const auto& p : shape.points_O) low = std::min(low, (X_WO * p).z());
  return low;
}

std::string touch_text(int touched) {
  return touched >= 0 ? "object " + std::to_string(touched) : touched == -2 ? std::string("the bin") : std::string("nothing");
}

}  // namespace

PickOutcome execute_physical(World::Impl& w, const PickPlan& plan, const GripperModel& gripper, const ExecutionParams& params) {
  PickOutcome outcome;
  outcome.mode = ExecutionMode::kPhysical;
  std::ostringstream detail;
  const double dt = w.scene.drop.time_step;
  const double approach_length = path_length(plan.approach);
  const double scale = approach_length > 0.0 ? 1.0 / approach_length : 1.0;

  // --- approach: the open gripper swept down to the grasp pose; every part is an obstacle, except
  // one pressing on a finger's inner face from between the fingers (the jaws close on it).
  std::vector<Sample> samples;
  sample_path(plan.approach, approach_length > 0.0 ? scale : 0.0, 0.0, false, params, samples);
  if (approach_length == 0.0) {
    for (auto& s : samples) s.fraction = 1.0;
  }
  {
    Sweep sweep(w, gripper, plan.jaw_opening, nullptr, params.contact_tolerance, params.inner_contact_depth);
    w.world.getDispatchInfo().m_enableSatConvex = true;
    std::size_t hit_sample = samples.size();
    Hit hit;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      hit = sweep.test(samples[i]);
      if (hit.what != nullptr) {
        hit_sample = i;
        break;
      }
    }
    w.world.getDispatchInfo().m_enableSatConvex = false;
    if (hit_sample < samples.size()) {
      record_collision(hit, samples[hit_sample], outcome, detail);
      // The arm does not stop at once: the hand pushes on for push_distance, then withdraws, and
      // what it moved settles (push_on's motion, with the rest of the pile held as in a pick).
      auto hand = std::make_unique<Hand>(w, gripper, plan.jaw_opening, samples[hit_sample].X_WG, samples[hit_sample].arm_W);
      PickStepper stepper(w, *hand);
      w.activate_all();
      stepper.hold_rest();
      double pushed = 0.0;
      for (std::size_t i = hit_sample + 1; i < samples.size() && pushed < params.push_distance; ++i) {
        pushed += (samples[i].X_WG.translation() - samples[i - 1].X_WG.translation()).norm();
        hand->move(samples[i].X_WG, samples[i].arm_W);
        stepper.step(nullptr);
      }
      stepper.end(nullptr);
      hand.reset();
      outcome.resettle = stepper.resettle({});
      outcome.detail = detail.str();
      return outcome;
    }
  }

  // --- closing: each finger moves in until it presses on something or meets the other.
  const Waypoint& grasp = plan.approach.back();
  const Eigen::Matrix3d R_GW = grasp.X_WG.linear().transpose();
  std::vector<double> rise_start(w.bodies.size(), 0.0);
  for (const auto& b : w.bodies)
    if (b.rigid) rise_start[static_cast<std::size_t>(b.id)] = b.rigid->getWorldTransform().getOrigin().z();
  auto hand = std::make_unique<Hand>(w, gripper, plan.jaw_opening, grasp.X_WG, grasp.arm_boxes_W);
  outcome.at_fraction = 1.0;
  PickStepper stepper(w, *hand);
  w.activate_all();
  stepper.step(nullptr);  // contacts of the open hand (a part on an inner face stops that finger at once)
  stepper.hold_rest();
  bool stopped[2] = {false, false};
  const double travel = gripper.closing_speed * dt;
  for (int k = 0; k < 2; ++k) {
    outcome.finger_touch[k] = finger_touch(w, hand->finger(k == 0 ? -1 : 1), k == 0 ? -1 : 1, R_GW);
    stopped[k] = outcome.finger_touch[k] != -1;
  }
  while (!stopped[0] || !stopped[1]) {
    bool moving[2] = {false, false};
    for (int k = 0; k < 2; ++k) {
      if (stopped[k]) continue;
      moving[k] = true;
      hand->gap[k] = std::max(0.0, hand->gap[k] - travel);
    }
    hand->move(grasp.X_WG, grasp.arm_boxes_W);
    stepper.step(nullptr);
    for (int k = 0; k < 2; ++k) {
      if (!moving[k]) continue;
      outcome.finger_touch[k] = finger_touch(w, hand->finger(k == 0 ? -1 : 1), k == 0 ? -1 : 1, R_GW);
      stopped[k] = outcome.finger_touch[k] != -1 || hand->gap[k] <= 0.0;
    }
  }
  outcome.closed_opening = hand->gap[0] + hand->gap[1];
  const int target = outcome.finger_touch[0];
  if (target < 0 || outcome.finger_touch[1] != target) {
    outcome.kind = PickOutcome::kGraspMiss;
    detail << to_string(outcome.kind) << ": finger -y stopped on " << touch_text(outcome.finger_touch[0]) << ", finger +y on "
           << touch_text(outcome.finger_touch[1]) << "; fingers closed to " << outcome.closed_opening << " m";
    stepper.end(nullptr);
    hand.reset();
    outcome.resettle = stepper.resettle({});
    outcome.detail = detail.str();
    return outcome;
  }

  // --- grip: a part touched by both fingers that is still between them when they have stopped
  // is held within the pads' friction. Its slip is judged from the lift on: while it still rests on
  // the pile, the pile and the grip share its weight in no determined way.
  outcome.grasped = target;
  std::string slip_phase;
  double slip_s = 0.0;
  for (int k = 0; k < 2; ++k) {
    if (finger_touch(w, hand->finger(k == 0 ? -1 : 1), k == 0 ? -1 : 1, R_GW, kPadCompliance) != target) slip_phase = "closing";
  }
  if (!slip_phase.empty()) {
    outcome.kind = PickOutcome::kSlipped;
    outcome.slip_phase = slip_phase;
    detail << to_string(outcome.kind) << ": object " << target << " moved out of the closing fingers";
    stepper.end(nullptr);
    hand.reset();
    outcome.resettle = stepper.resettle({});
    outcome.detail = detail.str();
    return outcome;
  }
  auto grip = std::make_unique<Grip>(w, *hand, target, gripper);
  const Body& held = w.bodies[static_cast<std::size_t>(target)];

  // --- lift: the hand follows plan.lift; the world judges what the part and the pile do.
  std::vector<Waypoint> lift_waypoints{grasp};
  lift_waypoints.insert(lift_waypoints.end(), plan.lift.begin(), plan.lift.end());
  const LiftPath lift(std::move(lift_waypoints), params);
  // A hand contact or the held part striking the bin stops the arm (after push_distance: it does
  // not stop at once); a part struck on the way is noted and the lift goes on, since it may come up
  // with the held part (entangled) rather than stay (a collision).
  std::optional<HandHit> hand_contact;
  std::optional<CarriedHit> bin_contact, part_contact;
  double stop_s = 0.0, part_s = 0.0, s = 0.0, slip_force = 0.0, slip_twist = 0.0;
  bool part_before_slip = false;
  const int lift_steps = static_cast<int>(std::ceil(lift.duration() / dt - 1e-9));
  Pose X_WG = grasp.X_WG;
  std::vector<OrientedBox> arm_W = grasp.arm_boxes_W;
  const double carried_limit = kCarriedForceFactor * grip->weight();
  const std::vector<const btCollisionObject*> resting = touching(w, held.rigid.get());
  for (int k = 1; k <= lift_steps && slip_phase.empty(); ++k) {
    s = lift.distance(k * dt);
    lift.at(s, X_WG, arm_W);
    hand->move(X_WG, arm_W);
    stepper.step(held.rigid.get());
    const std::vector<const btCollisionObject*> skip =
        s < kRestingContactGrace ? resting : std::vector<const btCollisionObject*>{};
    if (!hand_contact && !bin_contact) {
      hand_contact = hand_hit(w, held.rigid.get());
      if (!hand_contact) bin_contact = carried_hit(w, held.rigid.get(), carried_limit, true, skip);
      if (hand_contact || bin_contact) stop_s = s;
    }
    if (!part_contact) {
      part_contact = carried_hit(w, held.rigid.get(), carried_limit, false, skip);
      if (part_contact) part_s = s;
    }
    const bool lifting_off = s < kRestingContactGrace && touches_any(w, held.rigid.get(), resting);
    if (!lifting_off && grip->load(slip_force, slip_twist) > 1.0) {
      slip_phase = "lift";
      slip_s = s;
      part_before_slip = part_contact.has_value();
    }
    if ((hand_contact || bin_contact) && s - stop_s >= params.push_distance) break;
  }
  const auto fraction = [&](double along) { return 1.0 + (approach_length > 0.0 ? along * scale : 0.0); };
  const auto carried = [&](const CarriedHit& c, double along) {
    outcome.kind = PickOutcome::kCarriedCollision;
    outcome.hit_part = "carried";
    outcome.hit_bin = c.bin;
    outcome.hit_object = c.object;
    outcome.penetration = c.depth;
    outcome.carried_force = c.force;
    outcome.at_fraction = fraction(along);
    detail << to_string(outcome.kind) << ": held object " << target << " struck "
           << (c.bin ? std::string("the bin") : "object " + std::to_string(c.object)) << " at fraction " << outcome.at_fraction
           << " (" << c.force << " N, " << grip->weight() << " N weight)";
  };

  if (hand_contact) {
    outcome.kind = PickOutcome::kCollision;
    outcome.hit_part = Hand::part_name(hand_contact->part);
    outcome.hit_bin = hand_contact->bin;
    outcome.hit_object = hand_contact->object;
    outcome.penetration = hand_contact->depth;
    outcome.at_fraction = fraction(stop_s);
    detail << to_string(outcome.kind) << ": " << outcome.hit_part << " hit "
           << (outcome.hit_bin ? std::string("the bin") : "object " + std::to_string(outcome.hit_object)) << " lifting object "
           << target << " at fraction " << outcome.at_fraction << " (depth " << outcome.penetration << " m)";
  } else if (bin_contact) {
    carried(*bin_contact, stop_s);
  } else if (!slip_phase.empty()) {
    if (part_before_slip) {
      carried(*part_contact, part_s);
    } else {
      outcome.kind = PickOutcome::kSlipped;
      outcome.slip_phase = slip_phase;
      outcome.slip_height = slip_s;
      outcome.at_fraction = fraction(slip_s);
      detail << to_string(outcome.kind) << ": object " << target << " slipped from the grip while "
             << (slip_phase == "closing" ? "closing" : "lifting") << " at " << slip_s << " m (" << slip_force << " of "
             << grip->force_limit() << " N along the pads, " << slip_twist << " of " << grip->torque_limit()
             << " N m about the jaw axis; weight " << grip->weight() << " N)";
    }
  } else {
    outcome.at_fraction = fraction(lift.length());
    const double rim = w.scene.bin.inner_size.z();
    for (const auto& b : w.bodies) {
      if (!b.rigid || b.id == target) continue;
      if (b.rigid->getWorldTransform().getOrigin().z() - rise_start[static_cast<std::size_t>(b.id)] >= kEntangledRise)
        outcome.entangled.push_back(b.id);
    }
    const bool above = lowest_point_z(w, held) > rim;
    if (!outcome.entangled.empty()) {
      outcome.kind = PickOutcome::kEntangled;
      detail << to_string(outcome.kind) << ": object " << target << " came up with";
      for (int id : outcome.entangled) detail << " " << id;
    } else if (part_contact) {
      carried(*part_contact, part_s);
    } else if (above) {
      outcome.kind = PickOutcome::kSuccess;
      detail << "success: object " << target << " held above the rim and released outside the bin at "
             << binpick::to_string(w.X_WO(held));
    } else {
      outcome.kind = PickOutcome::kBelowRim;
      detail << to_string(outcome.kind) << ": object " << target << " held, its lowest point " << lowest_point_z(w, held)
             << " m, below the rim at " << rim << " m";
    }
    // Released outside the bin: the held part, and what hangs on it above the rim.
    if (above) outcome.carried_out.push_back(target);
    for (int id : outcome.entangled)
      if (lowest_point_z(w, w.bodies[static_cast<std::size_t>(id)]) > rim) outcome.carried_out.push_back(id);
  }
  stepper.end(held.rigid.get());
  grip.reset();
  hand.reset();
  outcome.resettle = stepper.resettle(outcome.carried_out);
  outcome.detail = detail.str();
  return outcome;
}

}  // namespace binpick::sim
