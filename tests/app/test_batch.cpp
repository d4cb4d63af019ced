// Monte-Carlo batches: trial i depends on (seed, i) only, so the log is identical for any number
// of jobs, after an interruption and resume, and when the batch runs as shards merged afterwards.
// Nothing is lost: write errors stop the batch naming the file, resume refuses another batch's
// folder, a signal leaves a summary of the complete trials.
#include "binpick/app/batch.hpp"
#include "binpick/app/cli.hpp"
#include "binpick/app/commands.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "test_paths.hpp"
#include "../../app/src/batch_files.hpp"

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

namespace binpick::app {
namespace {

namespace fs = std::filesystem;

const std::string kBatchTiny = std::string(BINPICK_TEST_DATA) + "/scenes/tiny.yaml";

fs::path fresh_dir(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("binpick_batch_" + name);
  fs::remove_all(dir);
  return dir;
}

int run_batch_cli(std::vector<std::string> args) {
  args.insert(args.begin(), "binpick");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return run_cli(static_cast<int>(argv.size()), argv.data());
}

std::size_t count_lines(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

/// The message of the InputError that `f` throws ("" when it throws none).
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class BatchTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { context_ = new TrialContext(load_context(load_scene(kBatchTiny))); }
  static void TearDownTestSuite() { delete context_; }
  static TrialContext* context_;

  static BatchOptions options(const std::string& dir, int trials, std::uint64_t seed = 11) {
    BatchOptions o;
    o.trials = trials;
    o.seed = seed;
    o.out_dir = fresh_dir(dir);
    return o;
  }
};
TrialContext* BatchTest::context_ = nullptr;

TEST_F(BatchTest, SameSeedSameLogForAnyJobCountAndAfterResume) {
  BatchOptions o = options("j1", 4);
  const Json s1 = run_batch(*context_, o).summary;
  const std::string log1 = read_text_file(o.out_dir / "trials.jsonl");
  const std::string summary1 = read_text_file(o.out_dir / "summary.json");
  EXPECT_EQ(count_lines(log1), 4u);
  // Batches keep only summary_record()s of the trials in memory: the summary of the full records
  // is the same.
  std::vector<Json> full;
  for (std::size_t p = 0; p < log1.size(); p = log1.find('\n', p) + 1) full.push_back(Json::parse(log1.substr(p, log1.find('\n', p) - p)));
  Json expected = summarize(full, {});
  expected["seed"] = 11;
  expected["condition"] = "detected+possible";
  expected["mode"] = "physical";
  EXPECT_EQ(s1, expected);

  o.jobs = 2;
  o.out_dir = fresh_dir("j2");
  const Json s2 = run_batch(*context_, o).summary;
  EXPECT_EQ(read_text_file(o.out_dir / "trials.jsonl"), log1);
  EXPECT_EQ(read_text_file(o.out_dir / "summary.json"), summary1);  // no wall-clock figure in it
  EXPECT_EQ(s1, s2);
  EXPECT_GT(s1["attempts"].get<int>(), 0);  // the loop really picked
  EXPECT_TRUE(fs::exists(o.out_dir / "timing_summary.json"));

  // Interrupted after two trials with a torn third line, then resumed.
  {
    const auto cut = log1.find('\n', log1.find('\n') + 1) + 1;
    std::ofstream(o.out_dir / "trials.jsonl", std::ios::trunc) << log1.substr(0, cut) << "{\"trial\": 2, \"status\": \"o";
  }
  o.resume = true;
  o.jobs = 1;
  (void)run_batch(*context_, o);
  EXPECT_EQ(read_text_file(o.out_dir / "trials.jsonl"), log1);
  EXPECT_EQ(read_text_file(o.out_dir / "summary.json"), summary1);
  EXPECT_EQ(count_lines(read_text_file(o.out_dir / "timings.jsonl")), 4u);

  // Resuming with another seed is refused instead of mixing two runs.
  o.seed = 12;
  EXPECT_NE(input_error([&] { (void)run_batch(*context_, o); }).find("--resume of another batch: seed 11 against 12"),
            std::string::npos);
}

// Shards run apart (uneven: 5 trials in 2 shards, different job counts) and merged give the bytes
// of one process's run; shard K of M holds the indices i mod M == K - 1.
TEST_F(BatchTest, ShardsMergedAreByteIdenticalToOneRun) {
  BatchOptions whole = options("whole", 5);
  whole.jobs = 2;
  (void)run_batch(*context_, whole);

  std::vector<fs::path> dirs;
  for (int k = 2; k >= 1; --k) {  // order of the folders does not matter
    BatchOptions o = options("shard" + std::to_string(k), 5);
    o.shard = Shard{k, 2};
    o.jobs = k;
    const Json s = run_batch(*context_, o).summary;
    EXPECT_EQ(s["trials"].get<int>(), k == 1 ? 3 : 2);
    EXPECT_EQ(s["shard"]["index"].get<int>(), k);
    const Json manifest = Json::parse(read_text_file(o.out_dir / "run.json"));
    EXPECT_EQ(manifest["indices"], (Json{{"first", k - 1}, {"step", 2}, {"count", k == 1 ? 3 : 2}}));
    std::ifstream log(o.out_dir / "trials.jsonl");
    std::string line;
    for (int i = k - 1; std::getline(log, line); i += 2) EXPECT_EQ(Json::parse(line)["trial"].get<int>(), i);
    dirs.push_back(o.out_dir);
  }
  const fs::path merged = fresh_dir("merged");
  const BatchResult result = merge_shards(dirs, merged);
  EXPECT_EQ(read_text_file(merged / "trials.jsonl"), read_text_file(whole.out_dir / "trials.jsonl"));
  EXPECT_EQ(read_text_file(merged / "summary.json"), read_text_file(whole.out_dir / "summary.json"));
  EXPECT_EQ(count_lines(read_text_file(merged / "timings.jsonl")), 5u);
  EXPECT_EQ(result.timing_summary["timed_trials"].get<int>(), 5);

  // One run is shard 1/1 of its batch: it merges on its own into the same bytes.
  const fs::path again = fresh_dir("merged_single");
  (void)merge_shards({whole.out_dir}, again);
  EXPECT_EQ(read_text_file(again / "summary.json"), read_text_file(whole.out_dir / "summary.json"));
}

// Merge refuses, with one line naming the folder or file, anything that is not the M complete
// shards of one batch. The shards here are written by hand (valid manifests, error records), so
// the test runs no trial.
class MergeErrorTest : public BatchTest {
 protected:
  static fs::path fake_shard(const std::string& name, int k, int m, int trials, std::uint64_t seed = 5) {
    const fs::path dir = fresh_dir(name);
    fs::create_directories(dir);
    Manifest manifest;
    manifest.scene = kBatchTiny;
    manifest.scene_name = "tiny";
    manifest.scene_files = scene_files(*context_);
    manifest.scene_hash = scene_hash(manifest.scene_files);
    manifest.seed = seed;
    manifest.condition = "detected+possible";
    manifest.trials = trials;
    manifest.shard = Shard{k, m};
    write_atomically(dir / "run.json", [&](std::ostream& os) { os << manifest_to_json(manifest).dump(2) << '\n'; });
    std::ofstream log(dir / "trials.jsonl");
    for (long long j = 0; j < manifest.shard.size(trials); ++j)
      log << Json{{"trial", manifest.shard.trial_at(j)}, {"seed", seed}, {"status", "error"}, {"error", "x"}}.dump() << '\n';
    return dir;
  }
  static std::string merge_error(const std::vector<fs::path>& dirs) {
    testing::internal::CaptureStderr();
    const fs::path out = fresh_dir("merge_out");
    std::vector<std::string> args{"merge"};
    for (const auto& d : dirs) args.push_back(d.string());
    args.push_back("--out");
    args.push_back(out.string());
    const int code = run_batch_cli(args);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(code, 2) << err;
    EXPECT_EQ(count_lines(err), 1u) << err;
    EXPECT_FALSE(fs::exists(out / "trials.jsonl"));  // nothing written
    return err;
  }
};

TEST_F(MergeErrorTest, EachBadShardSetIsOneLineExitTwo) {
  const fs::path a = fake_shard("m1", 1, 3, 7), b = fake_shard("m2", 2, 3, 7), c = fake_shard("m3", 3, 3, 7);
  // The good set merges; its error records make the batch "failed": exit 1 after writing.
  const fs::path ok = fresh_dir("m_ok");
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_batch_cli({"merge", c.string(), a.string(), b.string(), "--out", ok.string()}), 1);
  (void)testing::internal::GetCapturedStdout();
  EXPECT_NE(testing::internal::GetCapturedStderr().find("7 of 7 trials failed"), std::string::npos);
  std::ifstream merged(ok / "trials.jsonl");
  std::string line;
  for (int i = 0; i < 7; ++i) {
    ASSERT_TRUE(std::getline(merged, line));
    EXPECT_EQ(Json::parse(line)["trial"].get<int>(), i);
  }
  EXPECT_FALSE(std::getline(merged, line));

