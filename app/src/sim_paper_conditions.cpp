// Figs. 7–9 regenerated as a paired experiment: every condition runs the same trials (trial i of
// master seed S drops the same heap under each), so the conditions are compared trial by trial
// (paired bootstrap, sign test) as well as pick by pick (risk difference, risk ratio, z test).
#include "binpick/app/batch.hpp"
#include "binpick/app/commands.hpp"
#include "binpick/app/paired_stats.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>
#include <sstream>

namespace binpick::app {
namespace {

constexpr int kResamples = 10000;
/// Master seeds below this are for tuning recognition and planning; reported results use the rest.
constexpr std::uint64_t kFirstHeldOutSeed = 10000;

/// One per-trial measure: its name in tables and JSON, and how a trial record gives count and base.
struct Measure {
  const char* key;
  const char* label;
  bool percent;  ///< a rate shown in %, else a count per trial
  TrialCount (*of)(const Json& record);
};

/// Collisions by what was hit ({"undetected": n, "bin": n, ...}), summed.
long long summed(const Json& collisions) {
  long long n = 0;
  for (const auto& [k, v] : collisions.items()) n += v.get<long long>();
  return n;
}

double attempts_of(const Json& r) { return r["attempts"].get<double>(); }

const Measure kMeasures[] = {
    {"undetected_collisions_per_pick", "collisions with undetected objects per pick", true,
     [](const Json& r) {
       return TrialCount{r["collisions"]["undetected"].get<double>(), attempts_of(r)};
     }},
    {"collisions_per_pick", "collisions per pick (any)", true,
     [](const Json& r) {
       return TrialCount{static_cast<double>(summed(r["collisions"])), attempts_of(r)};
     }},
    {"pick_success", "pick success", true,
     [](const Json& r) {
       return TrialCount{r["successes"].get<double>(), attempts_of(r)};
     }},
    {"objects_picked", "objects picked", true,
     [](const Json& r) {
       return TrialCount{r["picked"].get<double>(), r["objects"].get<double>()};
     }},
    {"bin_cleared", "bins cleared", true,
     [](const Json& r) {
       return TrialCount{r["cleared"].get<bool>() ? 1.0 : 0.0, 1.0};
     }},
    {"shakes_per_trial", "shakes per trial", false,
     [](const Json& r) {
       return TrialCount{r["shakes"].get<double>(), 1.0};
     }},
    {"picks_per_trial", "pick attempts per trial", false,
     [](const Json& r) {
       return TrialCount{attempts_of(r), 1.0};
     }},
};

const Measure& measure(const std::string& key) {
  for (const Measure& m : kMeasures)
    if (key == m.key) return m;
  throw std::logic_error("no measure " + key);
}

std::vector<Json> read_records(const std::filesystem::path& path) {
  std::ifstream is(path, std::ios::binary);
  require_input(static_cast<bool>(is), path.string() + ": cannot read the batch's trials");
  std::vector<Json> records;
  std::string line;
  while (std::getline(is, line))
    if (!line.empty()) records.push_back(Json::parse(line));
  return records;
}

bool ok(const Json& r) { return r.value("status", "") == "ok"; }

Json interval_json(const Interval& i) { return Json{{"estimate", i.estimate}, {"low", i.low}, {"high", i.high}}; }

std::string pct(double x) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.1f", 100 * x);
  return b;
}

std::string value_text(const Measure& m, double x) {
  char b[32];
  if (m.percent)
    std::snprintf(b, sizeof(b), "%.1f %%", 100 * x);
  else
    std::snprintf(b, sizeof(b), "%.2f", x);
  return b;
}

std::string interval_text(const Measure& m, const Interval& i) {
  char b[96];
  if (m.percent)
    std::snprintf(b, sizeof(b), "%.1f %% [%.1f, %.1f]", 100 * i.estimate, 100 * i.low, 100 * i.high);
  else
    std::snprintf(b, sizeof(b), "%.2f [%.2f, %.2f]", i.estimate, i.low, i.high);
  return b;
}

std::string difference_text(const Measure& m, const Interval& i) {
  char b[96];
  if (m.percent)
    std::snprintf(b, sizeof(b), "%+.1f [%+.1f, %+.1f] points", 100 * i.estimate, 100 * i.low, 100 * i.high);
  else
    std::snprintf(b, sizeof(b), "%+.2f [%+.2f, %+.2f]", i.estimate, i.low, i.high);
  return b;
}

std::string p_text(double p) {
  char b[32];
  if (p < 1e-4)
    std::snprintf(b, sizeof(b), "%.1e", p);
  else
    std::snprintf(b, sizeof(b), "%.4f", p);
  return b;
}

struct ConditionRun {
  Condition condition;
  Json summary;
  std::vector<Json> records;
};

/// The point's identity, checked on --resume so that trials of other settings are never mixed in.
Json point_json(const Scene& scene, const PaperCommand& command, std::uint64_t seed, ExecutionMode mode) {
  return Json{{"scene", scene.source.empty() ? std::string("(embedded default)") : scene.source.string()},
              {"overrides", command.overrides},
              {"seed", seed},
              {"execution", to_string(mode)}};
}

}  // namespace

