// BOP export: every field's units and conventions against a small scene checked by hand (R
// row-major, t in mm, depth_scale, bounding boxes [x, y, w, h], visib_fract from the label image),
// then the files of `render --bop` and `trials --bop` against binpick's own records: one scene per
// trial, one image per frame, the same bytes for the same seed, write errors named.
#include "binpick/app/bop.hpp"
#include "binpick/app/cli.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/png_io.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace binpick::app {
namespace {

namespace fs = std::filesystem;

const std::string kBopTiny = std::string(BINPICK_TEST_DATA) + "/scenes/tiny.yaml";

fs::path bop_fresh_dir(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("binpick_bop_" + name);
  fs::remove_all(dir);
  return dir;
}

/// What the last run_bop_cli() printed on stderr.
std::string& last_stderr() {
  static std::string text;
  return text;
}

/// Runs the CLI with its output captured.
int run_bop_cli(std::vector<std::string> args) {
  args.insert(args.begin(), "binpick");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = run_cli(static_cast<int>(argv.size()), argv.data());
  (void)testing::internal::GetCapturedStdout();
  last_stderr() = testing::internal::GetCapturedStderr();
  return code;
}

Json read_json(const fs::path& path) { return Json::parse(read_text_file(path)); }

std::vector<std::uint16_t> read_png(const fs::path& path, int& w, int& h) { return read_png_gray16(path, w, h); }

void expect_numbers(const Json& j, const std::vector<double>& want, double tol, const std::string& what) {
  ASSERT_TRUE(j.is_array()) << what;
  ASSERT_EQ(j.size(), want.size()) << what;
  for (std::size_t k = 0; k < want.size(); ++k) EXPECT_NEAR(j[k].get<double>(), want[k], tol) << what << "[" << k << "]";
}

// The hand-checked scene: an 8x6 camera 1 m above the world origin looking down (camera x = world
// x, camera y = world -y, camera z = world -z), one object turned 90° about world x at
// (0.01, 0.02, 0.03) m. Its silhouette covers u 2..5, v 1..3 (12 px), of which u 2..4, v 1..2 is
// visible (6 px); two silhouette pixels have no depth return.
struct HandScene {
  Camera camera;
  DepthImage depth{8, 6};
  bop::GtObject object;
  HandScene() {
    camera.intrinsics = CameraIntrinsics{8, 6, 100.0, 100.0, 3.5, 2.5};
    camera.X_WC = camera_pose_looking_down({0.0, 0.0, 1.0});
    Pose X_WO = Pose::Identity();
    X_WO.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
    X_WO.translation() = Eigen::Vector3d(0.01, 0.02, 0.03);
    object.obj_id = 2;
    object.X_CO = camera.X_WC.inverse() * X_WO;
    object.width = 8;  // the window is the whole image here; the edge cases below use smaller ones
    object.height = 6;
    object.mask.assign(48, 0);
    object.visible.assign(48, 0);
    for (int v = 0; v < 6; ++v)
      for (int u = 0; u < 8; ++u) depth.at(u, v) = 0.97f;
    for (int v = 1; v <= 3; ++v)
      for (int u = 2; u <= 5; ++u) object.mask[v * 8 + u] = 1;
    for (int v = 1; v <= 2; ++v)
      for (int u = 2; u <= 4; ++u) object.visible[v * 8 + u] = 1;
    depth.at(5, 3) = std::numeric_limits<float>::quiet_NaN();
    depth.at(2, 3) = std::numeric_limits<float>::quiet_NaN();
    depth.at(0, 0) = 1.2345f;  // 12345 units of 0.1 mm
  }
};

TEST(BopFields, HandCheckedScene) {
  const HandScene s;
  const fs::path dataset = bop_fresh_dir("hand");
  const fs::path dir = bop::scene_dir(dataset, 7);
  EXPECT_EQ(dir, dataset / "test" / "000007");
  DetectedObject det;
  det.model = 1;
  det.score = 0.75;
  det.X_WO = s.camera.X_WC * s.object.X_CO;
  {
    bop::SceneWriter writer(dir, 7);
    writer.add_image(3, s.camera, s.depth, {s.object}, {det}, Json{{"note", "frame 3"}});
    EXPECT_FALSE(fs::exists(dir)) << "nothing is in place before commit";
    writer.commit(Json{{"trial", 7}});
  }
  ASSERT_TRUE(fs::is_directory(dir));
  for (const auto& e : fs::directory_iterator(dataset / "test")) EXPECT_EQ(e.path(), dir) << "a temporary folder was left";

  // scene_camera.json: K row-major, depth_scale in mm per unit, world-to-camera in mm.
  const Json cam = read_json(dir / "scene_camera.json");
  ASSERT_TRUE(cam.contains("3"));
  expect_numbers(cam["3"]["cam_K"], {100, 0, 3.5, 0, 100, 2.5, 0, 0, 1}, 0, "cam_K");
  EXPECT_EQ(cam["3"]["depth_scale"].get<double>(), 0.1);
  expect_numbers(cam["3"]["cam_R_w2c"], {1, 0, 0, 0, -1, 0, 0, 0, -1}, 1e-12, "cam_R_w2c");
  expect_numbers(cam["3"]["cam_t_w2c"], {0, 0, 1000}, 1e-9, "cam_t_w2c");

  // scene_gt.json: R_CO = diag(1,-1,-1) Rx(90°) = [[1,0,0],[0,0,1],[0,-1,0]] row by row (column-major
  // would read 1 0 0 0 0 -1 0 1 0); t_CO = diag(1,-1,-1) (p_WO - p_WC) = (10, -20, 970) mm.
  const Json gt = read_json(dir / "scene_gt.json");
  ASSERT_EQ(gt["3"].size(), 1u);
  expect_numbers(gt["3"][0]["cam_R_m2c"], {1, 0, 0, 0, 0, 1, 0, -1, 0}, 1e-12, "cam_R_m2c");
  expect_numbers(gt["3"][0]["cam_t_m2c"], {10, -20, 970}, 1e-9, "cam_t_m2c");
  EXPECT_EQ(gt["3"][0]["obj_id"].get<int>(), 2);

  // scene_gt_info.json: boxes [x, y, w, h] with w = x_max - x_min (BOP's calc_2d_bbox).
  const Json info = read_json(dir / "scene_gt_info.json")["3"][0];
  EXPECT_EQ(info["bbox_obj"], Json::array({2, 1, 3, 2}));
  EXPECT_EQ(info["bbox_visib"], Json::array({2, 1, 2, 1}));
  EXPECT_EQ(info["px_count_all"].get<int>(), 12);
  EXPECT_EQ(info["px_count_valid"].get<int>(), 10);
  EXPECT_EQ(info["px_count_visib"].get<int>(), 6);
  EXPECT_DOUBLE_EQ(info["visib_fract"].get<double>(), 0.5);

  // depth/000003.png: value = depth_mm / depth_scale, 0 = no return.
  int w = 0, h = 0;
  const auto depth = read_png(dir / "depth" / "000003.png", w, h);
  ASSERT_EQ(w, 8);
  ASSERT_EQ(h, 6);
  EXPECT_EQ(depth[0], 12345);
  EXPECT_EQ(depth[1], 9700);
  EXPECT_EQ(depth[3 * 8 + 5], 0);
  // mask/ and mask_visib/ IIIIII_GGGGGG.png: 255 = covered.
  const auto mask = read_png(dir / "mask" / "000003_000000.png", w, h);
  const auto visib = read_png(dir / "mask_visib" / "000003_000000.png", w, h);
  for (int p = 0; p < 48; ++p) {
    EXPECT_EQ(mask[p], s.object.mask[p] ? 255 : 0) << p;
    EXPECT_EQ(visib[p], s.object.visible[p] ? 255 : 0) << p;
  }

  // The results CSV: R row-major, t in mm, obj_id = model + 1, time -1 (not measured).
  std::istringstream csv(read_text_file(dir / "scene_binpick_results.csv"));
  std::string header, line;
  std::getline(csv, header);
  std::getline(csv, line);
  EXPECT_EQ(header, "scene_id,im_id,obj_id,score,R,t,time");
  std::vector<std::string> fields;
  for (std::size_t p = 0; p <= line.size();) {
    const std::size_t q = std::min(line.find(',', p), line.size());
    fields.push_back(line.substr(p, q - p));
    p = q + 1;
  }
  ASSERT_EQ(fields.size(), 7u) << line;
  EXPECT_EQ(fields[0], "7");
  EXPECT_EQ(fields[1], "3");
  EXPECT_EQ(fields[2], "2");
  EXPECT_EQ(std::stod(fields[3]), 0.75);
  auto numbers = [](const std::string& text) {
    std::istringstream is(text);
    Json j = Json::array();
    for (double x = 0; is >> x;) j.push_back(x);
    return j;
  };
  expect_numbers(numbers(fields[4]), {1, 0, 0, 0, 0, 1, 0, -1, 0}, 1e-9, "R");
  expect_numbers(numbers(fields[5]), {10, -20, 970}, 1e-6, "t");
  EXPECT_EQ(std::stod(fields[6]), -1.0);

  const Json ext = read_json(dir / "scene_binpick.json");
  EXPECT_EQ(ext["trial"].get<int>(), 7);
  EXPECT_EQ(ext["images"]["3"]["note"], "frame 3");
}

TEST(BopFields, BoxesAndCountsOfEdgeCases) {
  // A 4x3 window at (10, 20) of a 16x24 image.
  bop::GtObject o;
  o.x = 10;
  o.y = 20;
  o.width = 4;
  o.height = 3;
  std::vector<std::uint8_t> one(12, 0);
  one[1 * 4 + 3] = 1;  // a single pixel, image (13, 21): w = h = 0
  EXPECT_EQ(bop::bbox_of(o, one), (std::array<int, 4>{13, 21, 0, 0}));
  EXPECT_EQ(bop::bbox_of(o, std::vector<std::uint8_t>(12, 0)), (std::array<int, 4>{-1, -1, -1, -1}));
  // Hidden entirely: counts kept, both boxes -1 (BOP gives boxes only with a visible pixel).
  o.mask = one;
  o.visible.assign(12, 0);
  DepthImage depth(16, 24);
  const bop::GtInfo i = bop::gt_info(o, depth);
  EXPECT_EQ(i.px_count_all, 1);
  EXPECT_EQ(i.px_count_valid, 0);
  EXPECT_EQ(i.px_count_visib, 0);
  EXPECT_EQ(i.visib_fract, 0.0);
  EXPECT_EQ(i.bbox_obj, (std::array<int, 4>{-1, -1, -1, -1}));
  depth.at(13, 21) = 0.5f;  // the depth image is read at image coordinates, not window ones
  EXPECT_EQ(bop::gt_info(o, depth).px_count_valid, 1);
  o.x = 13;  // a window reaching past the image is an error, not a wrong count
  EXPECT_THROW((void)bop::gt_info(o, depth), InputError);
  o.x = 10;
  LabelImage labels(16, 24);
  labels.label[21 * 16 + 11] = 3;  // inside the window, window pixel (1, 1)
  labels.label[21 * 16 + 12] = 4;
  labels.label[0] = 3;  // outside it
  const auto m = bop::label_mask(labels, 3, o);
  EXPECT_EQ(std::count(m.begin(), m.end(), 1), 1);
  EXPECT_EQ(m[1 * 4 + 1], 1);
}

TEST(BopFields, UncommittedSceneLeavesNothing) {
  const HandScene s;
  const fs::path dataset = bop_fresh_dir("uncommitted");
  {
    bop::SceneWriter writer(bop::scene_dir(dataset, 0), 0);
    writer.add_image(0, s.camera, s.depth, {s.object}, {}, Json::object());
  }
  EXPECT_TRUE(fs::is_empty(dataset / "test"));
}

TEST(BopFields, ModelsInMillimetresWithSymmetries) {
  ObjectModel m;
  m.name = "box";
  m.mesh = make_box_mesh({0.01, 0.02, 0.03});
  m.diameter = 2 * std::sqrt(0.01 * 0.01 + 0.02 * 0.02 + 0.03 * 0.03);
  m.symmetry_center_O = {0.001, 0.0, 0.0};
  m.symmetries = {Eigen::Matrix3d::Identity(), Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix()};
  const Json info = bop::model_info_json(m);
  EXPECT_NEAR(info["diameter"].get<double>(), 1000 * m.diameter, 1e-9);
  EXPECT_NEAR(info["min_x"].get<double>(), -10, 1e-9);
  EXPECT_NEAR(info["min_z"].get<double>(), -30, 1e-9);
  EXPECT_NEAR(info["size_y"].get<double>(), 40, 1e-9);
  // The turn about z through (1, 0, 0) mm: x -> R (x - c) + c, t = c - R c = (2, 0, 0) mm; the
  // identity is left out.
  ASSERT_EQ(info["symmetries_discrete"].size(), 1u);
  expect_numbers(info["symmetries_discrete"][0], {-1, 0, 0, 2, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, 1e-12, "sym");
  EXPECT_FALSE(info.contains("symmetries_continuous"));
  m.continuous_symmetry_axis_O = {0, 0, 2};
  const Json rev = bop::model_info_json(m);
  expect_numbers(rev["symmetries_continuous"][0]["axis"], {0, 0, 1}, 1e-12, "axis");
  expect_numbers(rev["symmetries_continuous"][0]["offset"], {1, 0, 0}, 1e-12, "offset");

  const fs::path dataset = bop_fresh_dir("models");
  bop::write_dataset_files(dataset, CameraIntrinsics{}, {m});
  const Json cam = read_json(dataset / "camera.json");
  EXPECT_EQ(cam["width"].get<int>(), 640);
  EXPECT_EQ(cam["depth_scale"].get<double>(), 0.1);
  EXPECT_TRUE(read_json(dataset / "models" / "models_info.json").contains("1"));
  std::istringstream ply(read_text_file(dataset / "models" / "obj_000001.ply"));
  std::string line;
  std::size_t vertices = 0, faces = 0;
  while (std::getline(ply, line) && line != "end_header") {
    if (line.rfind("element vertex ", 0) == 0) vertices = std::stoul(line.substr(15));
    if (line.rfind("element face ", 0) == 0) faces = std::stoul(line.substr(13));
  }
  EXPECT_EQ(vertices, m.mesh.vertices.size());
  EXPECT_EQ(faces, m.mesh.triangles.size());
  double x = 0, y = 0, z = 0;
  ply >> x >> y >> z;
  EXPECT_NEAR(x, 1000 * m.mesh.vertices[0].x(), 1e-6);
  EXPECT_NEAR(y, 1000 * m.mesh.vertices[0].y(), 1e-6);
  EXPECT_NEAR(z, 1000 * m.mesh.vertices[0].z(), 1e-6);
}

/// Every file under `dir` by relative path, with its bytes.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_text_file(e.path());
  return files;
}

// `render --bop`: the frame against what `render --out` writes of the same drop — the same depth
// PNG bytes, visib_fract = binpick's visible_fraction, and counts that match the mask files.
TEST(BopExport, RenderMatchesItsOwnFiles) {
  const fs::path out = bop_fresh_dir("render_out"), dataset = bop_fresh_dir("render_bop");
  ASSERT_EQ(run_bop_cli({"render", kBopTiny, "--out", out.string(), "--bop", dataset.string()}), 0) << last_stderr();
  const fs::path scene = bop::scene_dir(dataset, 0);
  EXPECT_EQ(read_text_file(scene / "depth" / "000000.png"), read_text_file(out / "depth.png"));
  const Json ours = read_json(out / "scene_gt.json")["objects"];
  const Json gt = read_json(scene / "scene_gt.json")["0"];
  const Json info = read_json(scene / "scene_gt_info.json")["0"];
  const Json ids = read_json(scene / "scene_binpick.json")["images"]["0"]["objects"];
  ASSERT_EQ(gt.size(), ours.size());
  ASSERT_EQ(info.size(), ours.size());
  const Json cam = read_json(scene / "scene_camera.json")["0"];
  Eigen::Matrix3d R_CW;
  for (int k = 0; k < 9; ++k) R_CW(k / 3, k % 3) = cam["cam_R_w2c"][k].get<double>();
  const Eigen::Vector3d t_CW(cam["cam_t_w2c"][0].get<double>(), cam["cam_t_w2c"][1].get<double>(), cam["cam_t_w2c"][2].get<double>());
  int w = 0, h = 0;
  for (std::size_t g = 0; g < gt.size(); ++g) {
    EXPECT_EQ(ids[g].get<int>(), ours[g]["id"].get<int>());
    EXPECT_EQ(gt[g]["obj_id"].get<int>(), 1);
    EXPECT_NEAR(info[g]["visib_fract"].get<double>(), ours[g]["visible_fraction"].get<double>(), 1e-12);
    // The object's world position, back from the camera-frame pose in mm.
    const Eigen::Vector3d t_CO(gt[g]["cam_t_m2c"][0].get<double>(), gt[g]["cam_t_m2c"][1].get<double>(),
                               gt[g]["cam_t_m2c"][2].get<double>());
    const Eigen::Vector3d p_WO = R_CW.transpose() * (t_CO - t_CW) / 1000.0;
    const Json& pos = ours[g]["position"];
    EXPECT_NEAR(p_WO.x(), pos[0].get<double>(), 1e-6);
    EXPECT_NEAR(p_WO.y(), pos[1].get<double>(), 1e-6);
    EXPECT_NEAR(p_WO.z(), pos[2].get<double>(), 1e-6);
    char name[32];
    std::snprintf(name, sizeof name, "000000_%06zu.png", g);
    const auto mask = read_png(scene / "mask" / name, w, h);
    const auto visib = read_png(scene / "mask_visib" / name, w, h);
    long long all = 0, vis = 0, outside = 0;
    for (std::size_t p = 0; p < mask.size(); ++p) {
      all += mask[p] == 255;
      vis += visib[p] == 255;
      outside += visib[p] == 255 && mask[p] != 255;
    }
    EXPECT_EQ(all, info[g]["px_count_all"].get<long long>());
    EXPECT_EQ(vis, info[g]["px_count_visib"].get<long long>());
    EXPECT_GT(all, 0);
    EXPECT_EQ(outside, 0) << "a visible pixel outside the silhouette";
    EXPECT_LE(info[g]["px_count_valid"].get<long long>(), all);
  }
  const Json models = read_json(dataset / "models" / "models_info.json");
  ASSERT_EQ(models.size(), 1u);
  EXPECT_GT(models["1"]["diameter"].get<double>(), 10.0) << "the casting's diameter in mm";
}

// `trials --bop`: scene i = trial i, image k = frame k of its loop, the extension's picks the
// trial's own; the same bytes for any number of jobs; a used folder is refused.
TEST(BopExport, TrialsBatchIsOneSceneAFrameAnImage) {
  const fs::path out1 = bop_fresh_dir("trials1"), bop1 = bop_fresh_dir("trials1_bop");
  const fs::path out2 = bop_fresh_dir("trials2"), bop2 = bop_fresh_dir("trials2_bop");
  ASSERT_EQ(run_bop_cli({"trials", kBopTiny, "--trials", "2", "--seed", "11", "--jobs", "2", "--out", out1.string(), "--bop", bop1.string()}),
            0)
      << last_stderr();
  ASSERT_EQ(run_bop_cli({"trials", kBopTiny, "--trials", "2", "--seed", "11", "--jobs", "1", "--out", out2.string(), "--bop", bop2.string()}),
            0)
      << last_stderr();
  const auto files = tree(bop1);
  EXPECT_EQ(files, tree(bop2)) << "export bytes depend on the seed only";

  std::istringstream log(read_text_file(out1 / "trials.jsonl"));
  std::string line;
  int trial = 0;
  while (std::getline(log, line)) {
    const Json record = Json::parse(line);
    const fs::path scene = bop::scene_dir(bop1, record["trial"].get<long long>());
    const Json ext = read_json(scene / "scene_binpick.json");
    const Json gt = read_json(scene / "scene_gt.json");
    const Json& picks = record["picks"];
    ASSERT_EQ(ext["images"].size(), picks.size());
    ASSERT_EQ(gt.size(), picks.size());
    EXPECT_EQ(ext["stop"], record["stop"]);
    std::size_t detections = 0;
    for (std::size_t k = 0; k < picks.size(); ++k) {
      const std::string im = std::to_string(k);
      EXPECT_EQ(ext["images"][im]["pick"], picks[k]);
      EXPECT_EQ(gt[im].size(), picks[k]["in_bin"].get<std::size_t>()) << "one ground truth per object in the bin";
      char name[32];
      std::snprintf(name, sizeof name, "depth/%06zu.png", k);
      EXPECT_TRUE(fs::exists(scene / name));
      detections += picks[k]["recognition"]["detected"].get<std::size_t>();
    }
    const std::string csv = read_text_file(scene / "scene_binpick_results.csv");
    EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), detections + 1);
    ++trial;
  }
  EXPECT_EQ(trial, 2);

  const fs::path again = bop_fresh_dir("trials3");
  EXPECT_EQ(run_bop_cli({"trials", kBopTiny, "--trials", "1", "--seed", "11", "--out", again.string(), "--bop", bop1.string()}), 2);
  EXPECT_EQ(last_stderr(), "binpick: error: --bop " + bop1.string() +
                               ": expected a new or empty folder (a batch does not mix with other scenes)\n");
  EXPECT_EQ(tree(bop1), files) << "a refused batch changes nothing";
}

