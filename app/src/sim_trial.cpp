// The closed loop of one trial. Honesty: recognition gets only the sensed depth image and the
// camera; planning gets only recognition's output (ground-truth boxes only in `known`); ground
// truth is read to render the scene and, afterwards, to judge what happened.
#include "binpick/app/bop.hpp"
#include "binpick/app/images.hpp"
#include "binpick/app/trial.hpp"
#include "binpick/core/timing.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/planning/planner.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"
#include "binpick/render/range_finder.hpp"
#include "binpick/sim/world.hpp"
#include "sim_sensor_view.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>

namespace binpick::app {
namespace {

Json vec_json(const Eigen::Vector3d& v) {
  // Rounded to 0.1 µm / 1e-7 rad so logs stay readable; still bit-stable for identical runs.
  auto r = [](double x) { return std::round(x * 1e7) / 1e7; };
  return Json::array({r(v.x()), r(v.y()), r(v.z())});
}

Json pose_json(const Pose& X) {
  const Eigen::AngleAxisd aa(X.linear());
  return Json{{"position", vec_json(X.translation())}, {"rotation_vector", vec_json(aa.angle() * aa.axis())}};
}

/// What the planner knew about a ground-truth object it hit: "detected" (a reliable or known
/// box sits on it), "possible-only" (only an uncertain box covers it), else "undetected".
std::string classify_hit(const ObjectModel& model, const Pose& X_WO, const Environment& env) {
  const OrientedBox truth = planning::object_box_W(model, X_WO);
  const Eigen::Vector3d centre = truth.X_AB.translation();
  const double near = 0.25 * model.diameter;
  bool possible = false;
  for (const auto& box : env.boxes) {
    if (box.kind == BoxKind::kBin) continue;
    const bool close = (box.box_W.X_AB.translation() - centre).norm() <= near;
    if ((box.kind == BoxKind::kReliable || box.kind == BoxKind::kKnown) && close) return "detected";
    if (box.kind == BoxKind::kUncertain && (close || box.box_W.contains(centre, 0.005))) possible = true;
  }
  return possible ? "possible-only" : "undetected";
}

Json stats_json(const recognition::RecognitionStats& s) {
  return Json{{"planes", s.planes},           {"cylinders", s.cylinders}, {"scene_pairs", s.scene_pairs},
              {"comparisons", s.comparisons}, {"votes", s.votes},         {"peaks", s.peaks},
              {"high_peaks", s.high_peaks},   {"low_peaks", s.low_peaks}, {"detected", s.detected},
              {"possible", s.possible}};
}

Json rejection_json(const Rejection& r) {
  return Json{{"candidate", r.candidate},
              {"reason", r.reason},
              {"part", r.part},
              {"hit", to_string(r.hit_kind)},
              {"hit_source", r.hit_source},
              {"at", std::round(r.at_fraction * 1000) / 1000},
              {"detail", r.detail}};
}

}  // namespace

struct TrialWorkspace::Impl {
  const TrialContext& context;
  SensorView sensor;
  Frame frame;  // reused: fresh 6 MB buffers every frame would cost page faults
  DepthImage depth;
  recognition::RecognitionWorkspace recognition;  // recognition's per-frame scratch
};

TrialWorkspace::TrialWorkspace(const TrialContext& context)
    : impl_(std::make_unique<Impl>(Impl{context, SensorView(context.scene, context.models), {}, {}, {}})) {}
TrialWorkspace::~TrialWorkspace() = default;
const TrialContext& TrialWorkspace::context() const { return impl_->context; }

TrialOutput run_trial(const TrialContext& context, std::uint64_t seed, std::uint64_t trial, const TrialOptions& options,
                      TrialWorkspace* workspace) {
  std::unique_ptr<TrialWorkspace> own_workspace;
  if (workspace == nullptr) {
    own_workspace = std::make_unique<TrialWorkspace>(context);
    workspace = own_workspace.get();
  } else if (&workspace->context() != &context) {
    throw std::logic_error("run_trial: the workspace was built for another TrialContext");
  }
  TrialWorkspace::Impl& kept = workspace->impl();
  const Scene& scene = context.scene;
  PlanningParams planning_params = scene.planning;
  if (options.condition) planning_params.condition = *options.condition;
  const Condition condition = planning_params.condition;
  const planning::RobotModel* robot = planning_params.arm && context.robot ? &*context.robot : nullptr;
  ExecutionParams execution = scene.execution;
  if (options.mode) execution.mode = *options.mode;

  Rng drop_rng = make_rng(seed, trial, "drop");
  Rng sensor_rng = make_rng(seed, trial, "sensor");
  Rng shake_rng = make_rng(seed, trial, "shake");
  TrialOutput out;
  Json& record = out.record;
  Json& timings = out.timings;
  record["trial"] = trial;
  record["seed"] = seed;
  record["condition"] = to_string(condition);
  record["mode"] = to_string(execution.mode);
  timings["trial"] = trial;

  auto t0 = std::chrono::steady_clock::now();
  sim::World world = context.physics ? sim::World(scene, context.physics) : sim::World(scene, context.models);
  const sim::SettleReport populated = world.populate(drop_rng);
  timings["drop_ms"] = ms_since(t0);
  const int objects = static_cast<int>(world.in_bin().size());
  record["objects"] = objects;
  record["left_bin_at_drop"] = populated.left_bin.size();
  record["settled"] = populated.settled;

  const SensorView& sensor = kept.sensor;
  const Camera& camera = sensor.camera();

  Json picks = Json::array();
  Json pick_timings = Json::array();
  int attempts = 0, successes = 0, consecutive_failures = 0, shakes = 0;
  Json hits = {{"undetected", 0}, {"possible-only", 0}, {"detected", 0}, {"bin", 0}};
  Json carried_hits = {{"bin", 0}, {"object", 0}};
  int grasp_misses = 0, carried_out_extra = 0;
  std::string stop;
  // Where picks failed (the robot feels a collision or an empty grasp): a detection at the same
  // pose next time is the same mistake, so it is not tried again while the pile has not changed it.
  std::vector<Pose> failed_targets;
  constexpr double kSameTargetDistance = 0.01;  // m
  constexpr double kSameTargetAngle = 0.2;      // rad
  Frame& frame = kept.frame;
  DepthImage& depth = kept.depth;
  std::optional<bop::SceneWriter> bop_scene;
  if (!options.bop_dir.empty()) bop_scene.emplace(bop::scene_dir(options.bop_dir, static_cast<long long>(trial)), static_cast<int>(trial));
  for (int frame_index = 0;; ++frame_index) {
    const std::vector<int> remaining = world.in_bin();
    if (remaining.empty()) {
      stop = "bin-empty";
      break;
    }
    if (attempts >= scene.loop.max_attempts) {
      stop = "max-attempts";
      break;
    }
    if (consecutive_failures >= scene.loop.max_consecutive_failures) {
      stop = "consecutive-failures";
      break;
    }

    // --- the simulator's side: render what the sensor would see
    const auto truth = world.ground_truth();
    const WorldSnapshot view = sensor.snapshot(world);
    Json t;
    auto ts = std::chrono::steady_clock::now();
    sensor.render(view, frame);
    sensor.sense(frame, view, sensor_rng, depth);
    t["render_ms"] = ms_since(ts);

    // --- recognition: the depth image and the camera, nothing else
    ts = std::chrono::steady_clock::now();
    const recognition::RecognitionResult rec =
        recognition::recognize(context.recognition_models, depth, camera, scene.recognition, kept.recognition);
    t["recognize_ms"] = ms_since(ts);

    // --- planning: recognition's output (ground truth only in `known`)
    ts = std::chrono::steady_clock::now();
    const Environment env =
        planning::build_environment(context.models, rec.detected, rec.possible, condition, scene.bin,
                                    condition == Condition::kKnown ? view.known_objects() : std::vector<std::pair<int, Pose>>{});
    std::vector<int> skipped;
    const planning::Ranker ranker = [&](const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected) {
      std::vector<int> order;
      for (int i : planning::rank_highest_first(models, detected)) {
        const Pose& X = detected[static_cast<std::size_t>(i)].X_WO;
        const bool failed_before = std::any_of(failed_targets.begin(), failed_targets.end(), [&](const Pose& F) {
          return (F.translation() - X.translation()).norm() < kSameTargetDistance &&
                 rotation_angle_between(F.linear(), X.linear()) < kSameTargetAngle;
        });
        (failed_before ? skipped : order).push_back(i);
      }
      return order;
    };
    const PickPlan plan = planning::plan_pick(context.models, rec.detected, env, planning_params, robot, ranker);
    t["plan_ms"] = ms_since(ts);

    if (frame_index == 0 && !options.image_dir.empty()) {
      write_depth_png(depth, options.image_dir / "depth.png", 0.1);
      write_camera_json(camera, 0.1, options.image_dir / "camera.json");
      write_depth_colormap_png(depth, options.image_dir / "depth_color.png");
      write_overlay_png(options.image_dir / "overlay.png", depth, camera, env, rec, &plan);
      write_hough_png(options.image_dir / "hough.png", rec.hough);
    }

    // The frame as a BOP image: what the sensor saw, the ground truth, recognition's detections
    // and (as binpick's extension) this frame's pick and the binpick ids of the ground truth.
    const auto export_frame = [&](const Json& pick) {
      if (!bop_scene) return;
      const auto started = std::chrono::steady_clock::now();
      Json ids = Json::array();
      for (const auto& instance : view.instances) ids.push_back(instance.label - 1);
      bop_scene->add_image(frame_index, camera, depth, sensor.bop_objects(frame, view), rec.detected,
                           Json{{"objects", ids}, {"pick", pick}});
      t["bop_ms"] = ms_since(started);
    };

    Json pick;
    pick["trial"] = trial;
    pick["attempt"] = frame_index;
    pick["condition"] = to_string(condition);
    pick["in_bin"] = remaining.size();
    pick["recognition"] = stats_json(rec.stats);
    {
      // Judged afterwards against ground truth; nothing here reaches recognition or planning.
      const auto e = recognition::evaluate(context.models, rec, sensor.ground_truth(frame, view));
      pick["evaluation"] = Json{{"correct", e.correct},
                                {"false", e.false_detections},
                                {"visible", e.visible_objects},
                                {"visible_correct", e.visible_correct},
                                {"undetected_covered", e.undetected_covered},
                                {"undetected", e.undetected}};
    }
    Json rejected = Json::array();
    for (const auto& r : plan.rejected) rejected.push_back(rejection_json(r));
    pick["rejected"] = rejected;
    if (!skipped.empty()) pick["skipped_failed_before"] = skipped;
    if (!plan.found) {
      pick["outcome"] = "no-safe-pick";
      const bool shake = shakes < scene.loop.max_shakes;
      if (shake) {
        ts = std::chrono::steady_clock::now();
        const sim::SettleReport settled = world.shake(shake_rng, scene.loop.shake_speed);
        t["shake_ms"] = ms_since(ts);
        ++shakes;
        pick["shaken"] = Json{{"settle_time", settled.settle_time}, {"settled", settled.settled}, {"left_bin", settled.left_bin}};
        // The pile has moved: an earlier failure says nothing about the new poses.
        failed_targets.clear();
      }
      export_frame(pick);
      picks.push_back(pick);
      t["execute_ms"] = 0.0;
      pick_timings.push_back(t);
      if (options.on_pick) options.on_pick(pick);
      if (shake) continue;
      stop = "no-safe-pick";
      break;
    }
    pick["target"] = plan.target;
    pick["target_estimated"] = pose_json(rec.detected[plan.target].X_WO);

    // --- execution in physics, judged against ground truth
    ts = std::chrono::steady_clock::now();
    const sim::PickOutcome outcome = world.execute_pick(plan, planning_params.gripper, execution);
    t["execute_ms"] = ms_since(ts);
    ++attempts;
    const auto state_of = [&truth](int id) -> const sim::ObjectState* {
      for (const auto& s : truth)
        if (s.id == id) return &s;
      return nullptr;
    };
    pick["target_actual"] = outcome.grasped;
    if (const auto* s = state_of(outcome.grasped)) pick["target_actual_pose"] = pose_json(s->X_WO);
    std::string hit = "none";
    pick["outcome"] = sim::to_string(outcome.kind);
    if (outcome.kind == sim::PickOutcome::kCollision) {
      if (outcome.hit_bin) {
        hit = "bin";
      } else if (const auto* s = state_of(outcome.hit_object)) {
        hit = classify_hit(context.models[s->model], s->X_WO, env);
      }
      hits[hit] = hits[hit].get<int>() + 1;
      pick["hit"] = hit;
      pick["hit_object"] = outcome.hit_object;
      pick["hit_part"] = outcome.hit_part;
      pick["hit_at"] = std::round(outcome.at_fraction * 1000) / 1000;
    } else if (outcome.kind == sim::PickOutcome::kGraspMiss) {
      ++grasp_misses;
    }
    if (execution.mode == ExecutionMode::kPhysical) {
      // What physics made of the pick: where the fingers stopped, what the held part did.
      if (outcome.kind == sim::PickOutcome::kGraspMiss) {
        pick["fingers"] = Json::array({outcome.finger_touch[0], outcome.finger_touch[1]});
        pick["closed_opening"] = std::round(outcome.closed_opening * 1e5) / 1e5;
      }
      if (outcome.kind == sim::PickOutcome::kCarriedCollision) {
        const std::string what = outcome.hit_bin ? "bin" : "object";
        carried_hits[what] = carried_hits[what].get<int>() + 1;
        pick["carried_hit"] = what;
        pick["hit_object"] = outcome.hit_object;
        pick["hit_at"] = std::round(outcome.at_fraction * 1000) / 1000;
        pick["carried_force"] = std::round(outcome.carried_force * 10) / 10;
      }
      if (outcome.kind == sim::PickOutcome::kSlipped) {
        pick["slip_phase"] = outcome.slip_phase;
        pick["slip_height"] = std::round(outcome.slip_height * 1e4) / 1e4;
      }
      if (!outcome.entangled.empty()) pick["entangled"] = outcome.entangled;
      pick["detail"] = outcome.detail;
      pick["carried_out"] = outcome.carried_out;
      for (int id : outcome.carried_out) carried_out_extra += id != outcome.grasped ? 1 : 0;
    }
    pick["disturbed"] = outcome.disturbed;
    if (outcome.kind == sim::PickOutcome::kSuccess) {
      ++successes;
      consecutive_failures = 0;
    } else {
      ++consecutive_failures;
      failed_targets.push_back(rec.detected[static_cast<std::size_t>(plan.target)].X_WO);
    }
    export_frame(pick);
    picks.push_back(pick);
    pick_timings.push_back(t);
    if (options.on_pick) options.on_pick(pick);
  }
  record["attempts"] = attempts;
  record["successes"] = successes;
  record["grasp_misses"] = grasp_misses;
  if (execution.mode == ExecutionMode::kPhysical) {
    record["carried_collisions"] = carried_hits;
    record["carried_out_with_others"] = carried_out_extra;
  }
  record["shakes"] = shakes;
  record["collisions"] = hits;
  record["picked"] = successes;
  record["remaining"] = world.in_bin().size();
  record["cleared"] = world.in_bin().empty();
  record["stop"] = stop;
  record["status"] = "ok";
  record["picks"] = picks;
  if (bop_scene) {
    Json ext{{"format", "binpick pick sequence"}, {"scene", scene.name}, {"seed", seed}, {"trial", trial}};
    for (const char* key : {"condition", "mode", "objects", "attempts", "successes", "remaining", "cleared", "stop"})
      ext[key] = record[key];
    const auto ts = std::chrono::steady_clock::now();
    bop_scene->commit(ext);
    timings["bop_ms"] = ms_since(ts);
  }
  timings["picks"] = pick_timings;
  timings["total_ms"] = ms_since(t0);
  return out;
}

}  // namespace binpick::app
