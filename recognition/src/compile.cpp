// Compiling object models for recognition (RecognitionModel) and the per-frame workspace.
#include "binpick/core/error.hpp"
#include "stages.hpp"

#include <algorithm>
#include <memory>
#include <utility>

namespace binpick::recognition {

const ObjectModel& RecognitionModel::object() const {
  require_input(data_ != nullptr, "recognition: an empty RecognitionModel (not compiled)");
  return data_->object;
}

RecognitionModel compile(const ObjectModel& model, const RecognitionParams& params) {
  auto data = std::make_shared<detail::CompiledModel>();
  data->object = model;
  data->verify_params = params.verification;
  data->search_params = params.search;
  data->point_pairs_params = params.point_pairs;
  if (params.verify) {
    const VerifyParams& v = params.verification;
    const PoseSearchParams& s = params.search;
    require_input(v.sample_spacing > 0.0 && v.coarse_spacing > 0.0 && s.reference_spacing > 0.0,
                  "recognition.verification: sample spacings must be > 0");
    data->verification = true;
    data->fine = sample_surface(model, v.sample_spacing);
    data->coarse = sample_surface(model, v.coarse_spacing);
    data->flips =
        near_symmetries(model, data->fine, sample_surface(model, s.reference_spacing), s.symmetry_tolerance, s.min_near_symmetry);
    if (v.self_occlusion) {
      // A z-buffer a few hundred cells a side, 0.3-2 mm per cell, is far finer than the samples.
      const double size = model.diameter > 0.0 ? model.diameter : 2.0 * model.boundary_box.half_extents.norm();
      const double cell = std::clamp(size / 256.0, 3e-4, 2e-3);
      data->view_centre_O = model.boundary_box.X_AB.translation();
      data->fine_views = ViewSamples(model.mesh, data->fine, v.view_directions, cell, 5e-4);
      data->coarse_views = ViewSamples(model.mesh, data->coarse, v.view_directions, cell, 5e-4);
    }
  }
  if (params.point_pairs.enabled) {
    const double size = model.diameter > 0.0 ? model.diameter : 2.0 * model.boundary_box.half_extents.norm();
    data->point_pairs = make_point_pair_model(model, params.point_pairs.sampling * size, params.point_pairs.angle_bins);
  }
  RecognitionModel out;
  out.data_ = std::move(data);
  return out;
}

std::vector<RecognitionModel> compile(const std::vector<ObjectModel>& models, const RecognitionParams& params) {
  std::vector<RecognitionModel> out;
  out.reserve(models.size());
  for (const auto& m : models) out.push_back(compile(m, params));
  return out;
}

RecognitionWorkspace::RecognitionWorkspace() : data_(std::make_unique<detail::WorkspaceData>()) {}
RecognitionWorkspace::~RecognitionWorkspace() = default;
RecognitionWorkspace::RecognitionWorkspace(RecognitionWorkspace&&) noexcept = default;
RecognitionWorkspace& RecognitionWorkspace::operator=(RecognitionWorkspace&&) noexcept = default;

}  // namespace binpick::recognition