/// The rows of a BOP results CSV after the header, each split into its 7 fields.
std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream is(text);
  std::string line;
  std::getline(is, line);
  EXPECT_EQ(line, "scene_id,im_id,obj_id,score,R,t,time");
  while (std::getline(is, line)) {
    std::vector<std::string> f;
    for (std::size_t p = 0; p <= line.size();) {
      const std::size_t q = std::min(line.find(',', p), line.size());
      f.push_back(line.substr(p, q - p));
      p = q + 1;
    }
    EXPECT_EQ(f.size(), 7u) << line;
    rows.push_back(f);
  }
  return rows;
}

std::vector<double> numbers_of(const std::string& text) {
  std::istringstream is(text);
  std::vector<double> v;
  for (double x = 0; is >> x;) v.push_back(x);
  return v;
}

// Export, then `recognize --bop` on the export: the same detections, in the same order, as the
// closed loop found in process. The sensor quantizes at the depth PNG's 0.1 mm step, so the
// images read back are the images recognized (up to float rounding).
TEST(BopExport, RoundTripGivesTheInProcessDetections) {
  const fs::path dir = bop_fresh_dir("roundtrip");
  fs::create_directories(dir);
  const fs::path scene = dir / "tiny-quantized.yaml";
  std::ofstream(scene) << "name: tiny-quantized\nseed: 3\nobjects:\n  - model: " << BINPICK_SOURCE_DIR
                       << "/models/casting/casting.yaml\n    count: 4\nsensor:\n  preset: ideal\n  quantization: true\n"
                          "drop:\n  layout: heap\n  max_time: 3.0\nplanning:\n  arm: false\nloop:\n  max_attempts: 8\n";
  const fs::path dataset = dir / "bop", out = dir / "out", rec = dir / "rec";
  ASSERT_EQ(run_bop_cli({"trials", scene.string(), "--trials", "2", "--seed", "11", "--out", out.string(), "--bop", dataset.string()}), 0)
      << last_stderr();
  ASSERT_EQ(run_bop_cli({"recognize", "--bop", dataset.string(), "--model", std::string(BINPICK_SOURCE_DIR) + "/models/casting/casting.yaml",
                 "--scene", scene.string(), "--out", rec.string()}),
            0)
      << last_stderr();
  std::string exported = std::string(bop::kResultsHeader) + "\n";
  for (long long i = 0; i < 2; ++i) {
    const std::string part = read_text_file(bop::scene_dir(dataset, i) / "scene_binpick_results.csv");
    exported += part.substr(part.find('\n') + 1);
  }
  const auto a = csv_rows(exported), b = csv_rows(read_text_file(rec / "binpick_results.csv"));
  ASSERT_GT(a.size(), 4u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t r = 0; r < a.size(); ++r) {
    EXPECT_EQ(a[r][0], b[r][0]) << "row " << r;  // scene, image, object
    EXPECT_EQ(a[r][1], b[r][1]) << "row " << r;
    EXPECT_EQ(a[r][2], b[r][2]) << "row " << r;
    EXPECT_NEAR(std::stod(a[r][3]), std::stod(b[r][3]), 1e-6) << "row " << r;
    const auto Ra = numbers_of(a[r][4]), Rb = numbers_of(b[r][4]), ta = numbers_of(a[r][5]), tb = numbers_of(b[r][5]);
    ASSERT_EQ(Ra.size(), 9u);
    ASSERT_EQ(Rb.size(), 9u);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(Ra[k], Rb[k], 1e-5) << "row " << r;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ta[k], tb[k], 0.01) << "row " << r << " (mm)";
    EXPECT_EQ(a[r][6], "-1.000000");  // in process: not timed, so the export's bytes depend on the seed only
    EXPECT_GT(std::stod(b[r][6]), 0.0);
  }
}

