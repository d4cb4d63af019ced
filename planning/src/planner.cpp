// plan_pick: ranked candidates, each grasp tried in order; the gripper sweep is checked exactly
// (box sweep intervals confirmed by FCL), then the arm at IK samples along the same line.
#include "binpick/planning/planner.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/gripper.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/planning/kinematics.hpp"
#include "box_extent.hpp"
#include "fcl_geometry.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

namespace binpick::planning {
namespace {

// A larger jump between neighbouring samples means the solver switched branches (a wrist flip):
// the real arm would not follow the straight line there.
constexpr double kMaxJointStep = 0.3;  // rad per sample

const char* kPartNames[] = {"palm", "finger_-y", "finger_+y"};

// Height above the bin rim at which the approach starts and the lift ends at the latest.
constexpr double kEndClearance = 0.01;  // m

struct Line {
  Pose X_WG;            // at the grasp
  Eigen::Vector3d z_W;  // approach direction: the gripper moves along +z
  double approach = 0.0;
  double lift = 0.0;
  [[nodiscard]] double top() const { return std::max(approach, lift); }
  // Gripper s metres back up the line from the grasp.
  [[nodiscard]] Pose at(double s) const {
    Pose X = X_WG;
    X.translation() -= s * z_W;
    return X;
  }
  // 0 = approach start, 1 = grasp, > 1 lift (Rejection::at_fraction).
  [[nodiscard]] double fraction(double s, bool lifting) const {
    return lifting ? 1.0 + s / std::max(lift, 1e-12) : 1.0 - s / std::max(approach, 1e-12);
  }
};

struct Check {
  std::vector<const EnvironmentBox*> boxes;  // inflated, target excluded
};

std::string describe(const EnvironmentBox& b) { return std::string(to_string(b.kind)) + " box " + std::to_string(b.source); }

// First contact of the swept gripper: during the approach the highest contact on the line, else
// during the lift (above the approach start) the lowest.
std::optional<Rejection> check_gripper(const Line& line, const std::vector<OrientedBox>& parts_G, const Check& check) {
  const double top = line.top();
  const Pose X_top = line.at(top);
  const Eigen::Vector3d d = top * line.z_W;
  std::optional<Rejection> best;
  double best_key = std::numeric_limits<double>::infinity();
  for (std::size_t p = 0; p < parts_G.size(); ++p) {
    const OrientedBox part_top = parts_G[p].transformed(X_top);
    for (const EnvironmentBox* e : check.boxes) {
      const auto interval = box_sweep_interval(part_top, d, e->box_W);
      if (!interval) continue;
      // In s (metres above the grasp) the contact spans [s_lo, s_hi].
      const double s_hi = (1.0 - interval->first) * top;
      const double s_lo = (1.0 - interval->second) * top;
      if (s_hi - s_lo < 1e-9) continue;  // touching only
      bool lifting = false;
      double s_first = 0.0;
      if (s_lo <= line.approach) {
        s_first = std::min(s_hi, line.approach);
      } else {
        lifting = true;
        s_first = s_lo;
      }
      const double key = lifting ? line.approach + s_first : line.approach - s_first;
      if (key >= best_key) continue;
      // FCL has the last word: test 0.1 mm inside the contact, then the middle of it.
      const double inside = std::min(1e-4, 0.5 * (s_hi - s_lo));
      const double s_probe = lifting ? s_first + inside : s_first - inside;
      const bool hit = fcl_boxes_collide(parts_G[p].transformed(line.at(s_probe)), e->box_W) ||
                       fcl_boxes_collide(parts_G[p].transformed(line.at(0.5 * (s_lo + s_hi))), e->box_W);
      if (!hit) {
        spdlog::debug("planning: sweep interval of {} vs {} not confirmed by FCL (grazing)", kPartNames[p], describe(*e));
        continue;
      }
      best_key = key;
      Rejection r;
      r.reason = "collision";
      r.part = kPartNames[p];
      r.hit_kind = e->kind;
      r.hit_source = e->source;
      r.at_fraction = line.fraction(s_first, lifting);
      std::ostringstream os;
      os.precision(4);
      os << r.part << " hits " << describe(*e) << " " << (lifting ? "lifting" : "approaching") << " at " << s_first
         << " m above the grasp";
      r.detail = os.str();
      best = r;
    }
  }
  return best;
}

// Sample positions on the line (metres above the grasp) in the order the gripper passes them:
// approach from the top down to 0, then the lift above the approach start.
std::vector<std::pair<double, bool>> timeline(const Line& line, double step) {
  std::vector<std::pair<double, bool>> out;
  const int n_a = std::max(1, static_cast<int>(std::ceil(line.approach / step - 1e-9)));
  for (int k = n_a; k >= 0; --k) out.emplace_back(line.approach * k / n_a, false);
  if (line.lift > line.approach) {
    const int n_l = std::max(1, static_cast<int>(std::ceil((line.lift - line.approach) / step - 1e-9)));
    for (int k = 1; k <= n_l; ++k) out.emplace_back(line.approach + (line.lift - line.approach) * k / n_l, true);
  }
  return out;
}

struct ArmResult {
  std::optional<Rejection> rejection;
  std::vector<Waypoint> samples;  // in timeline order
};

ArmResult check_arm_branch(const Line& line, const RobotModel& robot, const Pose& X_WB, const Pose& X_FG_planner,
                           const Check& check, double step, const std::vector<double>& q_grasp) {
  ArmResult out;
  const auto tl = timeline(line, step);
  const Pose X_BW = X_WB.inverse();
  // Convert a desired pose of the planner's gripper frame into the robot's own G frame.
  const Pose X_Gp_Gr = X_FG_planner.inverse() * robot.X_FG;
  auto target = [&](double s) { return X_BW * line.at(s) * X_Gp_Gr; };
  auto fail = [&](const std::string& reason, double s, bool lifting, const std::string& detail) {
    Rejection r;
    r.reason = reason;
    r.part = "arm";
    r.hit_source = -1;
    r.at_fraction = line.fraction(s, lifting);
    r.detail = detail;
    out.rejection = r;
    return out;
  };

  // IK from the grasp pose outwards (the grasp is the hardest pose), each sample seeded by its
  // neighbour so the joint path is continuous.
  const std::size_t grasp_index = [&] {
    for (std::size_t i = 0; i < tl.size(); ++i)
      if (tl[i].first == 0.0 && !tl[i].second) return i;
    return std::size_t{0};
  }();
  std::vector<std::vector<double>> qs(tl.size());
  qs[grasp_index] = q_grasp;
  auto propagate = [&](std::size_t from, std::size_t to) -> bool {
    auto q = solve_ik(robot, target(tl[to].first), qs[from]);
    if (!q) {
      fail("no-ik", tl[to].first, tl[to].second, "no joint solution within the limits on the line");
      return false;
    }
    double jump = 0.0;
    for (std::size_t i = 0; i < q->size(); ++i) jump = std::max(jump, std::abs((*q)[i] - qs[from][i]));
    if (jump > kMaxJointStep) {
      fail("no-ik", tl[to].first, tl[to].second, "joint path discontinuous (" + std::to_string(jump) + " rad between samples)");
      return false;
    }
    qs[to] = *q;
    return true;
  };
  for (std::size_t i = grasp_index; i-- > 0;)  // upwards along the approach
    if (!propagate(i + 1, i)) return out;
  for (std::size_t i = grasp_index + 1; i < tl.size(); ++i) {  // lift above the approach start
    const std::size_t from = (i == grasp_index + 1) ? 0 : i - 1;
    if (!propagate(from, i)) return out;
  }

  // The links that move with a joint (the base cannot be moved out of the way).
  int first_moving = static_cast<int>(robot.links.size());
  for (const ChainSegment& s : robot.segments)
    if (s.movable) {
      first_moving = s.child_link;
      break;
    }
  const RobotCollisionCache& cache = *robot.collision;
  for (std::size_t k = 0; k < tl.size(); ++k) {
    const std::vector<Pose> X_BL = link_poses(robot, qs[k]);
    Waypoint w;
    w.X_WG = line.at(tl[k].first);
    w.q = qs[k];
    for (std::size_t l = 0; l < robot.links.size(); ++l) {
      const Pose X_WL = X_WB * X_BL[l];
      if (robot.links[l].bounding_box_L.half_extents.squaredNorm() > 0)
        w.arm_boxes_W.push_back(robot.links[l].bounding_box_L.transformed(X_WL));
      if (static_cast<int>(l) < first_moving) continue;
      for (const auto& shape : cache.links[l]) {
        const Pose X_WS = X_WL * shape.X_LS;
        for (const EnvironmentBox* e : check.boxes) {
          // Sphere around the shape vs the box's sphere: most pairs end here.
          const double reach = shape.bounding_radius + e->box_W.half_extents.norm();
          if ((X_WS.translation() - e->box_W.X_AB.translation()).squaredNorm() > reach * reach) continue;
          if (!fcl_shape_box_collide(*shape.geometry, X_WS, e->box_W)) continue;
          std::ostringstream os;
          os.precision(4);
          os << robot.links[l].name << " hits " << describe(*e) << (tl[k].second ? " lifting" : " approaching") << " at "
             << tl[k].first << " m above the grasp";
          Rejection r;
          r.reason = "collision";
          r.part = robot.links[l].name;
          r.hit_kind = e->kind;
          r.hit_source = e->source;
          r.at_fraction = line.fraction(tl[k].first, tl[k].second);
          r.detail = os.str();
          out.rejection = r;
          return out;
        }
      }
    }
    out.samples.push_back(std::move(w));
  }
  return out;
}

// Each IK branch at the grasp pose (elbow, wrist) is followed along the line; the first that is
// continuous and collision-free wins, else the best branch's failure is reported.
ArmResult check_arm(const Line& line, const RobotModel& robot, const Pose& X_WB, const Pose& X_FG_planner, const Check& check,
                    double step) {
  constexpr std::size_t kMaxBranches = 4;
  const Pose X_grasp_B = X_WB.inverse() * line.at(0.0) * (X_FG_planner.inverse() * robot.X_FG);
  const auto branches = solve_ik_branches(robot, X_grasp_B);
  ArmResult first;
  if (branches.empty()) {
    Rejection r;
    r.reason = "no-ik";
    r.part = "arm";
    r.at_fraction = 1.0;
    r.detail = "no joint solution within the limits at the grasp pose";
    first.rejection = r;
    return first;
  }
  for (std::size_t b = 0; b < std::min(kMaxBranches, branches.size()); ++b) {
    ArmResult result = check_arm_branch(line, robot, X_WB, X_FG_planner, check, step, branches[b]);
    if (!result.rejection) return result;
    if (b == 0) first = std::move(result);
  }
  if (branches.size() > 1)
    first.rejection->detail += " (best of " + std::to_string(std::min(kMaxBranches, branches.size())) + " IK branches)";
  return first;
}

void fill_waypoints(PickPlan& plan, const Line& line, double step, std::vector<Waypoint> samples) {
  const auto tl = timeline(line, step);
  if (samples.empty()) {
    for (const auto& [s, lifting] : tl) {
      Waypoint w;
      w.X_WG = line.at(s);
      samples.push_back(w);
    }
  }
  // Approach: timeline entries until the grasp; lift: the grasp back up the same line.
  std::size_t grasp = 0;
  while (grasp < tl.size() && !(tl[grasp].first == 0.0 && !tl[grasp].second)) ++grasp;
  plan.approach.assign(samples.begin(), samples.begin() + static_cast<long>(grasp) + 1);
  for (std::size_t i = grasp + 1; i-- > 0;) {
    if (tl[i].first > line.lift + 1e-12) break;
    plan.lift.push_back(samples[i]);
  }
  for (std::size_t i = grasp + 1; i < tl.size(); ++i)
    if (tl[i].first <= line.lift + 1e-12) plan.lift.push_back(samples[i]);
}

}  // namespace

PickPlan plan_pick(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected, const Environment& env,
                   const PlanningParams& params, const RobotModel* robot, const Ranker& ranker) {
  require_input(params.sample_step > 0 && params.sample_step <= 0.01,
                "planning: sample_step must be in (0, 0.01] m, got " + std::to_string(params.sample_step));
  require_input(params.approach_height > 0 && std::isfinite(params.approach_height),
                "planning: approach_height must be positive, got " + std::to_string(params.approach_height));
  require_input(params.lift_height >= 0 && std::isfinite(params.lift_height),
                "planning: lift_height must be non-negative, got " + std::to_string(params.lift_height));
  require_input(params.box_inflation >= 0,
                "planning: box_inflation must be non-negative, got " + std::to_string(params.box_inflation));
  require_input(params.possible_inflation >= 0,
                "planning: possible_inflation must be non-negative, got " + std::to_string(params.possible_inflation));
  for (std::size_t i = 0; i < detected.size(); ++i)
    require_input(detected[i].model >= 0 && detected[i].model < static_cast<int>(models.size()),
                  "planning: detected object " + std::to_string(i) + " has model index " + std::to_string(detected[i].model) +
                      " (" + std::to_string(models.size()) + " models)");

  const std::vector<int> order = ranker ? ranker(models, detected) : rank_highest_first(models, detected);
  {
    std::vector<bool> seen(detected.size(), false);
    for (int i : order) {
      require_input(i >= 0 && i < static_cast<int>(detected.size()) && !seen[i],
                    "planning: the ranker returned index " + std::to_string(i) + " twice or out of range (" +
                        std::to_string(detected.size()) + " detected objects)");
      seen[i] = true;
    }
  }

  std::vector<EnvironmentBox> boxes = env.boxes;
  for (EnvironmentBox& b : boxes) {
    b.box_W.half_extents.array() += params.box_inflation;
    // How much room to leave an object recognition only suspects: the planner's caution knob.
    if (b.kind == BoxKind::kUncertain) b.box_W.half_extents.array() += params.possible_inflation;
  }

  const bool use_arm = params.arm && robot != nullptr;
  RobotModel cached;  // only when a hand-built model arrives without collision geometry
  if (use_arm && !robot->collision) {
    cached = *robot;
    build_collision_cache(cached);
    robot = &cached;
  }
  const Pose X_FG_planner = flange_to_gripper(params.gripper);

  PickPlan plan;
  for (int target : order) {
    const ObjectModel& model = models[detected[target].model];
    const Pose& X_WO = detected[target].X_WO;
    Check check;
    // The target's own box is what the fingers close around. In kKnown it is the known box
    // that holds the detected object's centre (nearest if several).
    const OrientedBox own_box = object_box_W(model, X_WO);
    const Eigen::Vector3d center_W = own_box.X_AB.translation();
    int own_known = -1;
    double own_dist = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      if (boxes[i].kind != BoxKind::kKnown || !boxes[i].box_W.contains(center_W)) continue;
      const double dist = (boxes[i].box_W.X_AB.translation() - center_W).norm();
      if (dist < own_dist) {
        own_dist = dist;
        own_known = static_cast<int>(i);
      }
    }
    // (Uncertain boxes centred inside the target's box never reach here: build_environment drops
    // every possible representative centred inside a detected object's box.)
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      if (boxes[i].kind == BoxKind::kReliable && boxes[i].source == target) continue;
      if (static_cast<int>(i) == own_known) continue;
      check.boxes.push_back(&boxes[i]);
    }