int run_paper_conditions_command(const PaperCommand& command) {
  std::string scene_yaml;  // the edited text when --set is given: the batches' scene hash covers the overrides
  const Scene scene = load_scene_with_overrides(command.scene, command.overrides, &scene_yaml);
  const TrialContext context = load_context(scene);
  const std::uint64_t seed = command.seed.value_or(scene.seed);
  const ExecutionMode mode = command.mode.value_or(scene.execution.mode);
  const std::filesystem::path dir = command.out;
  std::filesystem::create_directories(dir);
  const std::vector<Condition> conditions =
      command.conditions.empty() ? std::vector<Condition>{Condition::kKnown, Condition::kDetected, Condition::kDetectedPossible}
                                 : command.conditions;

  for (std::size_t i = 0; i < conditions.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      require_input(conditions[i] != conditions[k],
                    std::string("--conditions: ") + to_string(conditions[i]) + " given twice (expected each at most once)");

  const Json point = point_json(scene, command, seed, mode);
  const auto point_path = dir / "point.json";
  if (command.resume && std::filesystem::exists(point_path)) {
    const Json old = Json::parse(read_text_file(point_path));
    require_input(old == point, point_path.string() + ": --resume found a run of other settings (" + old.dump() + ", now " +
                                    point.dump() + ")");
  }
  write_atomically(point_path, [&](std::ostream& os) { os << point.dump(2) << '\n'; });

  std::vector<ConditionRun> runs;
  for (const Condition c : conditions) {
    BatchOptions options;
    options.trials = command.trials;
    options.jobs = command.jobs;
    options.seed = seed;
    options.condition = c;
    options.mode = mode;
    options.out_dir = dir / (std::string("trials-") + to_string(c));
    options.resume = command.resume && std::filesystem::exists(options.out_dir / "run.json");
    options.scene_yaml = scene_yaml;
    ConditionRun run{c, run_batch(context, options).summary, {}};
    run.records = read_records(options.out_dir / "trials.jsonl");
    runs.push_back(std::move(run));
    if (command.images) {
      // One scene's environment boxes per condition (white detected, gray possible, green known).
      TrialOptions one;
      one.condition = c;
      one.mode = mode;
      one.image_dir = dir / (std::string("images-") + to_string(c));
      std::filesystem::create_directories(one.image_dir);
      (void)run_trial(context, seed, 0, one);
    }
  }

  const std::string execution = to_string(mode);
  const bool held_out = seed >= kFirstHeldOutSeed;
  Json out;
  out["scene"] = point["scene"];
  out["scene_name"] = scene.name;
  out["objects"] = scene.object_count();
  out["overrides"] = command.overrides;
  out["seed"] = seed;
  out["held_out"] = held_out;
  out["trials"] = command.trials;
  out["execution"] = execution;
  out["sensor"] = scene.sensor.preset == SensorPreset::kIdeal          ? "ideal"
                  : scene.sensor.preset == SensorPreset::kLightSection ? "light-section"
                                                                       : "kinect-like";
  out["low_threshold"] = scene.recognition.low_threshold;
  out["box_inflation"] = scene.planning.box_inflation;
  out["possible_inflation"] = scene.planning.possible_inflation;

  std::ostringstream md;
  md << command.trials << " trials per condition on '" << scene.name << "' (" << scene.object_count() << " objects";
  for (const auto& o : command.overrides) md << ", " << o;
  md << "), master seed " << seed << ": trial i drops the same heap under every condition. Execution: " << execution << ". "
     << (held_out ? "Held-out seeds (from 10 000 up; recognition and planning are tuned on seeds below 10 000)."
                  : "Tuning seeds (below 10 000): not for reported results.")
     << "\n\nPer condition: per-pick rates with Wilson 95 % intervals; objects picked, bins cleared and shakes with 95 % "
        "bootstrap intervals over trials.\n\n"
     << "| condition | trials | picks | pick success | collisions per pick | collisions with undetected objects per pick | "
        "objects picked | bins cleared | shakes per trial |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  Json per_condition = Json::object();
  for (const ConditionRun& run : runs) {
    const Json& s = run.summary;
    auto wilson = [](const Json& i) {
      char b[96];
      std::snprintf(b, sizeof(b), "%.1f %% [%.1f, %.1f]", 100 * i["rate"].get<double>(), 100 * i["low"].get<double>(),
                    100 * i["high"].get<double>());
      return std::string(b);
    };
    Json measures = Json::object();
    std::map<std::string, Interval> boot;
    for (const Measure& m : kMeasures) {
      std::vector<TrialCount> counts;
      for (const Json& r : run.records)
        if (ok(r)) counts.push_back(m.of(r));
      Rng rng = make_rng(seed, 0, std::string("bootstrap/") + to_string(run.condition) + "/" + m.key);
      const Interval i =
          counts.empty() ? Interval{} : percentile_interval(bootstrap(counts, rng, kResamples), pooled_rate(counts));
      boot[m.key] = i;
      measures[m.key] = interval_json(i);
    }
    md << "| " << to_string(run.condition) << " | " << s["trials"].get<long long>() << " | " << s["attempts"].get<long long>()
       << " | " << wilson(s["pick_success"]) << " | " << wilson(s["collision_rate"]) << " | "
       << wilson(s["undetected_collision_rate"]) << " | " << interval_text(measure("objects_picked"), boot["objects_picked"])
       << " | " << interval_text(measure("bin_cleared"), boot["bin_cleared"]) << " | "
       << interval_text(measure("shakes_per_trial"), boot["shakes_per_trial"]) << " |\n";
    Json c;
    c["summary"] = s;
    c["bootstrap"] = measures;
    per_condition[to_string(run.condition)] = c;
  }
  out["conditions"] = per_condition;

  // The paper's question: what do possible objects change against detected objects alone?
  const ConditionRun* a = nullptr;
  const ConditionRun* b = nullptr;
  for (const ConditionRun& run : runs) {
    if (run.condition == Condition::kDetectedPossible) a = &run;
    if (run.condition == Condition::kDetected) b = &run;
  }
  if (a != nullptr && b != nullptr) {
    // Pairs where both trials ran (an error in either drops the pair).
    std::vector<const Json*> ra, rb;
    for (std::size_t i = 0; i < a->records.size() && i < b->records.size(); ++i)
      if (ok(a->records[i]) && ok(b->records[i])) {
        ra.push_back(&a->records[i]);
        rb.push_back(&b->records[i]);
      }
    require_input(!ra.empty(), dir.string() + ": no trial ran under both detected and detected+possible");
    md << "\nPaired over the " << ra.size() << " trials (detected+possible minus detected; 95 % paired bootstrap interval, "
       << kResamples
       << " resamples of the trials; sign test over the trials' own rates, trials without a pick left out, ties not "
          "counted):\n\n"
       << "| measure | detected | detected+possible | difference [95 %] | trials lower / higher / equal | sign test p |\n"
       << "|---|---|---|---|---|---|\n";
    Json paired = Json::object();
    for (const Measure& m : kMeasures) {
      std::vector<TrialCount> ca, cb;
      for (std::size_t i = 0; i < ra.size(); ++i) {
        ca.push_back(m.of(*ra[i]));
        cb.push_back(m.of(*rb[i]));
      }
      Rng rng = make_rng(seed, 0, std::string("paired-bootstrap/") + m.key);
      const PairedComparison p = compare_paired(ca, cb, rng, kResamples);
      md << "| " << m.label << " | " << value_text(m, p.rate_b) << " | " << value_text(m, p.rate_a) << " | "
         << difference_text(m, p.difference) << " | " << p.sign.negative << " / " << p.sign.positive << " / " << p.sign.ties
         << (p.sign.skipped > 0 ? " (" + std::to_string(p.sign.skipped) + " without a pick)" : std::string()) << " | "
         << p_text(p.sign.p) << " |\n";
      paired[m.key] = Json{{"detected", p.rate_b},
                           {"detected+possible", p.rate_a},
                           {"difference", interval_json(p.difference)},
                           {"trials_lower", p.sign.negative},
                           {"trials_higher", p.sign.positive},
                           {"trials_equal", p.sign.ties},
                           {"trials_without_pick", p.sign.skipped},
                           {"sign_test_p", p.sign.p}};
    }
    out["paired"] = Json{{"pairs", ra.size()}, {"resamples", kResamples}, {"measures", paired}};

    md << "\nPooled over picks (picks treated as independent; detected+possible against detected): risk difference with "
          "Newcombe's hybrid score interval, risk ratio with the Katz log interval, two-proportion z test:\n\n"
       << "| event per pick | detected | detected+possible | risk difference [95 %] | risk ratio [95 %] | p |\n"
       << "|---|---|---|---|---|---|\n";
    Json pooled = Json::object();
    const long long na = a->summary["attempts"].get<long long>(), nb = b->summary["attempts"].get<long long>();
    struct Event {
      const char* key;
      const char* label;
      long long in_a, in_b;
    };
    const Event events[] = {
        {"undetected_collision", "collision with an undetected object", a->summary["collisions"]["undetected"].get<long long>(),
         b->summary["collisions"]["undetected"].get<long long>()},
        {"collision", "collision (any)", summed(a->summary["collisions"]), summed(b->summary["collisions"])},
        {"failure", "failed pick", na - a->summary["successes"].get<long long>(), nb - b->summary["successes"].get<long long>()},
    };
    for (const Event& e : events) {
      if (na == 0 || nb == 0) break;
      const RiskComparison r = compare_risks(e.in_a, na, e.in_b, nb);
      char line[400];
      std::snprintf(line, sizeof(line),
                    "| %s | %lld / %lld (%s %%) | %lld / %lld (%s %%) | %+.1f [%+.1f, %+.1f] points | %.2f [%.2f, %.2f] | %s |\n",
                    e.label, e.in_b, nb, pct(r.risk_b).c_str(), e.in_a, na, pct(r.risk_a).c_str(), 100 * r.difference.estimate,
                    100 * r.difference.low, 100 * r.difference.high, r.ratio.estimate, r.ratio.low, r.ratio.high,
                    p_text(r.p).c_str());
      md << line;
      pooled[e.key] = Json{{"detected", Json{{"events", e.in_b}, {"picks", nb}}},
                           {"detected+possible", Json{{"events", e.in_a}, {"picks", na}}},
                           {"risk_difference", interval_json(r.difference)},
                           {"risk_ratio", interval_json(r.ratio)},
                           {"z", r.z},
                           {"p", r.p}};
    }
    out["pooled"] = pooled;
  }

  write_atomically(dir / "conditions.md", [&](std::ostream& os) { os << md.str(); });
  write_atomically(dir / "conditions.json", [&](std::ostream& os) { os << out.dump(2) << '\n'; });
  std::fputs(md.str().c_str(), stdout);
  std::printf("wrote %s/{conditions.md, conditions.json, point.json, trials-*/%s}\n", dir.string().c_str(),
              command.images ? ", images-*/overlay.png" : "");
  return 0;
}

}  // namespace binpick::app
