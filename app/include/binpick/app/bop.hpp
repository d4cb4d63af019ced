// The BOP format (Hodaň et al., bop.felk.cvut.cz) out: binpick frames as BOP scenes and images,
// binpick models as a BOP models/ folder, binpick detections as a BOP results CSV.
//
// A dataset folder DIR holds camera.json, models/ (models_info.json, obj_NNNNNN.ply in mm) and
// test/NNNNNN/ scenes: depth/IIIIII.png (16-bit, depth_mm = value * depth_scale), mask/ and
// mask_visib/ IIIIII_GGGGGG.png (8-bit, 255 = covered) per ground-truth object, scene_camera.json,
// scene_gt.json, scene_gt_info.json, and binpick's extension scene_binpick.json (the pick of each
// frame) with scene_binpick_results.csv (what recognition found in each frame).
//
// Conventions (as the BOP toolkit reads them): obj_id = binpick model index + 1 (the order of the
// scene's `objects`); rotations 3x3 row-major; translations in mm; X_CO = model in camera
// (cam_R_m2c, cam_t_m2c), X_CW = world in camera (cam_R_w2c, cam_t_w2c); bounding boxes
// [x, y, w, h] of the covered pixels with w = x_max - x_min and h = y_max - y_min (the toolkit's
// calc_2d_bbox), [-1, -1, -1, -1] when no pixel is visible. The silhouette (mask, px_count_all,
// bbox_obj) is the object rendered alone, clipped to the image; the visible part (mask_visib,
// px_count_visib, bbox_visib) is its label in the label image; visib_fract = visib / all, which is
// binpick's visible_fraction; px_count_valid counts silhouette pixels with a depth return.
#pragma once

#include "binpick/app/trial.hpp"
#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/perception.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace binpick::app::bop {

/// mm per depth unit in exported depth PNGs: 0.1 mm steps up to 6.5 m.
inline constexpr double kDepthScale = 0.1;

/// A write that failed while exporting (disk full, I/O error, folder not writable); the message
/// names the file. A batch stops on it, as on a failed log write.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One ground-truth object of one image. Its pixels are kept in a window of the image that holds
/// all of them (most of an image is not the object).
struct GtObject {
  int obj_id = 1;                     ///< BOP object id
  Pose X_CO = Pose::Identity();       ///< model in camera, metres
  int x = 0, y = 0;                   ///< the window's top-left pixel
  int width = 0, height = 0;          ///< the window's size (0 = outside the image)
  std::vector<std::uint8_t> mask;     ///< silhouette alone, row-major over the window, 1 = covered
  std::vector<std::uint8_t> visible;  ///< visible pixels, row-major over the window, 1 = visible
};

/// BOP's per-object statistics of one image (scene_gt_info.json).
struct GtInfo {
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};
  std::array<int, 4> bbox_visib{-1, -1, -1, -1};
  long long px_count_all = 0;
  long long px_count_valid = 0;
  long long px_count_visib = 0;
  double visib_fract = 0.0;
};

/// [x, y, w, h] in image pixels of the set pixels of a window's mask (BOP: w = x_max - x_min), or all -1.
std::array<int, 4> bbox_of(const GtObject& window, const std::vector<std::uint8_t>& mask);
/// The statistics of `object` in an image with sensed `depth`.
GtInfo gt_info(const GtObject& object, const DepthImage& depth);

/// The pixels of `object`'s window that carry `label` in a label image, row-major over the window.
std::vector<std::uint8_t> label_mask(const LabelImage& labels, std::uint16_t label, const GtObject& window);

/// The JSON forms BOP uses: 9 numbers row-major, 3 numbers in mm.
Json rotation_json(const Eigen::Matrix3d& R);
Json translation_mm_json(const Eigen::Vector3d& t_m);

/// One line of a BOP results CSV (no newline): scene_id,im_id,obj_id,score,R,t,time with R
/// row-major, t in mm; `time` in seconds, -1 when not measured.
std::string result_line(int scene_id, int im_id, int obj_id, double score, const Pose& X_CO, double time);
inline constexpr const char* kResultsHeader = "scene_id,im_id,obj_id,score,R,t,time";

/// Writes DIR/camera.json (fx, fy, cx, cy, width, height, depth_scale) and DIR/models/
/// (models_info.json and obj_NNNNNN.ply in mm, NNNNNN = model index + 1). Throws WriteError.
void write_dataset_files(const std::filesystem::path& dir, const CameraIntrinsics& intrinsics,
                         const std::vector<ObjectModel>& models);

/// models_info.json's entry of one model: diameter, min_x/y/z, size_x/y/z (mm),
/// symmetries_discrete (4x4 row-major, translation in mm, identity left out) and
/// symmetries_continuous ({axis, offset in mm}) from the model's symmetries.
Json model_info_json(const ObjectModel& model);

/// One BOP scene, written image by image into a temporary folder beside `scene_dir` and renamed
/// to it by commit() (replacing what was there); dropped uncommitted, it leaves nothing behind.
/// Every write is checked: a failure throws WriteError naming the file.
///
/// The image files (depth PNG compression above all) are written by a thread of the writer's own
/// while the caller goes on with its next frame; at most two images wait for it. A failed write
/// shows at the next add_image() or at commit().
class SceneWriter {
 public:
  SceneWriter(std::filesystem::path scene_dir, int scene_id);
  ~SceneWriter();
  SceneWriter(const SceneWriter&) = delete;
  SceneWriter& operator=(const SceneWriter&) = delete;

  /// Writes depth/ and the masks of image `im_id` and keeps its camera, ground truth and statistics.
  /// `detected` (poses in the world) go to the results CSV with -1 as time; `extension` (any
  /// JSON, e.g. the frame's pick) to scene_binpick.json.
  void add_image(int im_id, const Camera& camera, const DepthImage& depth, std::vector<GtObject> objects,
                 const std::vector<DetectedObject>& detected, Json extension);
  /// Writes scene_camera.json, scene_gt.json, scene_gt_info.json, scene_binpick.json and
  /// scene_binpick_results.csv, then renames the folder into place.
  void commit(const Json& scene_extension = Json::object());
  [[nodiscard]] int images() const { return images_; }

 private:
  struct Files;  // the thread that writes the image files
  std::unique_ptr<Files> files_;
  std::filesystem::path dir_, tmp_;
  int scene_id_;
  int images_ = 0;
  bool committed_ = false;
  Json camera_ = Json::object(), gt_ = Json::object(), info_ = Json::object(), extension_ = Json::object();
  std::string results_;
};

/// DIR/test/NNNNNN for scene `scene_id`.
std::filesystem::path scene_dir(const std::filesystem::path& dataset_dir, long long scene_id);

}  // namespace binpick::app::bop
