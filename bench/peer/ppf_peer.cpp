// A peer for recognition: OpenCV's surface_matching PPF detector (Drost et al. 2010) + its ICP, run on
// the scenes `binpick render` wrote, scored with binpick's own evaluate() (MSSD <= 0.1·diameter).
//
// Usage: binpick_ppf_peer --model M.yaml --out results.json DIR [DIR ...]
//   each DIR holds depth.png, camera.json, scene_gt.json (from `binpick render`).
// The model is trained once; per scene the timed part is cloud + normals, match, ICP, top-N.
// Settings and why: see docs/PERFORMANCE.md ("Peer settings") and the constants below.
#include "binpick/core/depth_image.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/rng.hpp"
#include "binpick/core/timing.hpp"
#include "binpick/recognition/evaluate.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/surface_matching.hpp>
#include <opencv2/surface_matching/ppf_helpers.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using binpick::InputError;
using binpick::ms_since;
using binpick::require_input;
using Clock = binpick::SteadyClock;
using Json = nlohmann::json;

// ---- peer settings (all relative values are fractions of the model diameter) ----
// Model sampled on the mesh at ~1 point per mm² (at least 20000 points) before OpenCV's own
// quantization at kSamplingStep·diameter; dense enough that every quantization cell is filled.
constexpr double kModelPointsPerM2 = 1.0e6;
constexpr int kModelMinPoints = 20000;
// Defaults; --sampling, --scene-voxel and --ref-step override them (documented in PERFORMANCE.md).
double kSamplingStep = 0.05;            // relativeSamplingStep: 4 mm (block), 6 mm (casting); Drost's 0.05
double kDistanceStep = 0.05;            // relativeDistanceStep: PPF distance bin = sampling step
constexpr int kNumAngles = 30;          // 12° bins for the normal angles and alpha (Drost's 30)
double kSceneVoxel = 0.05;              // scene voxel, × diameter: the model's step (OpenCV's match pairs
                                        // every reference point with every scene point: keep it coarse)
double kSceneKeypointStep = 1.0 / 5.0;  // every 5th sampled scene point is a reference point
// Cluster poses closer than 0.1·diameter and 2 angle bins (24°): the same tolerance as the metric.
// OpenCV's defaults are sampling_step_relative as an absolute distance and 360/angle_step "degrees"
// converted to radians (~30 rad), i.e. everything in one cluster.
constexpr double kClusterPosition = 0.1;
constexpr double kClusterRotationRad = 2.0 * 2.0 * M_PI / kNumAngles;
constexpr int kCandidatesPerObject = 3;  // candidates (by votes) refined by ICP per expected object
constexpr double kFloorCrop = 0.003;     // m above the bin floor (world z = 0) kept: the bin is known
constexpr int kNormalStepPx = 2;         // central differences over ±2 px on the organized image
constexpr double kMaxJumpRel = 0.02;     // relative depth jump that breaks a normal estimate

struct Args {
  std::string model;
  std::string out;
  std::vector<std::string> dirs;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    if ((s == "--model" || s == "--out") && i + 1 < argc) {
      (s == "--model" ? a.model : a.out) = argv[++i];
    } else if ((s == "--sampling" || s == "--scene-voxel" || s == "--ref-step") && i + 1 < argc) {
      const double v = std::atof(argv[++i]);
      require_input(v > 0.0 && v <= 1000.0, "binpick_ppf_peer: " + s + " " + argv[i] + ": expected a positive number");
      if (s == "--sampling")
        kSamplingStep = kDistanceStep = v;
      else if (s == "--scene-voxel")
        kSceneVoxel = v;
      else
        kSceneKeypointStep = 1.0 / std::max(1.0, v);
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("binpick_ppf_peer: unknown option " + s + " (expected --model M.yaml --out F.json DIR...)");
    } else {
      a.dirs.push_back(s);
    }
  }
  require_input(!a.model.empty() && !a.out.empty() && !a.dirs.empty(),
                "binpick_ppf_peer: expected --model M.yaml --out F.json DIR [DIR...]");
  return a;
}

