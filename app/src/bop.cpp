// BOP export: the files of a BOP dataset from binpick frames and models (bop.hpp states the
// conventions). Every write is checked; a scene's folder is renamed into place whole, the dataset's
// own files go through temporary names.
#include "binpick/app/bop.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/png_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <cerrno>
#include <cstring>
#include <cstdio>
#include <system_error>

namespace binpick::app::bop {
namespace {

/// Runs a write and turns any failure into a WriteError (the message already names the file).
template <class F>
void checked(F&& write) {
  try {
    write();
  } catch (const WriteError&) {
    throw;
  } catch (const std::exception& e) {
    throw WriteError(e.what());
  }
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  checked([&] { write_atomically(path, [&](std::ostream& os) { os << text; }); });
}

std::string json_text(const Json& j) { return j.dump(2) + "\n"; }

void make_dirs(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw WriteError(dir.string() + ": cannot create folder (" + ec.message() + ")");
}

std::string id6(long long id) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld", id);
  return buf;
}

/// The mesh as ASCII PLY in mm with area-weighted vertex normals (the BOP toolkit's renderers
/// read x, y, z, nx, ny, nz and vertex_indices).
std::string mesh_ply_mm(const TriangleMesh& mesh, const std::string& name) {
  std::vector<Eigen::Vector3d> normals(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d n = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    for (int k = 0; k < 3; ++k) normals[static_cast<std::size_t>(tri[k])] += n;
  }
  std::string out = "ply\nformat ascii 1.0\ncomment binpick model " + name + ", millimetres\nelement vertex " +
                    std::to_string(mesh.vertices.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float "
                    "nz\nelement face " +
                    std::to_string(mesh.triangles.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  char line[256];
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = 1000.0 * mesh.vertices[i];
    const double len = normals[i].norm();
    const Eigen::Vector3d n = len > 0 ? Eigen::Vector3d(normals[i] / len) : Eigen::Vector3d::Zero();
    std::snprintf(line, sizeof line, "%.6f %.6f %.6f %.6f %.6f %.6f\n", p.x(), p.y(), p.z(), n.x(), n.y(), n.z());
    out += line;
  }
  for (const auto& tri : mesh.triangles) {
    std::snprintf(line, sizeof line, "3 %d %d %d\n", tri[0], tri[1], tri[2]);
    out += line;
  }
  return out;
}

/// Writes a file inside the scene's temporary folder: the folder is renamed into place whole, so
/// its files need no temporary names of their own. Every write and the close are checked.
void write_in_scene(const std::filesystem::path& path, const std::string& bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw WriteError(path.string() + ": cannot write (" + std::strerror(errno) + ")");
  const std::string reason = write_all(fd, bytes);
  if (!reason.empty()) {
    ::close(fd);
    throw WriteError(path.string() + ": write failed (" + reason + ")");
  }
  if (::close(fd) != 0) throw WriteError(path.string() + ": write failed (" + std::strerror(errno) + ")");
}

/// A window's mask as a whole-image 8-bit PNG, 255 = set.
void write_mask_png(const GtObject& o, const std::vector<std::uint8_t>& mask, int width, int height,
                    std::vector<std::uint8_t>& scratch, const std::filesystem::path& path) {
  scratch.resize(mask.size());
  for (std::size_t p = 0; p < mask.size(); ++p) scratch[p] = mask[p] != 0 ? 255 : 0;
  write_in_scene(path, encode_png_gray8_window(width, height, o.x, o.y, o.width, o.height, scratch));
}

}  // namespace

std::array<int, 4> bbox_of(const GtObject& o, const std::vector<std::uint8_t>& mask) {
  int x0 = o.width, y0 = o.height, x1 = -1, y1 = -1;
  for (int v = 0; v < o.height; ++v) {
    const std::uint8_t* row = &mask[static_cast<std::size_t>(v) * static_cast<std::size_t>(o.width)];
    for (int u = 0; u < o.width; ++u) {
      if (row[u] == 0) continue;
      x0 = std::min(x0, u);
      x1 = std::max(x1, u);
      y0 = std::min(y0, v);
      y1 = std::max(y1, v);
    }
  }
  if (x1 < 0) return {-1, -1, -1, -1};
  return {o.x + x0, o.y + y0, x1 - x0, y1 - y0};
}

GtInfo gt_info(const GtObject& o, const DepthImage& depth) {
  const std::size_t n = static_cast<std::size_t>(o.width) * static_cast<std::size_t>(o.height);
  require_input(o.mask.size() == n && o.visible.size() == n && o.x >= 0 && o.y >= 0 && o.x + o.width <= depth.width &&
                    o.y + o.height <= depth.height,
                "bop: an object's window does not fit the depth image");
  GtInfo info;
  for (int v = 0; v < o.height; ++v)
    for (int u = 0; u < o.width; ++u) {
      const std::size_t p = static_cast<std::size_t>(v) * static_cast<std::size_t>(o.width) + static_cast<std::size_t>(u);
      if (o.mask[p] != 0) {
        ++info.px_count_all;
        if (depth.valid(o.x + u, o.y + v)) ++info.px_count_valid;
      }
      if (o.visible[p] != 0) ++info.px_count_visib;
    }
  info.visib_fract =
      info.px_count_all > 0 ? static_cast<double>(info.px_count_visib) / static_cast<double>(info.px_count_all) : 0.0;
  // BOP gives both boxes only for objects with a visible pixel.
  if (info.px_count_visib > 0) {
    info.bbox_obj = bbox_of(o, o.mask);
    info.bbox_visib = bbox_of(o, o.visible);
  }
  return info;
}

std::vector<std::uint8_t> label_mask(const LabelImage& labels, std::uint16_t label, const GtObject& o) {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(o.width) * static_cast<std::size_t>(o.height));
  for (int v = 0; v < o.height; ++v)
    for (int u = 0; u < o.width; ++u)
      mask[static_cast<std::size_t>(v) * static_cast<std::size_t>(o.width) + static_cast<std::size_t>(u)] =
          labels.at(o.x + u, o.y + v) == label ? 1 : 0;
  return mask;
}