  EXPECT_NE(merge_error({a, c}).find("shard 2/3 missing (given: 1, 3"), std::string::npos);
  EXPECT_NE(merge_error({a, b, c, b}).find((b / "run.json").string() + ": shard 2/3 given twice"), std::string::npos);
  const fs::path other = fake_shard("m2_other", 2, 3, 7, /*seed=*/6);
  EXPECT_NE(merge_error({a, other, c})
                .find((other / "run.json").string() + ": a shard of another batch than " + a.string() + " (seed 6 against 5)"),
            std::string::npos);
  const fs::path other_n = fake_shard("m2_other_n", 2, 3, 8);
  EXPECT_NE(merge_error({a, other_n, c}).find("(trials 8 against 7)"), std::string::npos);
  EXPECT_NE(merge_error({a, b, fs::path(kBatchTiny).parent_path()}).find("run.json: not found"), std::string::npos);

  // A duplicated index: shard 2's second line repeats its first.
  const std::string log2 = read_text_file(b / "trials.jsonl");
  const std::string first_line = log2.substr(0, log2.find('\n') + 1);
  { std::ofstream(b / "trials.jsonl", std::ios::trunc) << first_line << first_line; }
  EXPECT_NE(merge_error({a, b, c}).find((b / "trials.jsonl").string() + ":2: trial 1 appears twice (also line 1)"),
            std::string::npos);
  // A truncated last line (a shard killed mid-write).
  { std::ofstream(b / "trials.jsonl", std::ios::trunc) << log2.substr(0, log2.size() - 5); }
  EXPECT_NE(merge_error({a, b, c}).find((b / "trials.jsonl").string() + ":2: truncated line"), std::string::npos);
  // An incomplete shard (one of its two trials).
  { std::ofstream(b / "trials.jsonl", std::ios::trunc) << first_line; }
  EXPECT_NE(merge_error({a, b, c}).find((b / "trials.jsonl").string() + ": 1 of shard 2/3's 2 trials (incomplete"),
            std::string::npos);
  // A trial that belongs to another shard.
  { std::ofstream(b / "trials.jsonl", std::ios::trunc) << first_line << R"({"trial":5,"seed":5,"status":"error"})" << '\n'; }
  EXPECT_NE(merge_error({a, b, c}).find(":2: trial 5 does not belong here (shard 2/3 line 2 is trial 4)"), std::string::npos);
  // --out must not be a shard's own folder.
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_batch_cli({"merge", a.string(), "--out", a.string()}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--out is one of the shard folders"), std::string::npos);
}

// --resume continues only the batch whose folder it is: the manifest must exist and match.
TEST_F(BatchTest, ResumeRefusesAnotherBatchsFolder) {
  BatchOptions o = options("resume_refusals", 2);
  o.resume = true;
  EXPECT_NE(input_error([&] { (void)run_batch(*context_, o); }).find("run.json: --resume needs the folder of an earlier run"),
            std::string::npos);
  fs::create_directories(o.out_dir);
  { std::ofstream(o.out_dir / "trials.jsonl") << R"({"trial":0})" << '\n'; }
  EXPECT_THROW((void)run_batch(*context_, o), InputError);
  EXPECT_EQ(read_text_file(o.out_dir / "trials.jsonl"), "{\"trial\":0}\n");  // not deleted

  // A folder of 12 trials resumed with --trials 6 (the manifest is written by hand: no trial runs).
  Manifest m;
  m.scene = kBatchTiny;
  m.scene_files = scene_files(*context_);
  m.scene_hash = scene_hash(m.scene_files);
  m.seed = o.seed;
  m.condition = "detected+possible";
  m.trials = 12;
  write_atomically(o.out_dir / "run.json", [&](std::ostream& os) { os << manifest_to_json(m).dump(2) << '\n'; });
  o.trials = 6;
  EXPECT_NE(input_error([&] { (void)run_batch(*context_, o); }).find("--resume of another batch: trials 12 against 6"),
            std::string::npos);
  o.trials = 12;
  // The same batch executed kinematically is another batch.
  o.mode = ExecutionMode::kKinematic;
  EXPECT_NE(
      input_error([&] { (void)run_batch(*context_, o); }).find("--resume of another batch: mode physical against kinematic"),
      std::string::npos);
  o.mode.reset();
  o.shard = Shard{2, 3};
  EXPECT_NE(input_error([&] { (void)run_batch(*context_, o); }).find("shard count 1 against 3"), std::string::npos);
}

// A scene whose files changed between a run and its --resume is another batch: refused, naming
// the changed file (here the model file, a comment added).
TEST_F(BatchTest, ResumeRefusesAnEditedScene) {
  const fs::path src = fresh_dir("edited_src");
  fs::create_directories(src / "model");
  for (const auto& entry : fs::directory_iterator(fs::path(BINPICK_SOURCE_DIR) / "models/casting"))
    fs::copy_file(entry.path(), src / "model" / entry.path().filename());
  std::string scene = read_text_file(kBatchTiny);
  scene.replace(scene.find("../../../models/casting/casting.yaml"), 36, "model/casting.yaml");
  { std::ofstream(src / "scene.yaml") << scene; }

  BatchOptions o = options("edited", 1);
  o.shard = Shard{1, 4};
  const TrialContext before = load_context(load_scene(src / "scene.yaml"));
  const std::string hash_before = scene_hash(scene_files(before));
  (void)run_batch(before, o);
  { std::ofstream(src / "model/casting.yaml", std::ios::app) << "# edited\n"; }
  const TrialContext after = load_context(load_scene(src / "scene.yaml"));
  const std::string hash_after = scene_hash(scene_files(after));
  EXPECT_NE(hash_before, hash_after);
  o.resume = true;
  const std::string err = input_error([&] { (void)run_batch(after, o); });
  EXPECT_NE(err.find("scene hash (objects[0].model " + (src / "model/casting.yaml").string() + " changed)"), std::string::npos)
      << err;
  // The scene file itself: a comment is an edit too; so is a convex part's mesh.
  { std::ofstream(src / "scene.yaml", std::ios::app) << "# edited\n"; }
  const std::string hash_scene_edited = scene_hash(scene_files(load_context(load_scene(src / "scene.yaml"))));
  EXPECT_NE(hash_scene_edited, hash_after);
  { std::ofstream(src / "model/casting_part1.stl", std::ios::app) << " "; }
  EXPECT_NE(scene_hash(scene_files(after)), hash_scene_edited);  // the files are read again
}

// SIGINT/SIGTERM: the trials in progress finish, the summary of the complete ones is written,
// the CLI exits 128 + signal, and --resume completes the log of an uninterrupted run.
TEST_F(BatchTest, SignalStopsAfterCompleteTrialsAndResumes) {
  BatchOptions whole = options("signal_whole", 3);
  (void)run_batch(*context_, whole);
  const std::string log = read_text_file(whole.out_dir / "trials.jsonl");

  const fs::path dir = fresh_dir("signal");
  std::thread sender([&] {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      std::error_code ec;
      if (fs::exists(dir / "trials.jsonl") && fs::file_size(dir / "trials.jsonl", ec) > 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::kill(::getpid(), SIGINT);
  });
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = run_batch_cli({"trials", kBatchTiny, "--trials", "3", "--seed", "11", "--out", dir.string()});
  sender.join();
  (void)testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, 130) << err;
  // The trial in progress when the signal came is finished and kept; the batch stops before the last.
  const std::string partial = read_text_file(dir / "trials.jsonl");
  const std::size_t done = count_lines(partial);
  EXPECT_GE(done, 1u);
  EXPECT_LT(done, 3u);
  EXPECT_EQ(partial, log.substr(0, partial.size()));
  EXPECT_NE(err.find("stopped by SIGINT after " + std::to_string(done) + " complete trials; continue with --resume"),
            std::string::npos)
      << err;
  const Json summary = Json::parse(read_text_file(dir / "summary.json"));
  EXPECT_EQ(summary["trials"].get<std::size_t>(), done);
  EXPECT_TRUE(summary["interrupted"].get<bool>());

  testing::internal::CaptureStdout();
  EXPECT_EQ(run_batch_cli({"trials", kBatchTiny, "--trials", "3", "--seed", "11", "--out", dir.string(), "--resume"}), 0);
  (void)testing::internal::GetCapturedStdout();
  EXPECT_EQ(read_text_file(dir / "trials.jsonl"), log);
  EXPECT_EQ(read_text_file(dir / "summary.json"), read_text_file(whole.out_dir / "summary.json"));
  EXPECT_EQ(std::signal(SIGINT, SIG_DFL), SIG_DFL);  // the batch's handler is gone
}

TEST(LineAppenderTest, WriteErrorNamesTheFile) {
  LineAppender full("/dev/full");
  try {
    full.append("{\"trial\":0}");
    FAIL() << "a write to /dev/full succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/dev/full: write failed (No space left on device)");
  }
  EXPECT_THROW(LineAppender("/nonexistent/folder/trials.jsonl"), InputError);
}

// A full disk (a 256 KiB tmpfs): the batch stops with exit 1 naming the file, the log keeps only
// complete lines, none reported done is missing, and after space is freed --resume completes it.
TEST_F(BatchTest, FullDiskStopsNamingTheFileAndResumes) {
  const fs::path mnt = fs::temp_directory_path() / "binpick_batch_full_disk";
  ::umount2(mnt.c_str(), MNT_DETACH);  // left mounted by an earlier run that died
  fs::remove_all(mnt);
  fs::create_directories(mnt);
  if (::geteuid() != 0 || ::mount("binpick_test", mnt.c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs at " << mnt << " (needs root and CAP_SYS_ADMIN): the full-disk case is untested here";
  struct Unmount {
    fs::path at;
    ~Unmount() { ::umount(at.c_str()); }
  } unmount{mnt};
  // Fill the tmpfs but for a little room: run.json fits, a few trial lines do not. Freed, it holds
  // the whole batch with room to spare (three trials of four castings are ~80 KiB).
  { std::ofstream(mnt / "ballast", std::ios::binary) << std::string(240 * 1024, 'x'); }
  const fs::path dir = mnt / "out";
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = run_batch_cli({"trials", kBatchTiny, "--trials", "3", "--seed", "11", "--out", dir.string()});
  (void)testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, 1) << err;
  // A progress line only for a trial on disk, then the one line naming the file that filled up.
  const std::string log = read_text_file(dir / "trials.jsonl");
  std::size_t progress = 0;
  for (std::size_t p = 0; p < err.size(); p = err.find('\n', p) + 1) progress += err.compare(p, 6, "trial ") == 0;
  EXPECT_LE(progress, count_lines(log)) << err;
  EXPECT_LT(count_lines(log), 3u);
  const std::string tail = err.substr(err.rfind('\n', err.size() - 2) + 1);
  EXPECT_TRUE(
      tail == "binpick: runtime failure: " + (dir / "trials.jsonl").string() + ": write failed (No space left on device)\n" ||
      tail == "binpick: runtime failure: " + (dir / "timings.jsonl").string() + ": write failed (No space left on device)\n")
      << err;
  EXPECT_TRUE(log.empty() || log.back() == '\n');
  for (std::size_t p = 0; p < log.size(); p = log.find('\n', p) + 1)
    EXPECT_TRUE(Json::accept(log.substr(p, log.find('\n', p) - p)));
  EXPECT_FALSE(fs::exists(dir / "summary.json"));

  fs::remove(mnt / "ballast");
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_batch_cli({"trials", kBatchTiny, "--trials", "3", "--seed", "11", "--out", dir.string(), "--resume"}), 0);
  (void)testing::internal::GetCapturedStdout();
  (void)testing::internal::GetCapturedStderr();
  EXPECT_EQ(count_lines(read_text_file(dir / "trials.jsonl")), 3u);
}

TEST(ShardTest, ParseAndAssignment) {
  EXPECT_EQ(parse_shard("3/4"), (Shard{3, 4}));
  for (const char* bad : {"0/4", "5/4", "1/0", "x", "1/", "/4", "+1/4", "1/4x", "-1/4", "1/100001"})
    EXPECT_EQ(input_error([&] { (void)parse_shard(bad); }),
              std::string("--shard: expected K/M with 1 <= K <= M <= 100000, got '") + bad + "'");
  const Shard s{2, 3};
  EXPECT_EQ(s.size(7), 2);  // 1, 4
  EXPECT_EQ(s.trial_at(1), 4);
  EXPECT_EQ((Shard{3, 3}).size(2), 0);  // more shards than trials: an empty shard
  long long total = 0;
  for (int k = 1; k <= 4; ++k) total += Shard{k, 4}.size(10);
  EXPECT_EQ(total, 10);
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
  testing::internal::CaptureStderr();
  EXPECT_EQ(report_failed_trials(s), 1);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "binpick: 1 of 2 trials failed with a runtime error (their records in trials.jsonl say why)\n");
  EXPECT_EQ(report_failed_trials(summarize({records[0]}, {})), 0);
}