// Area-weighted uniform points on the mesh with face normals (object frame, metres), Nx6 CV_32F.
cv::Mat sample_mesh(const binpick::TriangleMesh& mesh, binpick::Rng& rng) {
  const double area = mesh.area();
  const int n = std::max(kModelMinPoints, static_cast<int>(area * kModelPointsPerM2));
  std::vector<double> cdf;
  cdf.reserve(mesh.triangles.size());
  double acc = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) cdf.push_back(acc += mesh.face_area(t));
  cv::Mat pc(n, 6, CV_32F);
  for (int i = 0; i < n; ++i) {
    const double r = binpick::uniform01(rng) * acc;
    const std::size_t t = std::min<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin(), cdf.size() - 1);
    const Eigen::Vector3i& f = mesh.triangles[t];
    double a = binpick::uniform01(rng), b = binpick::uniform01(rng);
    if (a + b > 1.0) a = 1.0 - a, b = 1.0 - b;
    const Eigen::Vector3d p =
        mesh.vertices[f[0]] + a * (mesh.vertices[f[1]] - mesh.vertices[f[0]]) + b * (mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    const Eigen::Vector3d nn = mesh.face_normal(t);
    float* row = pc.ptr<float>(i);
    for (int k = 0; k < 3; ++k) row[k] = static_cast<float>(p[k]), row[3 + k] = static_cast<float>(nn[k]);
  }
  return pc;
}

// Averages an Nx6 cloud (points + unit normals) on an isotropic voxel grid of `voxel` m. OpenCV's
// own quantization divides each bounding-box axis into the same number of cells, which for a flat
// part makes the cells ~1 mm thick and the training quadratic in thousands of points.
cv::Mat voxel_average(const cv::Mat& pc, double voxel) {
  std::unordered_map<long long, int> index;
  std::vector<Eigen::Matrix<double, 7, 1>> acc;  // point sum, normal sum, count
  for (int i = 0; i < pc.rows; ++i) {
    const float* r = pc.ptr<float>(i);
    long long key = 0;
    for (int k = 0; k < 3; ++k) key = (key << 21) | (static_cast<long long>(std::floor(r[k] / voxel)) + (1 << 20));
    auto [it, fresh] = index.try_emplace(key, static_cast<int>(acc.size()));
    if (fresh) acc.emplace_back(Eigen::Matrix<double, 7, 1>::Zero());
    for (int k = 0; k < 6; ++k) acc[it->second][k] += r[k];
    acc[it->second][6] += 1.0;
  }
  cv::Mat out(static_cast<int>(acc.size()), 6, CV_32F);
  int row = 0;
  for (const auto& a : acc) {
    const Eigen::Vector3d n = a.segment<3>(3);
    if (n.norm() < 1e-9) continue;  // opposite normals cancelled (a thin edge): no usable normal
    float* r = out.ptr<float>(row++);
    for (int k = 0; k < 3; ++k) r[k] = static_cast<float>(a[k] / a[6]), r[3 + k] = static_cast<float>(n.normalized()[k]);
  }
  return out.rowRange(0, row).clone();
}