Json rotation_json(const Eigen::Matrix3d& R) {
  Json j = Json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) j.push_back(R(r, c));
  return j;
}

Json translation_mm_json(const Eigen::Vector3d& t_m) { return Json::array({1000.0 * t_m.x(), 1000.0 * t_m.y(), 1000.0 * t_m.z()}); }

std::string result_line(int scene_id, int im_id, int obj_id, double score, const Pose& X_CO, double time) {
  std::string line = std::to_string(scene_id) + "," + std::to_string(im_id) + "," + std::to_string(obj_id) + ",";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f,", score);
  line += buf;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      std::snprintf(buf, sizeof buf, "%s%.9f", r + c == 0 ? "" : " ", X_CO.linear()(r, c));
      line += buf;
    }
  line += ",";
  for (int k = 0; k < 3; ++k) {
    std::snprintf(buf, sizeof buf, "%s%.6f", k == 0 ? "" : " ", 1000.0 * X_CO.translation()[k]);
    line += buf;
  }
  std::snprintf(buf, sizeof buf, ",%.6f", time);
  line += buf;
  return line;
}

Json model_info_json(const ObjectModel& model) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(0.0), hi = Eigen::Vector3d::Constant(0.0);
  if (!model.mesh.vertices.empty()) {
    lo = hi = model.mesh.vertices.front();
    for (const auto& p : model.mesh.vertices) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  lo *= 1000.0;
  hi *= 1000.0;
  Json info{{"diameter", 1000.0 * model.diameter}, {"min_x", lo.x()}, {"min_y", lo.y()}, {"min_z", lo.z()},
            {"size_x", hi.x() - lo.x()},           {"size_y", hi.y() - lo.y()}, {"size_z", hi.z() - lo.z()}};
  // A symmetry R turns the model about its centre c: x -> R (x - c) + c, so t = c - R c.
  const Eigen::Vector3d c_mm = 1000.0 * model.symmetry_center_O;
  Json discrete = Json::array();
  for (const auto& R : model.symmetries) {
    if (R.isApprox(Eigen::Matrix3d::Identity(), 1e-9)) continue;  // BOP lists the identity implicitly
    const Eigen::Vector3d t = c_mm - R * c_mm;
    Json m = Json::array();
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) m.push_back(R(r, k));
      m.push_back(t[r]);
    }
    for (double x : {0.0, 0.0, 0.0, 1.0}) m.push_back(x);
    discrete.push_back(m);
  }
  if (!discrete.empty()) info["symmetries_discrete"] = discrete;
  if (model.continuous_symmetry_axis_O.norm() > 0) {
    const Eigen::Vector3d a = model.continuous_symmetry_axis_O.normalized();
    info["symmetries_continuous"] =
        Json::array({Json{{"axis", Json::array({a.x(), a.y(), a.z()})}, {"offset", Json::array({c_mm.x(), c_mm.y(), c_mm.z()})}}});
  }
  return info;
}

