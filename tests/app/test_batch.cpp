// Monte-Carlo batches: trial i depends on (seed, i) only, so the log is identical for any number
// of jobs, and an interrupted batch resumed gives the uninterrupted log.
#include "binpick/app/batch.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace binpick::app {
namespace {

const std::string kTiny = std::string(BINPICK_TEST_DATA) + "/scenes/tiny.yaml";

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("binpick_batch_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

class BatchTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { context_ = new TrialContext(load_context(load_scene(kTiny))); }
  static void TearDownTestSuite() { delete context_; }
  static TrialContext* context_;
};
TrialContext* BatchTest::context_ = nullptr;

TEST_F(BatchTest, SameSeedSameLogForAnyJobCountAndAfterResume) {
  BatchOptions options;
  options.trials = 4;
  options.seed = 11;

  options.jobs = 1;
  options.out_dir = fresh_dir("j1");
  const Json s1 = run_batch(*context_, options);
  const std::string log1 = read_text_file(options.out_dir / "trials.jsonl");

  options.jobs = 2;
  options.out_dir = fresh_dir("j2");
  const Json s2 = run_batch(*context_, options);
  const std::string log2 = read_text_file(options.out_dir / "trials.jsonl");
  EXPECT_EQ(log1, log2);
  EXPECT_EQ(s1["pick_success"], s2["pick_success"]);
  EXPECT_EQ(s1["attempts"].get<int>(), s2["attempts"].get<int>());
  EXPECT_GT(s1["attempts"].get<int>(), 0);  // the loop really picked

  // Interrupted after two trials with a torn third line, then resumed to four.
  options.jobs = 1;
  options.trials = 2;
  options.out_dir = fresh_dir("resume");
  (void)run_batch(*context_, options);
  { std::ofstream(options.out_dir / "trials.jsonl", std::ios::app) << "{\"trial\": 2, \"status\": \"o"; }
  options.trials = 4;
  options.resume = true;
  (void)run_batch(*context_, options);
  EXPECT_EQ(read_text_file(options.out_dir / "trials.jsonl"), log1);

  // Resuming with another seed is refused instead of mixing two runs.
  options.seed = 12;
  EXPECT_THROW((void)run_batch(*context_, options), InputError);
}

TEST(SummaryTest, CountsOutcomesAndIntervals) {
  std::vector<Json> records;
  records.push_back(Json::parse(R"({"trial":0,"status":"ok","attempts":4,"successes":3,"grasp_misses":0,"objects":3,
    "picked":3,"cleared":true,"collisions":{"undetected":1,"possible-only":0,"detected":0,"bin":0},"stop":"bin-empty",
    "picks":[{"outcome":"success"},{"outcome":"collision"},{"outcome":"success"},{"outcome":"success"}]})"));
  records.push_back(Json::parse(R"({"trial":1,"status":"error","error":"boom"})"));
  const Json s = summarize(records, {});
  EXPECT_EQ(s["trials"].get<int>(), 2);
  EXPECT_EQ(s["failed_trials"].get<int>(), 1);
  EXPECT_NEAR(s["pick_success"]["rate"].get<double>(), 0.75, 1e-12);
  EXPECT_NEAR(s["collisions_per_pick"]["undetected"].get<double>(), 0.25, 1e-12);
  EXPECT_EQ(s["outcomes"]["collision"].get<int>(), 1);
  EXPECT_NEAR(s["bin_clearance"]["rate"].get<double>(), 1.0, 1e-12);
  EXPECT_FALSE(format_summary(s).empty());
}

}  // namespace
}  // namespace binpick::app