// Camera-frame points with normals from the organized depth image, floor cropped, then averaged on
// a voxel grid of `voxel` m so the scene has the model's sampling density.
cv::Mat scene_cloud(const binpick::DepthImage& depth, const binpick::Camera& camera, double voxel) {
  const auto& K = camera.intrinsics;
  const int w = depth.width, h = depth.height, s = kNormalStepPx;
  auto point = [&](int u, int v) { return K.back_project(u, v, depth.at(u, v)); };
  struct Acc {
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
    int count = 0;
  };
  std::unordered_map<long long, Acc> grid;
  std::vector<long long> order;
  const Eigen::Isometry3d& X_WC = camera.X_WC;
  for (int v = s; v < h - s; ++v)
    for (int u = s; u < w - s; ++u) {
      if (!depth.valid(u, v) || !depth.valid(u - s, v) || !depth.valid(u + s, v) || !depth.valid(u, v - s) ||
          !depth.valid(u, v + s))
        continue;
      const double z = depth.at(u, v);
      const double jump = kMaxJumpRel * z;
      if (std::abs(depth.at(u - s, v) - z) > jump || std::abs(depth.at(u + s, v) - z) > jump ||
          std::abs(depth.at(u, v - s) - z) > jump || std::abs(depth.at(u, v + s) - z) > jump)
        continue;
      const Eigen::Vector3d p = point(u, v);
      if ((X_WC * p).z() < kFloorCrop) continue;
      Eigen::Vector3d n = (point(u + s, v) - point(u - s, v)).cross(point(u, v + s) - point(u, v - s));
      if (n.norm() < 1e-12) continue;
      n.normalize();
      if (n.dot(p) > 0.0) n = -n;  // towards the camera
      const long long ix = static_cast<long long>(std::floor(p.x() / voxel)) + (1 << 20);
      const long long iy = static_cast<long long>(std::floor(p.y() / voxel)) + (1 << 20);
      const long long iz = static_cast<long long>(std::floor(p.z() / voxel)) + (1 << 20);
      const long long key = (ix << 42) | (iy << 21) | iz;
      Acc& a = grid[key];
      if (a.count == 0) order.push_back(key);
      a.p += p, a.n += n, ++a.count;
    }
  cv::Mat pc(static_cast<int>(order.size()), 6, CV_32F);
  int row = 0;
  for (const long long key : order) {
    const Acc& a = grid[key];
    const Eigen::Vector3d p = a.p / a.count;
    Eigen::Vector3d n = a.n;
    if (n.norm() < 1e-9) continue;
    n.normalize();
    float* r = pc.ptr<float>(row++);
    for (int k = 0; k < 3; ++k) r[k] = static_cast<float>(p[k]), r[3 + k] = static_cast<float>(n[k]);
  }
  return pc.rowRange(0, row).clone();
}

std::vector<binpick::recognition::GroundTruthObject> read_gt(const std::filesystem::path& file) {
  const std::string name = file.string();
  Json j;
  try {
    j = Json::parse(binpick::read_text_file(file));
  } catch (const Json::parse_error& e) {
    throw InputError(name + ": invalid JSON (byte " + std::to_string(e.byte) + ")");
  }
  require_input(j.is_object() && j.contains("objects") && j["objects"].is_array(), name + ": expected {\"objects\": [...]}");
  std::vector<binpick::recognition::GroundTruthObject> gt;
  for (const auto& o : j["objects"]) {
    binpick::recognition::GroundTruthObject g;
    g.id = o.value("id", static_cast<int>(gt.size()));
    g.model = o.value("model", 0);
    require_input(g.model == 0, name + ": object " + std::to_string(g.id) + ": model " + std::to_string(g.model) +
                                    " but the peer is given one model (expected 0)");
    require_input(o.contains("X") && o["X"].is_array() && o["X"].size() == 16,
                  name + ": object " + std::to_string(g.id) + ": expected \"X\" as 16 numbers (4x4 row-major)");
    Eigen::Matrix4d M;
    for (int k = 0; k < 16; ++k) M(k / 4, k % 4) = o["X"][k].get<double>();
    g.X_WO.matrix() = M;
    g.visible_fraction = o.value("visible_fraction", 1.0);
    gt.push_back(g);
  }
  return gt;
}

binpick::Pose to_pose(const cv::Matx44d& m) {
  binpick::Pose X = binpick::Pose::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) X.matrix()(r, c) = m(r, c);
  // Re-orthonormalize: ICP's incremental updates leave float-level drift.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(X.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  X.linear() = svd.matrixU() * svd.matrixV().transpose();
  return X;
}