void write_dataset_files(const std::filesystem::path& dir, const CameraIntrinsics& K, const std::vector<ObjectModel>& models) {
  make_dirs(dir / "models");
  const Json camera{{"cx", K.cx}, {"cy", K.cy},         {"depth_scale", kDepthScale}, {"fx", K.fx},
                    {"fy", K.fy}, {"height", K.height}, {"width", K.width}};
  write_text(dir / "camera.json", json_text(camera));
  Json info = Json::object();
  for (std::size_t i = 0; i < models.size(); ++i) {
    const std::string id = id6(static_cast<long long>(i) + 1);
    write_text(dir / "models" / ("obj_" + id + ".ply"), mesh_ply_mm(models[i].mesh, models[i].name));
    info[std::to_string(i + 1)] = model_info_json(models[i]);
  }
  write_text(dir / "models" / "models_info.json", json_text(info));
}

std::filesystem::path scene_dir(const std::filesystem::path& dataset_dir, long long scene_id) {
  return dataset_dir / "test" / id6(scene_id);
}

struct SceneWriter::Files {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::function<void()>> queue;
  std::exception_ptr failure;  // the first failed write; later work is dropped
  bool busy = false, stop = false;
  std::thread thread;

  Files() : thread([this] { run(); }) {}
  ~Files() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stop = true;
      queue.clear();  // after commit() nothing is left; without it the scene is dropped anyway
    }
    changed.notify_all();
    thread.join();
  }
  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return stop || !queue.empty(); });
      if (queue.empty()) return;  // stopped with nothing left
      std::function<void()> work = std::move(queue.front());
      queue.pop_front();
      busy = true;
      lock.unlock();
      std::exception_ptr error;
      try {
        work();
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      busy = false;
      if (error && !failure) failure = error;
      if (failure) queue.clear();
      changed.notify_all();
    }
  }
  /// Queues `work` once fewer than two are waiting; throws the first failure so far.
  void push(std::function<void()> work) {
    std::unique_lock<std::mutex> lock(mutex);
    changed.wait(lock, [&] { return failure || queue.size() < 2; });
    if (failure) std::rethrow_exception(failure);
    queue.push_back(std::move(work));
    changed.notify_all();
  }
  /// Waits until everything queued is written; throws the first failure.
  void drain() {
    std::unique_lock<std::mutex> lock(mutex);
    changed.wait(lock, [&] { return failure || (queue.empty() && !busy); });
    if (failure) std::rethrow_exception(failure);
  }
};

