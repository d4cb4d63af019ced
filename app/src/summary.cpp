#include "binpick/app/batch.hpp"

#include <cstdio>
#include <map>
#include <sstream>

namespace binpick::app {
namespace {

Json interval_json(const Interval& i) { return Json{{"rate", i.estimate}, {"low", i.low}, {"high", i.high}}; }

}  // namespace

Json summarize(const std::vector<Json>& records, const std::vector<Json>& timings) {
  long long trials = 0, errors = 0, attempts = 0, successes = 0, cleared = 0, objects = 0, picked = 0, grasp_misses = 0,
            shakes = 0;
  std::map<std::string, long long> hits{{"undetected", 0}, {"possible-only", 0}, {"detected", 0}, {"bin", 0}};
  std::map<std::string, long long> outcomes, stops, carried{{"bin", 0}, {"object", 0}};
  long long executed = 0, disturbing = 0, disturbed_parts = 0;
  for (const auto& r : records) {
    ++trials;
    if (r.value("status", "") != "ok") {
      ++errors;
      continue;
    }
    attempts += r["attempts"].get<long long>();
    successes += r["successes"].get<long long>();
    grasp_misses += r["grasp_misses"].get<long long>();
    shakes += r.value("shakes", 0LL);
    objects += r["objects"].get<long long>();
    picked += r["picked"].get<long long>();
    if (r["cleared"].get<bool>()) ++cleared;
    for (auto& [k, v] : r["collisions"].items()) hits[k] += v.get<long long>();
    for (const auto& p : r["picks"]) {
      ++outcomes[p["outcome"].get<std::string>()];
      if (!p.contains("disturbed")) continue;
      // The ids (a trial record) or their count (summary_record()).
      const Json& d = p["disturbed"];
      const long long n = d.is_array() ? static_cast<long long>(d.size()) : d.get<long long>();
      ++executed;
      disturbing += n > 0 ? 1 : 0;
      disturbed_parts += n;
    }
    if (r.contains("carried_collisions"))
      for (auto& [k, v] : r["carried_collisions"].items()) carried[k] += v.get<long long>();
    ++stops[r["stop"].get<std::string>()];
  }
  const long long ok = trials - errors;
  Json s;
  s["trials"] = trials;
  s["failed_trials"] = errors;
  s["attempts"] = attempts;
  s["successes"] = successes;
  s["pick_success"] = interval_json(wilson_interval(successes, attempts));
  s["bin_clearance"] = interval_json(wilson_interval(cleared, ok));
  s["objects_picked_fraction"] = objects > 0 ? static_cast<double>(picked) / static_cast<double>(objects) : 0.0;
  Json per_pick;
  long long collisions = 0;
  for (const auto& [k, v] : hits) {
    per_pick[k] = attempts > 0 ? static_cast<double>(v) / static_cast<double>(attempts) : 0.0;
    collisions += v;
  }
  s["collisions"] = Json(hits);
  s["collisions_per_pick"] = per_pick;
  s["collision_rate"] = interval_json(wilson_interval(collisions, attempts));
  s["undetected_collision_rate"] = interval_json(wilson_interval(hits["undetected"], attempts));
  s["grasp_misses"] = grasp_misses;
  s["objects"] = objects;
  s["picked"] = picked;
  s["shakes"] = shakes;
  s["outcomes"] = Json(outcomes);
  // Every way a pick attempt fails, as a rate per attempt with its Wilson interval.
  Json failure_modes;
  for (const char* kind : {"collision", "grasp-miss", "slipped", "entangled", "carried-collision", "below-rim"}) {
    const long long n = outcomes.count(kind) ? outcomes.at(kind) : 0;
    Json m = interval_json(wilson_interval(n, attempts));
    m["count"] = n;
    failure_modes[kind] = m;
  }
  s["failure_modes"] = failure_modes;
  s["carried_collisions"] = Json(carried);
  Json disturbance = interval_json(wilson_interval(disturbing, executed));
  disturbance["parts_per_pick"] = executed > 0 ? static_cast<double>(disturbed_parts) / static_cast<double>(executed) : 0.0;
  s["picks_disturbing_the_pile"] = disturbance;
  s["stops"] = Json(stops);
  if (!timings.empty()) s["median_ms"] = summarize_timings(timings);
  return s;
}

Json summarize_timings(const std::vector<Json>& timings) {
  std::map<std::string, std::vector<double>> stage;
  for (const auto& t : timings) {
    if (t.contains("drop_ms")) stage["drop"].push_back(t["drop_ms"].get<double>());
    if (t.contains("total_ms")) stage["trial"].push_back(t["total_ms"].get<double>());
    if (!t.contains("picks")) continue;
    for (const auto& p : t["picks"])
      for (const char* k : {"render_ms", "recognize_ms", "plan_ms", "execute_ms", "shake_ms"})
        if (p.contains(k)) stage[std::string(k).substr(0, std::string(k).size() - 3)].push_back(p[k].get<double>());
  }
  Json med = Json::object();
  for (auto& [k, v] : stage) med[k + "_ms"] = median(v);
  return med;
}

std::string format_summary(const Json& s) {
  std::ostringstream os;
  char line[256];
  auto rate = [&](const char* name, const Json& i, const char* extra) {
    std::snprintf(line, sizeof(line), "  %-26s %6.1f %%   [%5.1f, %5.1f] %s\n", name, 100 * i["rate"].get<double>(),
                  100 * i["low"].get<double>(), 100 * i["high"].get<double>(), extra);
    os << line;
  };
  std::snprintf(line, sizeof(line), "trials %lld (%lld failed), pick attempts %lld, successes %lld\n",
                s["trials"].get<long long>(), s["failed_trials"].get<long long>(), s["attempts"].get<long long>(),
                s["successes"].get<long long>());
  os << line;
  if (s.contains("mode")) os << "  " << s["mode"].get<std::string>() << " pick execution\n";
  os << "  measure                      value    Wilson 95 %\n";
  rate("pick success", s["pick_success"], "");
  rate("bin clearance", s["bin_clearance"], "(trials with every object picked)");
  rate("collision rate", s["collision_rate"], "(per pick)");
  rate("  with undetected objects", s["undetected_collision_rate"], "(per pick)");
  std::snprintf(line, sizeof(line), "  objects picked             %lld of %lld (%.1f %%), bin shaken %lld times\n",
                s["picked"].get<long long>(), s["objects"].get<long long>(), 100 * s["objects_picked_fraction"].get<double>(),
                s["shakes"].get<long long>());
  os << line;
  os << "  failure modes per pick:\n";
  for (auto& [k, v] : s["failure_modes"].items()) {
    if (v["count"].get<long long>() == 0 && k != "collision" && k != "grasp-miss") continue;
    std::snprintf(line, sizeof(line), "    %-24s %6.1f %%   [%5.1f, %5.1f] (%lld)\n", k.c_str(), 100 * v["rate"].get<double>(),
                  100 * v["low"].get<double>(), 100 * v["high"].get<double>(), v["count"].get<long long>());
    os << line;
  }
  if (s["failure_modes"]["carried-collision"]["count"].get<long long>() > 0) {
    std::snprintf(line, sizeof(line), "    (carried part struck the bin %lld times, a part %lld times)\n",
                  s["carried_collisions"]["bin"].get<long long>(), s["carried_collisions"]["object"].get<long long>());
    os << line;
  }
  {
    const Json& d = s["picks_disturbing_the_pile"];
    std::snprintf(line, sizeof(line), "  %-26s %6.1f %%   [%5.1f, %5.1f] (%.2f parts moved > 5 mm or turned > 5 deg per pick)\n",
                  "picks disturbing the pile", 100 * d["rate"].get<double>(), 100 * d["low"].get<double>(),
                  100 * d["high"].get<double>(), d["parts_per_pick"].get<double>());
    os << line;
  }
  os << "  collisions per pick:";
  for (auto& [k, v] : s["collisions_per_pick"].items()) {
    std::snprintf(line, sizeof(line), "  %s %.3f", k.c_str(), v.get<double>());
    os << line;
  }
  os << "\n  outcomes:";
  for (auto& [k, v] : s["outcomes"].items()) os << "  " << k << " " << v.get<long long>();
  os << "\n  trial ends:";
  for (auto& [k, v] : s["stops"].items()) os << "  " << k << " " << v.get<long long>();
  os << "\n";
  if (s.contains("median_ms")) {
    os << "  median time (ms):";
    for (auto& [k, v] : s["median_ms"].items()) {
      std::snprintf(line, sizeof(line), "  %s %.1f", k.substr(0, k.size() - 3).c_str(), v.get<double>());
      os << line;
    }
    os << "\n";
  }
  if (s.contains("trials_per_hour")) {
    std::snprintf(line, sizeof(line), "  throughput: %.0f trials/hour with %d jobs\n", s["trials_per_hour"].get<double>(),
                  s["jobs"].get<int>());
    os << line;
  }
  return os.str();
}

}  // namespace binpick::app