int run(const Args& args) {
  spdlog::info("peer: loading {}", args.model);
  const binpick::ObjectModel model = binpick::load_model(args.model);
  const std::vector<binpick::ObjectModel> models{model};
  const double d = model.diameter;
  require_input(d > 0.0 && !model.mesh.empty(), args.model + ": model has no mesh or zero diameter");
  binpick::Rng rng = binpick::make_rng(7, 0, "ppf-peer-model");

  const auto t_train = Clock::now();
  const cv::Mat model_dense = sample_mesh(model.mesh, rng);
  const cv::Mat model_pc = voxel_average(model_dense, kSamplingStep * d);
  cv::ppf_match_3d::PPF3DDetector detector(kSamplingStep, kDistanceStep, kNumAngles);
  detector.trainModel(model_pc);
  detector.setSearchParams(kClusterPosition * d, kClusterRotationRad, false);
  const double train_ms = ms_since(t_train);
  // ICP registers a model cloud at twice the training density.
  const cv::Mat model_icp = voxel_average(model_dense, kSamplingStep * d / 2);
  spdlog::info("peer: trained on {} points ({} mesh samples) in {:.0f} ms (ICP model {} points)", model_pc.rows, model_dense.rows,
               train_ms, model_icp.rows);

  Json out{{"model", args.model},
           {"train_ms", train_ms},
           {"model_points", model_pc.rows},
           {"mesh_samples", model_dense.rows},
           {"settings",
            {{"relativeSamplingStep", kSamplingStep},
             {"relativeDistanceStep", kDistanceStep},
             {"numAngles", kNumAngles},
             {"relativeSceneSampleStep", kSceneKeypointStep},
             {"scene_voxel_m", kSceneVoxel * d},
             {"cluster_position_m", kClusterPosition * d},
             {"cluster_rotation_rad", kClusterRotationRad},
             {"candidates_per_object", kCandidatesPerObject},
             {"floor_crop_m", kFloorCrop}}},
           {"scenes", Json::array()}};

  for (const std::string& dir_s : args.dirs) {
    const std::filesystem::path dir = dir_s;
    const binpick::CameraFile cam = binpick::read_camera_json(dir / "camera.json");
    const binpick::DepthImage depth = binpick::read_depth_with_camera(dir / "depth.png", cam);
    const auto gt = read_gt(dir / "scene_gt.json");
    // N = the number of objects in the scene: the peer is told how many poses to keep (ours is not).
    const int n_keep = static_cast<int>(gt.size());

    const auto t0 = Clock::now();
    const cv::Mat scene = scene_cloud(depth, cam.camera, kSceneVoxel * d);
    const double cloud_ms = ms_since(t0);
    std::vector<cv::ppf_match_3d::Pose3DPtr> poses;
    const auto t1 = Clock::now();
    // The scene is already on the model's grid; a fine quantization here (1/100 of the bounding
    // box) keeps OpenCV's own resampling from merging it further.
    if (scene.rows > 0) detector.match(scene, poses, kSceneKeypointStep, 0.01);
    const double match_ms = ms_since(t1);
    // Top N by votes, dropping a candidate whose centre is within 0.1·diameter of a kept one (the same
    // object found twice).
    const auto select = [&](const std::vector<cv::ppf_match_3d::Pose3DPtr>& poses) {
      binpick::recognition::RecognitionResult result;
      const double max_votes = poses.empty() ? 1.0 : std::max<double>(1.0, poses.front()->numVotes);
      for (const auto& p : poses) {
        if (static_cast<int>(result.detected.size()) >= n_keep) break;
        const binpick::Pose X_WO = cam.camera.X_WC * to_pose(p->pose);
        bool dup = false;
        for (const auto& k : result.detected)
          dup = dup || (k.X_WO.translation() - X_WO.translation()).norm() < kClusterPosition * d;
        if (dup) continue;
        binpick::DetectedObject det;
        det.model = 0;
        det.X_WO = X_WO;
        det.peak_votes = static_cast<int>(p->numVotes);
        det.support = static_cast<int>(p->numVotes);
        det.score = p->numVotes / max_votes;
        result.detected.push_back(det);
      }
      return result;
    };
    const auto t2 = Clock::now();
    std::stable_sort(poses.begin(), poses.end(), [](const auto& a, const auto& b) { return a->numVotes > b->numVotes; });
    if (static_cast<int>(poses.size()) > kCandidatesPerObject * n_keep) poses.resize(kCandidatesPerObject * n_keep);
    std::vector<cv::ppf_match_3d::Pose3DPtr> before_icp;
    for (const auto& p : poses) before_icp.push_back(p->clone());
    // ICP per candidate against the scene cropped to a ball of one diameter around it: against the
    // whole bin OpenCV's ICP pulls the model onto neighbours and walls (recall 0.4 -> 0 on block seed 1).
    const cv::ppf_match_3d::ICP icp(100, 0.005f, 2.5f, 4);
    for (auto& p : poses) {
      const cv::Vec3d c(p->pose(0, 3), p->pose(1, 3), p->pose(2, 3));
      std::vector<int> rows;
      for (int i = 0; i < scene.rows; ++i) {
        const float* r = scene.ptr<float>(i);
        const double dx = r[0] - c[0], dy = r[1] - c[1], dz = r[2] - c[2];
        if (dx * dx + dy * dy + dz * dz < d * d) rows.push_back(i);
      }
      if (rows.size() < 10) continue;
      cv::Mat crop(static_cast<int>(rows.size()), 6, CV_32F);
      for (std::size_t k = 0; k < rows.size(); ++k) scene.row(rows[k]).copyTo(crop.row(static_cast<int>(k)));
      double residual = 0.0;
      cv::Matx44d delta = cv::Matx44d::eye();
      // Only the model points facing the camera: back faces would be pulled onto the seen surface.
      const cv::Mat all = cv::ppf_match_3d::transformPCPose(model_icp, p->pose);
      cv::Mat src(0, 6, CV_32F);
      for (int i = 0; i < all.rows; ++i) {
        const float* r = all.ptr<float>(i);
        if (r[0] * r[3] + r[1] * r[4] + r[2] * r[5] < 0.0f) src.push_back(all.row(i));
      }
      if (src.rows < 10) continue;
      const_cast<cv::ppf_match_3d::ICP&>(icp).registerModelToScene(src, crop, residual, delta);
      p->appendPose(delta);
      p->residual = residual;
    }
    const double icp_ms = ms_since(t2);
    const binpick::recognition::RecognitionResult result = select(poses);
    const double total_ms = ms_since(t0);
    const auto e = binpick::recognition::evaluate(models, result, gt);
    const auto e0 = binpick::recognition::evaluate(models, select(before_icp), gt);
    std::vector<double> terr, rerr;
    for (const auto& o : e.objects) terr.push_back(o.translation_error), rerr.push_back(o.rotation_error);
    std::sort(terr.begin(), terr.end()), std::sort(rerr.begin(), rerr.end());
    spdlog::info("peer: before ICP recall_visible {:.3f} precision {:.3f}; after ICP median nearest error {:.1f} mm {:.1f} deg",
                 e0.recall_visible, e0.precision, terr.empty() ? 0.0 : 1000 * terr[terr.size() / 2],
                 rerr.empty() ? 0.0 : rerr[rerr.size() / 2] * 180 / M_PI);
    std::fflush(stdout);
    std::printf(
        "peer %s: %d scene points, %zu detections, recall_visible %.3f precision %.3f, ms cloud %.1f match %.1f icp %.1f total "
        "%.1f\n",
        dir.string().c_str(), scene.rows, result.detected.size(), e.recall_visible, e.precision, cloud_ms, match_ms, icp_ms,
        total_ms);
    std::fflush(stdout);
    out["scenes"].push_back(Json{{"dir", dir.string()},
                                 {"scene_points", scene.rows},
                                 {"objects", n_keep},
                                 {"detections", e.detections},
                                 {"correct", e.correct},
                                 {"visible_objects", e.visible_objects},
                                 {"visible_correct", e.visible_correct},
                                 {"recall_visible", e.recall_visible},
                                 {"precision", e.precision},
                                 {"recall_visible_before_icp", e0.recall_visible},
                                 {"precision_before_icp", e0.precision},
                                 {"ms", {{"cloud", cloud_ms}, {"match", match_ms}, {"icp", icp_ms}, {"total", total_ms}}}});
  }
  binpick::write_atomically(args.out, [&](std::ostream& os) { os << out.dump(2) << '\n'; });
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(parse(argc, argv));
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const cv::Exception& e) {
    spdlog::error("OpenCV: {}", e.what());
    return 3;
  }
}