TEST(SummaryTest, PhysicalFailureModesAndPileDisturbance) {
  // Five physical picks: 2 successes (one disturbing two parts), slipped, entangled, carried-part
  // collision with the bin.
  const Json record = Json::parse(R"({"trial":0,"status":"ok","attempts":5,"successes":2,"grasp_misses":0,"objects":6,
    "picked":2,"cleared":false,"collisions":{"undetected":0,"possible-only":0,"detected":0,"bin":0},"stop":"attempt-limit",
    "carried_collisions":{"bin":1,"object":0},"picks":[
      {"outcome":"success","disturbed":[3,4],"carried_out":[1]},
      {"outcome":"slipped","slip_phase":"lift","slip_height":0.01,"disturbed":[],"carried_out":[]},
      {"outcome":"entangled","entangled":[5],"disturbed":[5],"carried_out":[2,5]},
      {"outcome":"carried-collision","carried_hit":"bin","disturbed":[],"carried_out":[]},
      {"outcome":"success","disturbed":[],"carried_out":[0]}]})");
  const Json s = summarize({record}, {});
  EXPECT_EQ(s["failure_modes"]["slipped"]["count"].get<int>(), 1);
  EXPECT_NEAR(s["failure_modes"]["slipped"]["rate"].get<double>(), 0.2, 1e-12);
  EXPECT_LT(s["failure_modes"]["slipped"]["low"].get<double>(), 0.2);
  EXPECT_GT(s["failure_modes"]["slipped"]["high"].get<double>(), 0.2);
  EXPECT_EQ(s["failure_modes"]["entangled"]["count"].get<int>(), 1);
  EXPECT_EQ(s["failure_modes"]["carried-collision"]["count"].get<int>(), 1);
  EXPECT_EQ(s["failure_modes"]["collision"]["count"].get<int>(), 0);
  EXPECT_EQ(s["carried_collisions"]["bin"].get<int>(), 1);
  EXPECT_NEAR(s["picks_disturbing_the_pile"]["rate"].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(s["picks_disturbing_the_pile"]["parts_per_pick"].get<double>(), 0.6, 1e-12);
  // What a batch keeps per trial gives the same summary.
  EXPECT_EQ(summarize({summary_record(record)}, {}), s);
  const std::string table = format_summary(s);
  EXPECT_NE(table.find("slipped"), std::string::npos) << table;
  EXPECT_NE(table.find("picks disturbing the pile"), std::string::npos) << table;
}

}  // namespace
}  // namespace binpick::app
