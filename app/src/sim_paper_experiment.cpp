// The paper's §8 experiment regenerated: three castings, object 3 hidden below objects 1 and 2.
// Runs the first pick attempt under detected+possible and detected only, and checks the paper's
// claim (object 1 rejected because of a possible object where object 3 lies, object 2 picked).
#include "binpick/app/commands.hpp"
#include "binpick/app/trial.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/planning/planner.hpp"
#include "binpick/recognition/recognize.hpp"
#include "binpick/render/range_finder.hpp"
#include "binpick/sim/world.hpp"
#include "sim_sensor_view.hpp"
#include "binpick/core/source_paths.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace binpick::app {
namespace {

/// Object ids are the drop.placed indices; the paper numbers them from 1.
std::string paper_name(int id) { return id < 0 ? "none" : "object " + std::to_string(id + 1); }

struct GroundTruthCentre {
  int id;
  Eigen::Vector3d centre_W;
  double visible_fraction = 0.0;  ///< of its surface the sensor sees (judging only)
};

/// The first frame of trial 0 again, for judging only: the same seeded drop and sensor as
/// run_trial, so the detected and possible indices in its log refer to these lists.
struct FirstFrame {
  recognition::RecognitionResult rec;
  std::vector<GroundTruthCentre> truth;
  std::vector<int> order;  ///< detected indices, highest first (the planner's ranking)
};

FirstFrame first_frame(const TrialContext& context) {
  const Scene& scene = context.scene;
  Rng drop_rng = make_rng(scene.seed, 0, "drop"), sensor_rng = make_rng(scene.seed, 0, "sensor");
  sim::World world(scene, context.physics);
  (void)world.populate(drop_rng);
  const SensorView sensor(scene, context.models);
  const Camera& camera = sensor.camera();
  FirstFrame f;
  const WorldSnapshot view = sensor.snapshot(world);
  for (std::size_t i = 0; i < view.instances.size(); ++i)
    f.truth.push_back({view.instances[i].label - 1,
                       planning::object_box_W(context.models[view.model[i]], view.instances[i].X_WO).X_AB.translation()});
  const Frame frame = sensor.render(view);
  const auto truth = sensor.ground_truth(frame, view);
  for (std::size_t i = 0; i < f.truth.size() && i < truth.size(); ++i) f.truth[i].visible_fraction = truth[i].visible_fraction;
  const DepthImage depth = sensor.sense(frame, view, sensor_rng);
  recognition::RecognitionWorkspace workspace;
  f.rec = recognition::recognize(context.recognition_models, depth, camera, scene.recognition, workspace);
  f.order = planning::rank_highest_first(context.models, f.rec.detected);
  return f;
}

/// Nearest ground-truth object to a box centre, and the distance.
std::pair<int, double> nearest_truth(const FirstFrame& f, const Eigen::Vector3d& p_W) {
  std::pair<int, double> best{-1, std::numeric_limits<double>::infinity()};
  for (const auto& t : f.truth) {
    const double d = (t.centre_W - p_W).norm();
    if (d < best.second) best = {t.id, d};
  }
  return best;
}

std::pair<int, double> truth_of_detected(const TrialContext& c, const FirstFrame& f, int index) {
  if (index < 0 || index >= static_cast<int>(f.rec.detected.size())) return {-1, 0.0};
  const auto& d = f.rec.detected[index];
  return nearest_truth(f, planning::object_box_W(c.models[d.model], d.X_WO).X_AB.translation());
}

/// A possible object has several representative boxes; the one nearest any ground truth counts.
std::pair<int, double> truth_of_possible(const TrialContext& c, const FirstFrame& f, int index) {
  std::pair<int, double> best{-1, std::numeric_limits<double>::infinity()};
  if (index < 0 || index >= static_cast<int>(f.rec.possible.size())) return best;
  const auto& p = f.rec.possible[index];
  for (const Pose& X : p.X_WO_representatives) {
    const auto n = nearest_truth(f, planning::object_box_W(c.models[p.model], X).X_AB.translation());
    if (n.second < best.second) best = n;
  }
  return best;
}

std::string mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.0f mm", 1000 * metres);
  return buf;
}

/// What one condition's first attempt showed, judged against ground truth.
struct Attempt {
  Condition condition = Condition::kDetectedPossible;
  Json pick;
  int first_candidate = -1;  ///< detected index of the first candidate tried
  int first_truth = -1;      ///< its ground-truth id
  bool first_rejected_possible = false;
  int possible_truth = -1;  ///< ground truth nearest the possible box that rejected it
  double possible_distance = 0.0;
  int target_truth = -1;  ///< ground truth under the picked target (nearest pose)
  std::string tried;      ///< "candidate -> reason" lines for the table
};

