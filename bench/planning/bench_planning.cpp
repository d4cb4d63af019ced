// Planning time for a 20-object bin with 50 uncertain boxes (DESIGN.md §9: ≤ 5 ms), gripper only
// and with the project's arm, on the usual case (first feasible candidate found after a few
// rejections) and the worst case (every candidate rejected, all grasps checked).
#include "binpick/core/rng.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/planning/planner.hpp"
#include "../../planning/src/fcl_geometry.hpp"
#include "binpick/core/source_paths.hpp"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <cmath>

namespace binpick::planning {
namespace {

ObjectModel block() {
  ObjectModel m;
  m.name = "block";
  m.boundary_box.half_extents = Eigen::Vector3d(0.04, 0.025, 0.015);
  GraspPoint g;
  g.contact_a_O = Eigen::Vector3d(0, -0.025, 0);
  g.contact_b_O = Eigen::Vector3d(0, 0.025, 0);
  g.jaw_opening = 0.06;
  m.grasps = {g};
  // Two-fold symmetry about z_O: the grasp appears twice, as a detected casting's would.
  m.symmetries = {Eigen::Matrix3d::Identity(), Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix()};
  return m;
}

// A pile in three layers: within a layer objects keep 0.10 m apart (their boxes do not overlap);
// upper layers rest on lower ones, so lower objects are often covered.
struct Placer {
  std::vector<Pose> placed;
  Pose next(Rng& rng) {
    for (int attempt = 0;; ++attempt) {
      const double layer = std::floor(3.0 * uniform01(rng));
      Pose X = Pose::Identity();
      X.linear() = (Eigen::AngleAxisd(2 * M_PI * uniform01(rng), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(0.3 * (uniform01(rng) - 0.5), Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
      X.translation() = Eigen::Vector3d(-0.15 + 0.30 * uniform01(rng), -0.10 + 0.20 * uniform01(rng), 0.016 + 0.032 * layer);
      bool free = true;
      for (const Pose& o : placed) {
        const Eigen::Vector3d d = o.translation() - X.translation();
        if (std::abs(d.z()) < 0.02 && d.head<2>().norm() < 0.10) free = false;
      }
      if (free || attempt > 200) {
        placed.push_back(X);
        return X;
      }
    }
  }
};

struct Bin {
  std::vector<ObjectModel> models{block()};
  std::vector<DetectedObject> detected;
  std::vector<PossibleObject> possible;
  Environment env;
  explicit Bin(bool blocked_everywhere) {
    Rng rng = make_rng(7, 0, "bench_planning");
    Placer placer;
    for (int i = 0; i < 20; ++i) detected.push_back({0, placer.next(rng), 10, 10, 1.0});
    for (int i = 0; i < 10; ++i) {  // 10 possible objects x 5 representative positions = 50 boxes
      PossibleObject p;
      const Pose X = placer.next(rng);
      const Eigen::Vector3d line = X.linear().col(0);
      for (int k = -2; k <= 2; ++k) {
        Pose Xk = X;
        Xk.translation() += 0.005 * k * line;
        p.X_WO_representatives.push_back(Xk);
      }
      possible.push_back(p);
    }
    if (blocked_everywhere) {
      // One more possible object as a lid over the bin: every approach hits it.
      PossibleObject lid;
      Pose X = Pose::Identity();
      X.translation() = Eigen::Vector3d(0, 0, 0.30);
      lid.X_WO_representatives = {X};
      lid.model = 1;
      ObjectModel plate = block();
      plate.boundary_box.half_extents = Eigen::Vector3d(0.2, 0.15, 0.001);
      models.push_back(plate);
      possible.push_back(lid);
    }
    env = build_environment(models, detected, possible, Condition::kDetectedPossible, BinParams{});
  }
};

const RobotModel& arm() {
  static const RobotModel robot = load_project_arm(BINPICK_SOURCE_DIR);
  return robot;
}

void run(benchmark::State& state, bool blocked, bool with_arm, bool base_far = false) {
  const Bin bin(blocked);
  PlanningParams params;
  params.arm = with_arm;
  // 0.85 m from the bin centre: the near half is reachable, IK fails on the rest.
  if (base_far) params.X_WRobotBase.translation() = Eigen::Vector3d(0, -0.85, 0);
  const RobotModel* robot = with_arm ? &arm() : nullptr;
  PickPlan plan;
  for (auto _ : state) {
    plan = plan_pick(bin.models, bin.detected, bin.env, params, robot);
    benchmark::DoNotOptimize(plan);
  }
  state.counters["found"] = plan.found;
  state.counters["target"] = plan.target;
  state.counters["rejected"] = static_cast<double>(plan.rejected.size());
  state.counters["boxes"] = static_cast<double>(bin.env.boxes.size());
}

void BM_PlanGripperOnly(benchmark::State& s) { run(s, false, false); }
void BM_PlanWithArm(benchmark::State& s) { run(s, false, true); }
void BM_PlanGripperOnlyAllRejected(benchmark::State& s) { run(s, true, false); }
void BM_PlanWithArmAllRejected(benchmark::State& s) { run(s, true, true); }
void BM_PlanWithArmBaseFar(benchmark::State& s) { run(s, false, true, true); }

BENCHMARK(BM_PlanGripperOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanWithArm)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanGripperOnlyAllRejected)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanWithArmAllRejected)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanWithArmBaseFar)->Unit(benchmark::kMillisecond);

// Peer on the same input: the straightforward FCL method — the gripper boxes tested with FCL's
// discrete box-box collide at every 2 mm sample down the line against every box but the target's.
// Same ranking and grasp candidates; gives the same target.
int peer_sampled_fcl(const Bin& bin, const PlanningParams& params) {
  for (int target : rank_highest_first(bin.models, bin.detected)) {
    const auto& det = bin.detected[target];
    for (const GraspCandidate& g : grasp_candidates(bin.models[det.model], det.X_WO, false)) {
      const auto parts = gripper_boxes_G(params.gripper, g.jaw_opening);
      const double top = std::max(params.approach_height, params.lift_height);
      const int n = static_cast<int>(std::ceil(top / params.sample_step));
      bool hit = false;
      for (int k = n; k >= 0 && !hit; --k) {
        Pose X = g.X_WG;
        X.translation() -= (top * k / n) * g.X_WG.linear().col(2);
        for (const auto& part : parts) {
          const OrientedBox part_W = part.transformed(X);
          for (const auto& e : bin.env.boxes) {
            if (e.kind == BoxKind::kReliable && e.source == target) continue;
            if (fcl_boxes_collide(part_W, e.box_W)) {
              hit = true;
              break;
            }
          }
          if (hit) break;
        }
      }
      if (!hit) return target;
    }
  }
  return -1;
}

void BM_PeerFclSampledGripperOnly(benchmark::State& state) {
  const Bin bin(false);
  PlanningParams params;
  int target = -1;
  for (auto _ : state) {
    target = peer_sampled_fcl(bin, params);
    benchmark::DoNotOptimize(target);
  }
  state.counters["target"] = target;
}
BENCHMARK(BM_PeerFclSampledGripperOnly)->Unit(benchmark::kMillisecond);

void BM_LoadProjectArm(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(load_project_arm(BINPICK_SOURCE_DIR));
}
BENCHMARK(BM_LoadProjectArm)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace binpick::planning

BENCHMARK_MAIN();