TEST(BopImport, BadDatasetIsNamed) {
  const fs::path dataset = bop_fresh_dir("import_bad");
  const std::string model = std::string(BINPICK_SOURCE_DIR) + "/models/casting/casting.yaml";
  EXPECT_EQ(run_bop_cli({"recognize", "--bop", dataset.string(), "--model", model}), 2);
  EXPECT_EQ(last_stderr(), "binpick: error: " + (dataset / "test").string() + ": no such BOP split folder\n");
  fs::create_directories(dataset / "test" / "000003");
  std::ofstream(dataset / "test" / "000003" / "scene_camera.json") << R"({"0": {"cam_K": [1, 0, 0], "depth_scale": 0.1}})";
  EXPECT_EQ(run_bop_cli({"recognize", "--bop", dataset.string(), "--model", model}), 2);
  EXPECT_EQ(last_stderr(), "binpick: error: " + (dataset / "test" / "000003" / "scene_camera.json").string() +
                               ": image 0: expected cam_K with 9 numbers\n");
  EXPECT_EQ(run_bop_cli({"recognize", "--bop", dataset.string(), "--bop-scene", "4", "--model", model}), 2);
  EXPECT_EQ(last_stderr(), "binpick: error: " + (dataset / "test").string() + ": no scene folder 4\n");
  EXPECT_EQ(run_bop_cli({"recognize", "--model", model}), 2);
  EXPECT_EQ(last_stderr(), "binpick: error: recognize: expected --depth and --camera, or --bop\n");
}