Attempt judge(const TrialContext& context, const FirstFrame& f, Condition condition, const Json& pick) {
  Attempt a;
  a.condition = condition;
  a.pick = pick;
  const Json& rejected = pick["rejected"];
  // Candidates in the order the planner tried them; one line per candidate (several grasps each).
  std::vector<int> candidates;
  for (const Json& r : rejected) {
    const int c = r["candidate"].get<int>();
    if (candidates.empty() || candidates.back() != c) candidates.push_back(c);
  }
  const bool found = pick.contains("target");
  // The target was tried last; after rejections of its other grasps it is already at the end.
  if (found && (candidates.empty() || candidates.back() != pick["target"].get<int>()))
    candidates.push_back(pick["target"].get<int>());
  if (!candidates.empty()) {
    a.first_candidate = candidates.front();
    a.first_truth = truth_of_detected(context, f, a.first_candidate).first;
  }
  std::ostringstream tried;
  for (int c : candidates) {
    const auto t = truth_of_detected(context, f, c);
    tried << "detected " << c << " (on " << paper_name(t.first) << ", " << mm(t.second) << " off): ";
    std::vector<std::string> reasons;
    for (const Json& r : rejected) {
      if (r["candidate"].get<int>() != c) continue;
      std::string why = r["reason"].get<std::string>() + " " + r["part"].get<std::string>();
      if (r["reason"] == "collision") {
        why += " vs " + r["hit"].get<std::string>() + " box " + std::to_string(r["hit_source"].get<int>());
        if (r["hit"] == "possible") {
          const auto p = truth_of_possible(context, f, r["hit_source"].get<int>());
          why += " (on " + paper_name(p.first) + ", " + mm(p.second) + " off)";
          if (c == a.first_candidate && !a.first_rejected_possible) {
            a.first_rejected_possible = true;
            a.possible_truth = p.first;
            a.possible_distance = p.second;
          }
        } else if (r["hit"] == "detected") {
          why += " (on " + paper_name(truth_of_detected(context, f, r["hit_source"].get<int>()).first) + ")";
        }
      }
      reasons.push_back(why);
    }
    if (found && c == pick["target"].get<int>()) reasons.push_back("safe, picked");
    for (std::size_t i = 0; i < reasons.size(); ++i) tried << (i ? "; " : "") << reasons[i];
    tried << "\n";
  }
  a.tried = tried.str();
  if (found) a.target_truth = truth_of_detected(context, f, pick["target"].get<int>()).first;
  return a;
}

std::string outcome_text(const Json& pick) {
  std::string s = pick["outcome"].get<std::string>();
  if (s == "collision") {
    s += " with " + pick["hit"].get<std::string>();
    if (pick.contains("hit_object") && pick["hit_object"].get<int>() >= 0) s += " " + paper_name(pick["hit_object"].get<int>());
    if (pick.contains("hit_part")) s += " (" + pick["hit_part"].get<std::string>() + ")";
  }
  return s;
}

}  // namespace