SceneWriter::SceneWriter(std::filesystem::path scene_dir, int scene_id) : dir_(std::move(scene_dir)), scene_id_(scene_id) {
  tmp_ = dir_.parent_path() / ("." + dir_.filename().string() + ".tmp" + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::remove_all(tmp_, ec);
  for (const char* sub : {"depth", "mask", "mask_visib"}) make_dirs(tmp_ / sub);
  files_ = std::make_unique<Files>();
}

SceneWriter::~SceneWriter() {
  files_.reset();  // finishes or drops what is queued, then stops the thread
  if (committed_) return;
  std::error_code ec;
  std::filesystem::remove_all(tmp_, ec);
}

void SceneWriter::add_image(int im_id, const Camera& camera, const DepthImage& depth, std::vector<GtObject> objects,
                            const std::vector<DetectedObject>& detected, Json extension) {
  const std::string im = id6(im_id);
  const CameraIntrinsics& K = camera.intrinsics;
  const Pose X_CW = camera.X_WC.inverse();
  camera_[std::to_string(im_id)] = Json{{"cam_K", Json::array({K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0})},
                                        {"cam_R_w2c", rotation_json(X_CW.linear())},
                                        {"cam_t_w2c", translation_mm_json(X_CW.translation())},
                                        {"depth_scale", kDepthScale}};
  Json gt = Json::array(), info = Json::array();
  for (const GtObject& o : objects) {
    gt.push_back(Json{{"cam_R_m2c", rotation_json(o.X_CO.linear())},
                      {"cam_t_m2c", translation_mm_json(o.X_CO.translation())},
                      {"obj_id", o.obj_id}});
    const GtInfo s = gt_info(o, depth);
    info.push_back(Json{{"bbox_obj", s.bbox_obj},
                        {"bbox_visib", s.bbox_visib},
                        {"px_count_all", s.px_count_all},
                        {"px_count_valid", s.px_count_valid},
                        {"px_count_visib", s.px_count_visib},
                        {"visib_fract", s.visib_fract}});
  }
  // The files: on the writer's thread, from copies (the caller reuses its buffers).
  files_->push([dir = tmp_, im, depth, objects = std::move(objects)] {
    checked([&] { write_depth_png(depth, dir / "depth" / (im + ".png"), kDepthScale); });
    std::vector<std::uint8_t> scratch;
    for (std::size_t g = 0; g < objects.size(); ++g) {
      const std::string name = im + "_" + id6(static_cast<long long>(g)) + ".png";
      write_mask_png(objects[g], objects[g].mask, depth.width, depth.height, scratch, dir / "mask" / name);
      write_mask_png(objects[g], objects[g].visible, depth.width, depth.height, scratch, dir / "mask_visib" / name);
    }
  });
  gt_[std::to_string(im_id)] = gt;
  info_[std::to_string(im_id)] = info;
  for (const auto& d : detected)
    results_ += result_line(scene_id_, im_id, d.model + 1, d.score, X_CW * d.X_WO, -1.0) + "\n";
  extension_[std::to_string(im_id)] = std::move(extension);
  ++images_;
}

void SceneWriter::commit(const Json& scene_extension) {
  files_->drain();
  write_text(tmp_ / "scene_camera.json", json_text(camera_));
  write_text(tmp_ / "scene_gt.json", json_text(gt_));
  write_text(tmp_ / "scene_gt_info.json", json_text(info_));
  Json ext = scene_extension;
  ext["images"] = extension_;
  write_text(tmp_ / "scene_binpick.json", json_text(ext));
  write_text(tmp_ / "scene_binpick_results.csv", std::string(kResultsHeader) + "\n" + results_);
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
  if (ec) throw WriteError(dir_.string() + ": cannot replace the folder (" + ec.message() + ")");
  std::filesystem::rename(tmp_, dir_, ec);
  if (ec) throw WriteError(dir_.string() + ": cannot rename the temporary folder (" + ec.message() + ")");
  committed_ = true;
}

}  // namespace binpick::app::bop