// A write that fails: exit 1 naming the file, no half scene in place.
TEST(BopExport, WriteErrorNamesTheFile) {
  const fs::path dataset = bop_fresh_dir("blocked");
  fs::create_directories(dataset);
  std::ofstream(dataset / "test") << "a file where the scenes go";
  EXPECT_EQ(run_bop_cli({"render", kBopTiny, "--bop", dataset.string()}), 1);
  EXPECT_EQ(last_stderr().rfind("binpick: runtime failure: " + (dataset / "test").string(), 0), 0u) << last_stderr();
}

// A full disk under the export (a small tmpfs): the batch stops with exit 1 naming the file, every
// trial in the log has its whole scene on disk and no other scene or temporary folder is there;
// with room again, --resume completes the batch and its export.
TEST(BopExport, FullDiskStopsAndResumes) {
  const fs::path mnt = fs::temp_directory_path() / "binpick_bop_full_disk";
  ::umount2(mnt.c_str(), MNT_DETACH);  // left mounted by an earlier run that died
  fs::remove_all(mnt);
  fs::create_directories(mnt);
  if (::geteuid() != 0 || ::mount("binpick_test", mnt.c_str(), "tmpfs", 0, "size=320k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs at " << mnt << " (needs root and CAP_SYS_ADMIN): the full-disk case is untested here";
  struct Unmount {
    fs::path at;
    ~Unmount() { ::umount(at.c_str()); }
  } unmount{mnt};
  const fs::path out = bop_fresh_dir("full_disk_out"), dataset = mnt / "bop";
  // A tiny trial's scene is ~250 kB: the first fits, the third does not.
  const std::vector<std::string> args = {"trials", kBopTiny, "--trials", "3", "--seed", "11", "--out", out.string(), "--bop",
                                         dataset.string()};
  ASSERT_EQ(run_bop_cli(args), 1) << last_stderr();
  const std::string err = last_stderr();
  const std::string tail = err.substr(err.rfind('\n', err.size() - 2) + 1);
  EXPECT_EQ(tail.rfind("binpick: runtime failure: " + dataset.string() + "/", 0), 0u) << err;
  EXPECT_TRUE(tail.find(": write failed (") != std::string::npos || tail.find(": cannot write (") != std::string::npos ||
              tail.find(": cannot create folder (") != std::string::npos)
      << err;
  std::set<std::string> logged;
  std::istringstream log(read_text_file(out / "trials.jsonl"));
  for (std::string line; std::getline(log, line);) {
    const Json record = Json::parse(line);
    const fs::path scene = bop::scene_dir(dataset, record["trial"].get<long long>());
    logged.insert(scene.filename().string());
    EXPECT_EQ(read_json(scene / "scene_gt.json").size(), record["picks"].size()) << scene;
  }
  EXPECT_LT(logged.size(), 3u);
  std::set<std::string> on_disk;
  for (const auto& e : fs::directory_iterator(dataset / "test")) on_disk.insert(e.path().filename().string());
  EXPECT_EQ(on_disk, logged) << "a scene on disk that the log does not have, or a temporary folder left";

  ASSERT_EQ(::mount("binpick_test", mnt.c_str(), "tmpfs", MS_REMOUNT, "size=4m"), 0);
  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  ASSERT_EQ(run_bop_cli(resume), 0) << last_stderr();
  for (long long i = 0; i < 3; ++i) EXPECT_TRUE(fs::exists(bop::scene_dir(dataset, i) / "scene_gt_info.json")) << i;
}

}  // namespace
}  // namespace binpick::app