int run_paper_experiment_command(const PaperCommand& command) {
  const Scene scene = load_scene_or_default(
      command.scene.empty() ? std::string(BINPICK_SOURCE_DIR) + "/scenes/paper-experiment.yaml" : command.scene);
  const TrialContext context = load_context(scene);
  const std::filesystem::path dir = command.out;
  std::filesystem::create_directories(dir);
  const FirstFrame frame = first_frame(context);

  std::vector<Attempt> attempts;
  for (const Condition c : {Condition::kDetectedPossible, Condition::kDetected}) {
    TrialOptions options;
    options.condition = c;
    options.image_dir = dir / (std::string("images-") + to_string(c));
    std::filesystem::create_directories(options.image_dir);
    const TrialOutput out = run_trial(context, scene.seed, 0, options);
    const Json& picks = out.record["picks"];
    if (picks.empty()) throw InputError(scene.name + ": the trial made no pick attempt (no object in the bin?)");
    const Json& pick = picks[0];
    if (pick["recognition"]["detected"].get<int>() != static_cast<int>(frame.rec.detected.size()) ||
        pick["recognition"]["possible"].get<int>() != static_cast<int>(frame.rec.possible.size()))
      spdlog::warn(
          "paper-experiment: the judging frame ({} detected, {} possible) differs from the trial's ({}, {}); "
          "ground-truth names may be wrong",
          frame.rec.detected.size(), frame.rec.possible.size(), pick["recognition"]["detected"].get<int>(),
          pick["recognition"]["possible"].get<int>());
    attempts.push_back(judge(context, frame, c, pick));
  }

  // The paper's result (§8, Fig. 16), checked on the detected+possible attempt.
  const Attempt& dp = attempts[0];
  const Attempt& det = attempts[1];
  const int highest = frame.order.empty() ? -1 : frame.order.front();
  std::vector<std::string> failed;
  if (highest < 0 || dp.first_candidate != highest)
    failed.push_back("the first candidate tried is not the highest detected object");
  if (dp.first_truth != 0) failed.push_back("the first candidate is " + paper_name(dp.first_truth) + ", not object 1");
  // The paper's object 3 is hidden: recognition must not find it (within 2 cm of its centre).
  for (std::size_t i = 0; i < frame.rec.detected.size(); ++i) {
    const auto t = truth_of_detected(context, frame, static_cast<int>(i));
    if (t.first == 2 && t.second < 0.02) {
      failed.push_back("object 3 is detected (detected " + std::to_string(i) + "), not only a possible object");
      break;
    }
  }
  if (!dp.first_rejected_possible)
    failed.push_back("the first candidate was not rejected because of a possible object");
  else if (dp.possible_truth != 2)
    failed.push_back("the possible box that rejected it lies on " + paper_name(dp.possible_truth) + ", not object 3");
  if (dp.pick.value("target_actual", -1) != 1)
    failed.push_back("the object grasped is " + paper_name(dp.pick.value("target_actual", -1)) + ", not object 2");
  if (dp.pick["outcome"] != "success") failed.push_back("the pick's outcome is " + outcome_text(dp.pick) + ", not success");

  std::ostringstream md;
  md << "Scene '" << scene.name << "' (seed " << scene.seed << "): three castings, object 3 lying below objects 1 and 2. "
     << "First frame: " << frame.rec.stats.planes << " planes, " << frame.rec.stats.cylinders << " cylinders, "
     << frame.rec.stats.votes << " votes, " << frame.rec.detected.size() << " detected, " << frame.rec.possible.size()
     << " possible objects. Object n = drop.placed[n-1]; ground truth is used only for these names and the visible fractions (";
  for (std::size_t i = 0; i < frame.truth.size(); ++i)
    md << (i ? ", " : "") << paper_name(frame.truth[i].id) << " "
       << static_cast<int>(std::lround(100 * frame.truth[i].visible_fraction)) << " %";
  md << ").\n\n";
  md << "| condition | candidates tried, in order | target | object grasped | outcome |\n|---|---|---|---|---|\n";
  for (const Attempt& a : attempts) {
    std::string tried = a.tried;
    for (std::size_t p = tried.find('\n'); p != std::string::npos && p + 1 < tried.size(); p = tried.find('\n', p))
      tried.replace(p, 1, "<br>");
    if (!tried.empty() && tried.back() == '\n') tried.pop_back();
    md << "| " << to_string(a.condition) << " | " << (tried.empty() ? "—" : tried) << " | "
       << (a.pick.contains("target")
               ? "detected " + std::to_string(a.pick["target"].get<int>()) + " (" + paper_name(a.target_truth) + ")"
               : "none")
       << " | " << paper_name(a.pick.value("target_actual", -1)) << " | " << outcome_text(a.pick) << " |\n";
  }
  md << "\nPaper (Fig. 16): object 1 rejected because of the possible object representing object 3; object 2 picked.\n";
  md << "Contrast (Fig. 8), detected only: target " << paper_name(det.target_truth) << ", outcome " << outcome_text(det.pick)
     << ".\n";
  md << "\nVerdict: " << (failed.empty() ? "the paper's result holds." : "the paper's result does NOT hold:") << "\n";
  for (const auto& f : failed) md << "- " << f << "\n";
  md << "\n| detected + possible | detected only |\n|---|---|\n"
     << "| ![](images-detected+possible/overlay.png) | ![](images-detected/overlay.png) |\n"
     << "| ![](images-detected+possible/depth_color.png) | ![](images-detected/depth_color.png) |\n";

  Json log = Json::object();
  for (const Attempt& a : attempts) log[to_string(a.condition)] = a.pick;
  log["holds"] = failed.empty();
  log["failed"] = failed;
  write_atomically(dir / "experiment.md", [&](std::ostream& os) { os << md.str(); });
  write_atomically(dir / "experiment.json", [&](std::ostream& os) { os << log.dump(2) << '\n'; });
  std::fputs(md.str().c_str(), stdout);
  std::printf("wrote %s/{experiment.md, experiment.json, images-*/}\n", dir.string().c_str());
  return failed.empty() ? 0 : 1;
}

}  // namespace binpick::app