    // What the line's ends must clear: the bin rim. (Not every box's top: an obstacle hanging
    // above the bin must be met by the line, not escaped by lengthening it.)
    double clear_z = -std::numeric_limits<double>::infinity();
    for (const EnvironmentBox* e : check.boxes)
      if (e->kind == BoxKind::kBin) clear_z = std::max(clear_z, highest_z(e->box_W));
    clear_z += kEndClearance;

    const std::vector<GraspCandidate> grasps =
        grasp_candidates(model, X_WO, use_arm, params.approach_rotations, params.approach_rotation_step);
    if (grasps.empty()) {
      Rejection r;
      r.candidate = target;
      r.reason = "no-grasp";
      r.part = "gripper";
      r.detail = model.grasps.empty() ? "model '" + model.name + "' has no grasp points"
                                      : "no grasp of model '" + model.name + "' can be approached from above";
      plan.rejected.push_back(r);
      continue;
    }
    for (const GraspCandidate& g : grasps) {
      const std::string which =
          " (grasp " + std::to_string(g.grasp) + (g.symmetry >= 0 ? ", symmetry " + std::to_string(g.symmetry) : "") +
          (g.flipped ? ", flipped" : "") +
          (g.approach_rotation != 0.0
               ? ", approach turned " + std::to_string(static_cast<int>(std::lround(g.approach_rotation * 180.0 / M_PI))) + " deg"
               : "") +
          ")";
      if (g.jaw_opening > params.gripper.max_opening || g.jaw_opening <= 0) {
        Rejection r;
        r.candidate = target;
        r.reason = "opening";
        r.part = "gripper";
        r.detail = "jaw opening " + std::to_string(g.jaw_opening) + " m outside (0, " +
                   std::to_string(params.gripper.max_opening) + "]" + which;
        plan.rejected.push_back(r);
        continue;
      }
      const std::vector<OrientedBox> parts_G = gripper_boxes_G(params.gripper, g.jaw_opening);
      Line line{g.X_WG, g.X_WG.linear().col(2), params.approach_height, params.lift_height};
      // A tilted line rises slower: lengthen it until the gripper starts (and the lifted target
      // ends) above the rim, so that nothing before the line's start or after its end is in the bin.
      const double rise = std::max(-line.z_W.z(), 1e-3);
      double gripper_low = std::numeric_limits<double>::infinity();
      for (const OrientedBox& part : parts_G) gripper_low = std::min(gripper_low, lowest_z(part.transformed(g.X_WG)));
      line.approach = std::max(line.approach, (clear_z - gripper_low) / rise);
      line.lift = std::max({line.lift, line.approach, (clear_z - lowest_z(own_box)) / rise});
      if (auto r = check_gripper(line, parts_G, check)) {
        r->candidate = target;
        r->detail += which;
        plan.rejected.push_back(*r);
        continue;
      }
      std::vector<Waypoint> samples;
      if (use_arm) {
        ArmResult arm = check_arm(line, *robot, params.X_WRobotBase, X_FG_planner, check, params.sample_step);
        if (arm.rejection) {
          arm.rejection->candidate = target;
          arm.rejection->detail += which;
          plan.rejected.push_back(*arm.rejection);
          continue;
        }
        samples = std::move(arm.samples);
      }
      plan.found = true;
      plan.target = target;
      plan.X_WG_grasp = g.X_WG;
      plan.jaw_opening = g.jaw_opening;
      fill_waypoints(plan, line, params.sample_step, std::move(samples));
      return plan;
    }
  }
  return plan;
}

}  // namespace binpick::planning
