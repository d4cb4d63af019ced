// `binpick paper-conditions`: every condition on the same trials, compared trial by trial.
#include "binpick/app/cli.hpp"
#include "binpick/core/file_util.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace binpick::app {
namespace {

int run_conditions_cli(std::vector<std::string> args) {
  args.insert(args.begin(), "binpick");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  const int code = run_cli(static_cast<int>(argv.size()), argv.data());
  (void)testing::internal::GetCapturedStdout();
  return code;
}

const std::string kConditionsTiny = std::string(BINPICK_TEST_DATA) + "/scenes/tiny.yaml";

std::filesystem::path fresh(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("binpick_paper_conditions_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

nlohmann::json read_json(const std::filesystem::path& path) { return nlohmann::json::parse(read_text_file(path)); }

TEST(PaperConditions, PairedComparisonOfTheSameTrials) {
  const auto dir = fresh("paired");
  ASSERT_EQ(
      run_conditions_cli({"paper-conditions", "--scene", kConditionsTiny, "--trials", "3", "--seed", "10000", "--conditions", "detected,detected+possible",
           "--set", "loop.max_attempts=4", "--mode", "kinematic", "--no-images", "--out", dir.string()}),
      0);
  const auto j = read_json(dir / "conditions.json");
  EXPECT_EQ(j["execution"], "kinematic");
  EXPECT_NE(read_text_file(dir / "conditions.md").find("Execution: kinematic."), std::string::npos);
  EXPECT_EQ(j["seed"], 10000);
  EXPECT_TRUE(j["held_out"].get<bool>());
  EXPECT_EQ(j["overrides"], nlohmann::json::array({"loop.max_attempts=4"}));
  ASSERT_TRUE(j["conditions"].contains("detected"));
  ASSERT_TRUE(j["conditions"].contains("detected+possible"));
  EXPECT_FALSE(j["conditions"].contains("known"));
  EXPECT_FALSE(std::filesystem::exists(dir / "images-detected"));

  // The same trial seeds: trial i's drop is the same heap, so both conditions start from the same objects.
  std::vector<nlohmann::json> det, dp;
  for (auto [name, out] : {std::pair{"detected", &det}, std::pair{"detected+possible", &dp}}) {
    std::ifstream is(dir / (std::string("trials-") + name) / "trials.jsonl");
    for (std::string line; std::getline(is, line);) out->push_back(nlohmann::json::parse(line));
  }
  ASSERT_EQ(det.size(), 3u);
  ASSERT_EQ(dp.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(det[i]["objects"], dp[i]["objects"]);
    EXPECT_LE(det[i]["attempts"].get<int>(), 4);
  }

  const auto& paired = j["paired"];
  EXPECT_EQ(paired["pairs"], 3);
  const auto& m = paired["measures"];
  for (const char* key : {"undetected_collisions_per_pick", "collisions_per_pick", "pick_success", "objects_picked",
                          "bin_cleared", "shakes_per_trial", "picks_per_trial"}) {
    ASSERT_TRUE(m.contains(key)) << key;
    const auto& d = m[key];
    EXPECT_EQ(d["trials_lower"].get<int>() + d["trials_higher"].get<int>() + d["trials_equal"].get<int>() +
                  d["trials_without_pick"].get<int>(),
              3)
        << key;
    EXPECT_NEAR(d["difference"]["estimate"].get<double>(), d["detected+possible"].get<double>() - d["detected"].get<double>(),
                1e-12)
        << key;
    EXPECT_LE(d["difference"]["low"].get<double>(), d["difference"]["estimate"].get<double>() + 1e-12) << key;
    EXPECT_GE(d["difference"]["high"].get<double>(), d["difference"]["estimate"].get<double>() - 1e-12) << key;
  }
  // Pooled rates agree with the batches' own summaries.
  const auto& s = j["conditions"]["detected"]["summary"];
  long long picked = 0, objects = 0;
  for (const auto& r : det) {
    picked += r["picked"].get<long long>();
    objects += r["objects"].get<long long>();
  }
  EXPECT_DOUBLE_EQ(m["objects_picked"]["detected"].get<double>(), static_cast<double>(picked) / static_cast<double>(objects));
  EXPECT_DOUBLE_EQ(m["pick_success"]["detected"].get<double>(), s["pick_success"]["rate"].get<double>());
  const auto& pooled = j["pooled"]["undetected_collision"];
  EXPECT_EQ(pooled["detected"]["picks"], s["attempts"]);
  EXPECT_EQ(pooled["detected"]["events"], s["collisions"]["undetected"]);

  // Deterministic, the bootstrap included, for any number of jobs.
  const auto dir2 = fresh("paired_j2");
  ASSERT_EQ(
      run_conditions_cli({"paper-conditions", "--scene", kConditionsTiny, "--trials", "3", "--seed", "10000", "--conditions", "detected,detected+possible",
           "--set", "loop.max_attempts=4", "--mode", "kinematic", "--no-images", "--jobs", "2", "--out", dir2.string()}),
      0);
  EXPECT_EQ(read_text_file(dir / "conditions.md"), read_text_file(dir2 / "conditions.md"));

  // --resume refuses a folder of other settings: another scene key, another execution mode.
  EXPECT_EQ(run_conditions_cli({"paper-conditions", "--scene", kConditionsTiny, "--trials", "3", "--seed", "10000", "--conditions", "detected", "--set",
                 "loop.max_attempts=4", "--mode", "physical", "--no-images", "--resume", "--out", dir.string()}),
            2);
  EXPECT_EQ(run_conditions_cli({"paper-conditions", "--scene", kConditionsTiny, "--trials", "3", "--seed", "10000", "--conditions", "detected", "--set",
                 "loop.max_attempts=5", "--no-images", "--resume", "--out", dir.string()}),
            2);
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(dir2);
}

TEST(PaperConditions, BadArgumentsExitTwo) {
  const auto dir = fresh("bad");
  EXPECT_EQ(run_conditions_cli({"paper-conditions", "--scene", kConditionsTiny, "--conditions", "detected,everything", "--out", dir.string()}), 2);
  EXPECT_EQ(run_conditions_cli({"paper-conditions", "--scene", kConditionsTiny, "--conditions", "detected,detected", "--out", dir.string()}), 2);
  EXPECT_EQ(run_conditions_cli({"paper-conditions", "--scene", kConditionsTiny, "--set", "loop.max_attempts", "--out", dir.string()}), 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace binpick::app
