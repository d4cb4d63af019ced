// Point-pair votes of one model (beyond the paper, for parts its feature pairs cannot pose): each
// reference point's pose is a dot vote in the orientation Hough space; a peak's positions cluster
// into objects, refined onto the range image, and go on through the same verification as pair votes.
#include "binpick/core/timing.hpp"
#include "depth_refine.hpp"
#include "hough.hpp"
#include "stages.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <numeric>

namespace binpick::recognition::detail {

namespace {

double diameter_of(const ObjectModel& m) { return m.diameter > 0.0 ? m.diameter : 2.0 * m.boundary_box.half_extents.norm(); }

// A pose with its symmetric images folded onto one: about a continuous symmetry axis the turn that
// leaves the axis where the shortest arc puts it, then the closest discrete symmetry to the identity.
// The translation follows (symmetries turn about the model's symmetry centre).
Pose fold_pose(const ObjectModel& model, const Pose& X, int* symmetry) {
  const Eigen::Vector3d c = model.symmetry_center_O;
  Eigen::Matrix3d R = X.linear();
  const Eigen::Vector3d& a = model.continuous_symmetry_axis_O;
  if (a.norm() > 1e-9) {
    const Eigen::Vector3d a_O = a.normalized();
    R = Eigen::Quaterniond::FromTwoVectors(a_O, X.linear() * a_O).toRotationMatrix();
  }
  const Eigen::Matrix3d R_f = fold_symmetry(R, model.symmetries, symmetry);
  Pose out;
  out.linear() = R_f;
  out.translation() = X.translation() + (X.linear() - R_f) * c;
  return out;
}

// The members' pose re-expressed under the symmetry that brings it closest to R_ref.
Pose aligned_pose(const ObjectModel& model, const Pose& X, const Eigen::Matrix3d& R_ref) {
  if (model.symmetries.empty()) return X;
  const int s = closest_symmetry(R_ref, X.linear(), model.symmetries);
  Pose out;
  out.linear() = X.linear() * model.symmetries[s];
  out.translation() = X.translation() + (X.linear() - out.linear()) * model.symmetry_center_O;
  return out;
}

}  // namespace

void point_pair_hypotheses(Frame& f, int m, std::vector<Hypothesis>& detected, std::vector<Hypothesis>& possible,
                           std::vector<HoughCell>& cells) {
  const CompiledModel& c = f.compiled(m);
  if (c.point_pairs.empty() || !f.use_depth() || f.features.cloud_points.empty()) return;
  const auto t0 = SteadyClock::now();
  const ObjectModel& model = f.object(m);
  const PointPairParams& p = f.params.point_pairs;
  double background = 0.0;
  for (const auto& rm : f.models) background = std::max(background, 1.2 * diameter_of(rm.object()));
  const ScenePoints scene = sample_scene_points(f.features, c.point_pairs.step, background);
  const std::vector<PointPairPose> poses = vote_point_pairs(c.point_pairs, scene, p.reference_step, p.min_votes);
  std::vector<Vote> votes(poses.size());
  std::vector<Pose> folded(poses.size());
  HoughSpace hough(f.params.hough_bin);
  for (std::size_t v = 0; v < poses.size(); ++v) {
    folded[v] = fold_pose(model, poses[v].X_CO, &votes[v].symmetry);
    votes[v].model = m;
    votes[v].R_CO = poses[v].X_CO.linear();
    votes[v].R_CO_folded = folded[v].linear();
    hough.add(votes[v].R_CO_folded, static_cast<int>(v));
  }
  f.stats.point_pair_votes += static_cast<long long>(poses.size());
  RecognitionParams peak_params = f.params;
  peak_params.high_threshold = p.high_threshold;
  peak_params.low_threshold = p.low_threshold;
  const std::vector<Peak> peaks = find_peaks(hough, votes, model, m, peak_params);
  for (const auto& [k, ids] : hough.cells())
    cells.push_back({m, hough.cell_center(hough.cell(k)), static_cast<int>(ids.size()), false});
  const double radius = p.cluster_fraction * diameter_of(model);
  DepthRefineParams icp;
  icp.iterations = p.icp_iterations;
  for (const Peak& peak : peaks) {
    ++f.stats.peaks;
    peak.high ? ++f.stats.high_peaks : ++f.stats.low_peaks;
    // Greedy clusters of the peak's positions, strongest reference first.
    std::vector<int> order = peak.votes;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return poses[a].votes > poses[b].votes; });
    std::vector<char> taken(poses.size(), 0);
    std::vector<std::pair<int, Pose>> clusters;  // (members, pose)
    for (int seed : order) {
      if (taken[seed]) continue;
      const Pose X_seed = aligned_pose(model, folded[seed], peak.R_CO);
      Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d R_sum = Eigen::Matrix3d::Zero();
      int members = 0;
      for (int v : order) {
        if (taken[v]) continue;
        const Pose X_v = aligned_pose(model, folded[v], peak.R_CO);
        if ((X_v.translation() - X_seed.translation()).norm() > radius) continue;
        taken[v] = 1;
        t_sum += X_v.translation();
        R_sum += X_v.linear();
        ++members;
      }
      Pose X = Pose::Identity();
      X.linear() = nearest_rotation(R_sum);
      X.translation() = t_sum / members;
      clusters.emplace_back(members, X);
    }
    for (const auto& [members, X] : clusters) {
      Hypothesis h;
      h.model = m;
      h.X_CO = X;
      h.peak_votes = peak.height();
      h.support = members;
      h.low = !peak.high || members < 2;
      if (icp.iterations > 0) h.X_CO = refine_to_depth(f.scorer->coarse_samples(h), h.X_CO, *f.depth, f.camera.intrinsics, icp);
      std::vector<char> held;
      explain(model, f.features, h.X_CO, f.params, f.slack, &held);
      for (std::size_t k = 0; k < held.size(); ++k)
        if (held[k]) h.features.push_back(SceneRef{FeatureType::kPlane, static_cast<int>(k)});
      f.record_one("point-pair clusters", h);
      if (!peak.high) {
        Hypothesis q = h;
        q.positions = {h.X_CO.translation()};
        possible.push_back(std::move(q));
        if (peak.height() < f.params.low_peaks.min_votes) continue;
      }
      if (f.scorer->clearly_wrong(f.scorer->coarse(h))) {
        ++f.stats.rejected_by_verify;
        continue;
      }
      detected.push_back(std::move(h));
    }
  }
  f.stats.point_pairs_ms += ms_since(t0);
}

}  // namespace binpick::recognition::detail
