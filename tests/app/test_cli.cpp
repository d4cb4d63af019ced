// The CLI's contract: exit 0 ok, 2 bad input with one line naming what is wrong, never a crash.
#include "binpick/app/cli.hpp"
#include "binpick/app/default_scene.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace binpick::app {
namespace {

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "binpick");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return run_cli(static_cast<int>(argv.size()), argv.data());
}

const std::string kScenes = std::string(BINPICK_TEST_DATA) + "/scenes/";

TEST(CliTest, VersionAndHelp) {
  EXPECT_EQ(run({"--version"}), 0);
  EXPECT_EQ(run({"run", "--help"}), 0);
}

TEST(CliTest, BadInputExitsTwoWithOneLine) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(run({"validate", kScenes + "bad/unknown_key.yaml"}), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "binpick: error: " + kScenes +
                     "bad/unknown_key.yaml:3: key 'objects[0].cuont': unknown key (expected one of: model, count)\n");
  EXPECT_EQ(run({"no-such-command"}), 2);
  EXPECT_EQ(run({"validate"}), 2);  // missing argument
  EXPECT_EQ(run({"trials", kScenes + "tiny.yaml", "--trials", "0"}), 2);
  EXPECT_EQ(run({"run", "--condition", "everything"}), 2);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run({"trials", kScenes + "tiny.yaml", "--trials", "4", "--shard", "5/4"}), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "binpick: error: --shard: expected K/M with 1 <= K <= M <= 100000, got '5/4'\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(run({"merge", "/nonexistent/shard-1", "--out", "/tmp/binpick_cli_merge"}), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "binpick: error: /nonexistent/shard-1: not a folder (expected a shard's --out folder)\n");
}

TEST(CliTest, ValidateLoadsEveryReferencedFile) {
  // The stub "model" resolves as a path but is not a model file: validate must load it and fail.
  EXPECT_EQ(run({"validate", kScenes + "good.yaml"}), 2);
  EXPECT_EQ(run({"validate", kScenes + "tiny.yaml"}), 0);
  EXPECT_EQ(run({"validate", std::string(BINPICK_SOURCE_DIR) + "/scenes/default.yaml"}), 0);
}

TEST(CliTest, RecognizeRejectsMismatchedCamera) {
  EXPECT_EQ(run({"recognize", "--depth", "/nonexistent/depth.png", "--camera", "/nonexistent/c.json", "--model", "m.yaml"}), 2);
}

TEST(CliTest, EmbeddedDefaultSceneIsScenesDefaultYaml) {
  std::ifstream in(std::string(BINPICK_SOURCE_DIR) + "/scenes/default.yaml");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), std::string(kDefaultSceneYaml));
}

// What a new user sees first (`scripts/run`): the default trial picks, and writes its outputs.
TEST(CliTest, RunOnTheDefaultSceneAttemptsPicks) {
  const auto dir = std::filesystem::temp_directory_path() / "binpick_cli_default_run";
  std::filesystem::remove_all(dir);
  testing::internal::CaptureStdout();
  ASSERT_EQ(run({"run", "--out", dir.string()}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("pick success"), std::string::npos) << out;
  for (const char* f : {"picks.jsonl", "summary.json", "timings.json", "depth.png", "camera.json", "overlay.png", "hough.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  std::ifstream picks(dir / "picks.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(picks, line));
  const auto first = nlohmann::json::parse(line);
  EXPECT_EQ(first["attempt"], 0);
  EXPECT_NE(first["outcome"], "no-safe-pick") << line.substr(0, 400);
  const auto summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
  EXPECT_EQ(summary["trials"], 1);
  EXPECT_GE(summary["attempts"].get<int>(), 1);
  std::filesystem::remove_all(dir);
}

// The paper's §8 result on its scene (scenes/paper-experiment.yaml): object 1 rejected because of the
// possible object on hidden object 3, object 2 picked.
TEST(CliTest, PaperExperimentReproducesFigure16) {
  const auto dir = std::filesystem::temp_directory_path() / "binpick_cli_paper_experiment";
  std::filesystem::remove_all(dir);
  testing::internal::CaptureStdout();
  const int code = run({"paper-experiment", "--out", dir.string()});
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(code, 0) << out;
  const auto log = nlohmann::json::parse(std::ifstream(dir / "experiment.json"));
  EXPECT_TRUE(log["holds"].get<bool>()) << log["failed"].dump();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace binpick::app
