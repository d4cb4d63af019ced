// The CLI's contract: exit 0 ok, 2 bad input with one line naming what is wrong, never a crash.
#include "binpick/app/cli.hpp"
#include "binpick/app/default_scene.hpp"
#include "binpick/core/mesh.hpp"
#include "binpick/core/model_io.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace binpick::app {
namespace {

int run_args(std::vector<std::string> args) {
  args.insert(args.begin(), "binpick");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return run_cli(static_cast<int>(argv.size()), argv.data());
}

const std::string kScenes = std::string(BINPICK_TEST_DATA) + "/scenes/";

TEST(CliTest, VersionAndHelp) {
  EXPECT_EQ(run_args({"--version"}), 0);
  EXPECT_EQ(run_args({"run", "--help"}), 0);
}

TEST(CliTest, BadInputExitsTwoWithOneLine) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_args({"validate", kScenes + "bad/unknown_key.yaml"}), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "binpick: error: " + kScenes +
                     "bad/unknown_key.yaml:3: key 'objects[0].cuont': unknown key (expected one of: model, count)\n");
  EXPECT_EQ(run_args({"no-such-command"}), 2);
  EXPECT_EQ(run_args({"validate"}), 2);  // missing argument
  EXPECT_EQ(run_args({"trials", kScenes + "tiny.yaml", "--trials", "0"}), 2);
  EXPECT_EQ(run_args({"run", "--condition", "everything"}), 2);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_args({"run", "--mode", "sideways"}), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "binpick: error: --mode: expected physical or kinematic, got 'sideways'\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_args({"trials", kScenes + "tiny.yaml", "--trials", "4", "--shard", "5/4"}), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "binpick: error: --shard: expected K/M with 1 <= K <= M <= 100000, got '5/4'\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_args({"merge", "/nonexistent/shard-1", "--out", "/tmp/binpick_cli_merge"}), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "binpick: error: /nonexistent/shard-1: not a folder (expected a shard's --out folder)\n");
}

TEST(CliTest, ValidateLoadsEveryReferencedFile) {
  // The stub "model" resolves as a path but is not a model file: validate must load it and fail.
  EXPECT_EQ(run_args({"validate", kScenes + "good.yaml"}), 2);
  EXPECT_EQ(run_args({"validate", kScenes + "tiny.yaml"}), 0);
  EXPECT_EQ(run_args({"validate", std::string(BINPICK_SOURCE_DIR) + "/scenes/default.yaml"}), 0);
}

TEST(CliTest, RecognizeRejectsMismatchedCamera) {
  EXPECT_EQ(run_args({"recognize", "--depth", "/nonexistent/depth.png", "--camera", "/nonexistent/c.json", "--model", "m.yaml"}), 2);
}

TEST(CliTest, EmbeddedDefaultSceneIsScenesDefaultYaml) {
  std::ifstream in(std::string(BINPICK_SOURCE_DIR) + "/scenes/default.yaml");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), std::string(kDefaultSceneYaml));
}

// `binpick model` on a bare mesh: grasps synthesized, printed and written best first; a gripper
// file or flags change the gripper; bad ones exit 2 with one line.
class CliModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("binpick_cli_model_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    save_stl(make_box_mesh({0.02, 0.015, 0.012}), mesh());  // 40 x 30 x 24 mm
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string mesh() const { return (dir_ / "box.stl").string(); }
  std::string yaml() const { return (dir_ / "box.yaml").string(); }
  std::filesystem::path dir_;
};

const std::string kGrippers = std::string(BINPICK_TEST_DATA) + "/grippers/";

TEST_F(CliModelTest, PrintsAndWritesRankedGrasps) {
  testing::internal::CaptureStdout();
  ASSERT_EQ(run_args({"model", mesh(), "--out", yaml()}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  const ObjectModel m = load_model(yaml());
  ASSERT_GE(m.grasps.size(), 3u);
  EXPECT_NE(out.find("grasps: " + std::to_string(m.grasps.size()) + " synthesized for jaws opening to 160 mm"), std::string::npos)
      << out;
  EXPECT_NE(out.find("  g0   1.000      24.0"), std::string::npos) << "the best, across the 24 mm faces' centres\n" << out;
  EXPECT_NE(out.find("wrote " + yaml() + " (" + std::to_string(m.grasps.size()) + " grasps)"), std::string::npos);
  for (std::size_t i = 1; i < m.grasps.size(); ++i) {
    ASSERT_TRUE(m.grasps[i].quality);
    EXPECT_GE(m.grasps[i - 1].quality->score, m.grasps[i].quality->score);
  }
}

TEST_F(CliModelTest, GripperFileAndFlagsSetTheGripper) {
  testing::internal::CaptureStdout();
  ASSERT_EQ(run_args({"model", mesh(), "--gripper", kGrippers + "narrow.yaml", "--max-grasps", "2", "--out", yaml()}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("opening to 50 mm (friction 0.3, clearance 5.0 mm)"), std::string::npos) << out;
  const ObjectModel m = load_model(yaml());
  ASSERT_EQ(m.grasps.size(), 2u);
  for (const GraspPoint& g : m.grasps) EXPECT_LE(g.jaw_opening, 0.05 + 1e-12);
  EXPECT_NEAR(m.grasps[0].jaw_opening, 0.024 + 0.005, 1e-9);
}

TEST_F(CliModelTest, TooWideForTheJawsWarnsAndWritesNoGrasps) {
  testing::internal::CaptureStdout();
  ASSERT_EQ(run_args({"model", mesh(), "--max-opening", "0.02", "--out", yaml()}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("binpick: warning: box: no grasp synthesized: the part is too wide for the jaws: its narrowest antipodal "
                     "contact pair is 24.0 mm apart, which with the clearance of 10.0 mm needs an opening of 34.0 mm; the "
                     "gripper opens to 20.0 mm\n"),
            std::string::npos)
      << out;
  EXPECT_TRUE(load_model(yaml()).grasps.empty());
}

TEST_F(CliModelTest, BadGripperFilesAndFlagsExitTwoWithOneLine) {
  const auto error_of = [&](std::vector<std::string> args) {
    testing::internal::CaptureStderr();
    testing::internal::CaptureStdout();
    const int code = run_args(std::move(args));
    testing::internal::GetCapturedStdout();
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(code, 2) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    return err;
  };
  EXPECT_EQ(error_of({"model", mesh(), "--gripper", kGrippers + "unknown_key.yaml"}),
            "binpick: error: " + kGrippers +
                "unknown_key.yaml:2: key 'finger_lenght': unknown key (expected one of: palm_half_extents, "
                "finger_half_extents, max_opening, finger_reach, capture_along_jaw, capture_across_jaw, capture_angle, "
                "grip_force, finger_friction, closing_speed, clearance)\n");
  EXPECT_EQ(error_of({"model", mesh(), "--gripper", kGrippers + "out_of_range.yaml"}),
            "binpick: error: " + kGrippers + "out_of_range.yaml:1: key 'max_opening': value -0.1 out of range [0.001, 2]\n");
  EXPECT_EQ(error_of({"model", mesh(), "--gripper", kGrippers + "no_such_gripper.yaml"}),
            "binpick: error: " + kGrippers + "no_such_gripper.yaml: gripper file not found\n");
  EXPECT_NE(error_of({"model", mesh(), "--friction", "20"}).find("--friction"), std::string::npos);
  EXPECT_NE(error_of({"model", mesh(), "--max-grasps", "0"}).find("--max-grasps"), std::string::npos);
  EXPECT_NE(error_of({"model", mesh(), "--clearance", "abc"}).find("--clearance"), std::string::npos);
}

TEST(CliTest, ModelWritesTheNameItPrintsAndReExtractsAModelFile) {
  const auto dir = std::filesystem::temp_directory_path() / "binpick_cli_model_name";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "again");
  const std::string block = std::string(BINPICK_SOURCE_DIR) + "/models/block/block.stl";
  testing::internal::CaptureStdout();
  ASSERT_EQ(run_args({"model", block, "--name", "my_block", "--out", (dir / "m.yaml").string()}), 0);
  EXPECT_NE(testing::internal::GetCapturedStdout().find("model my_block ("), std::string::npos);
  EXPECT_EQ(load_model(dir / "m.yaml").name, "my_block");
  // A model file in, with what it declares; the mesh path follows the new file's folder.
  testing::internal::CaptureStdout();
  ASSERT_EQ(run_args({"model", (dir / "m.yaml").string(), "--out", (dir / "again" / "m.yaml").string()}), 0);
  testing::internal::GetCapturedStdout();
  const ObjectModel again = load_model(dir / "again" / "m.yaml");
  EXPECT_EQ(again.name, "my_block");
  EXPECT_EQ(again.planes.size(), 11u);
  // The synthesized grasps are made again, not added to the ones the file had.
  const ObjectModel first = load_model(dir / "m.yaml");
  ASSERT_FALSE(first.grasps.empty());
  ASSERT_EQ(again.grasps.size(), first.grasps.size());
  for (std::size_t i = 0; i < first.grasps.size(); ++i) EXPECT_EQ(again.grasps[i].contact_a_O, first.grasps[i].contact_a_O) << i;
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_args({"model", (dir / "m.yaml").string(), "--scale", "0.001"}), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "binpick: error: --scale: " + (dir / "m.yaml").string() + " is a model file, whose scale key sets the scale\n");
  std::filesystem::remove_all(dir);
}

TEST(CliTest, ABadExtractionToleranceExitsTwoWithOneLine) {
  const std::string bad = std::string(BINPICK_TEST_DATA) + "/models/bad_extraction.yaml";
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_args({"model", bad}), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_EQ(err, "binpick: error: " + bad + ":7: extraction.coplanar_gap: expected a number in [0, 0.05] m, got '-0.001'\n");
}

// What a new user sees first (`scripts/run`): the default trial picks, and writes its outputs.
TEST(CliTest, RunOnTheDefaultSceneAttemptsPicks) {
  const auto dir = std::filesystem::temp_directory_path() / "binpick_cli_default_run";
  std::filesystem::remove_all(dir);
  testing::internal::CaptureStdout();
  ASSERT_EQ(run_args({"run", "--out", dir.string()}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("pick success"), std::string::npos) << out;
  EXPECT_NE(out.find("physical execution"), std::string::npos) << out;
  for (const char* f : {"picks.jsonl", "summary.json", "timings.json", "depth.png", "camera.json", "overlay.png", "hough.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  std::ifstream picks(dir / "picks.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(picks, line));
  const auto first = nlohmann::json::parse(line);
  EXPECT_EQ(first["attempt"], 0);
  EXPECT_NE(first["outcome"], "no-safe-pick") << line.substr(0, 400);
  // Every executed pick carries its physical outcome and what it did to the pile.
  const std::set<std::string> outcomes{"success",   "collision",         "grasp-miss", "slipped",
                                       "entangled", "carried-collision", "below-rim"};
  int executed = 0;
  for (std::string l = line; !l.empty(); l = std::getline(picks, l) ? l : std::string()) {
    const auto pick = nlohmann::json::parse(l);
    if (pick["outcome"] == "no-safe-pick") continue;
    ++executed;
    EXPECT_TRUE(outcomes.count(pick["outcome"].get<std::string>())) << pick["outcome"];
    EXPECT_TRUE(pick.contains("disturbed") && pick.contains("carried_out")) << l.substr(0, 400);
    if (pick["outcome"] == "success") {
      EXPECT_EQ(pick["carried_out"].front(), pick["target_actual"]);
    }
  }
  EXPECT_GE(executed, 1);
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
  const int code = run_args({"paper-experiment", "--out", dir.string()});
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(code, 0) << out;
  const auto log = nlohmann::json::parse(std::ifstream(dir / "experiment.json"));
  EXPECT_TRUE(log["holds"].get<bool>()) << log["failed"].dump();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace binpick::app
