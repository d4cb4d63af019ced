// Beyond the paper: refinement of each hypothesis onto the patches that agree with its faces, and the
// choice between a pose and its half-turned twins (near-symmetries and the box's half turns).
#include "refine.hpp"
#include "stages.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <utility>

namespace binpick::recognition::detail {

// Refinement comes first, so that verification and ranking see the better pose. Without a depth
// image the refined pose is kept only when more patches agree with it than with the voted one (with
// the same patches the clusters' least squares is already the better estimate); with one, the pose
// the image confirms more is kept.
void refine_hypotheses(Frame& f, std::vector<Hypothesis>& detected) {
  for (auto& h : detected) h.explained = explain(f.object(h.model), f.features, h.X_CO, f.params, f.slack);
  if (!f.params.refine) return;
  for (auto& h : detected) {
    Hypothesis r = h;
    r.X_CO = refine_pose(f.object(h.model), f.features, h.X_CO, f.params);
    r.explained = explain(f.object(h.model), f.features, r.X_CO, f.params, f.slack);
    if (f.use_depth()) {
      if (f.scorer->depth_score(f.scorer->coarse(r)) > f.scorer->depth_score(f.scorer->coarse(h))) h = std::move(r);
    } else if (r.explained.planes > h.explained.planes) {
      h = std::move(r);
    }
  }
}

namespace {

// A near-symmetric model (most of its surface unchanged by a half turn) votes both twins alike, and
// whole-surface scores barely differ; the parts the half turn moves decide between them.
void choose_near_symmetric_twin(Frame& f, Hypothesis& h) {
  DepthScorer& scorer = *f.scorer;
  for (const auto& flip : f.compiled(h.model).flips) {
    const double own = scorer.distinct(flip, h.X_CO);
    Hypothesis twin = h;
    twin.X_CO = h.X_CO * flip.S_O;
    if (scorer.distinct(flip, twin.X_CO) <= own) continue;
    // The whole surface must not speak against the twin (the distinct parts may be few).
    if (scorer.twin_score(scorer.fine(twin)) < scorer.twin_score(scorer.fine(h))) continue;
    twin.explained = explain(f.object(h.model), f.features, twin.X_CO, f.params, f.slack);
    h = std::move(twin);
  }
}

// Half turns about the box axes through the symmetry centre map the seen faces of a plate-like part
// onto their opposites; refined onto the patches, the twin that the image confirms clearly more
// replaces the voted pose (the 180-degree flips of the casting). Half turns through the box centre
// as well add nothing on the casting heaps and double the cost.
void choose_half_turned_twin(Frame& f, Hypothesis& h) {
  DepthScorer& scorer = *f.scorer;
  const ObjectModel& m = f.object(h.model);
  const Eigen::Matrix3d R_OB = m.boundary_box.X_AB.linear();
  const Eigen::Vector3d c = m.symmetry_center_O;
  double best = scorer.twin_score(scorer.coarse(h));
  Hypothesis best_h = h;
  for (int axis = 0; axis < 3; ++axis) {
    Pose S = Pose::Identity();
    S.linear() = Eigen::AngleAxisd(M_PI, R_OB.col(axis)).toRotationMatrix();
    S.translation() = c - S.linear() * c;
    Hypothesis twin = h;
    twin.X_CO = refine_pose(m, f.features, h.X_CO * S, f.params);
    const double sc = scorer.twin_score(scorer.coarse(twin));
    // A half turn that is also a near-symmetry barely changes the whole-surface score (noise
    // decides: as many right poses turned wrong as wrong ones right); the parts it moves must agree.
    auto disputed = [&] {
      for (const auto& flip : f.compiled(h.model).flips)
        if ((flip.S_O.linear() - S.linear()).cwiseAbs().maxCoeff() < 1e-6 &&
            scorer.distinct(flip, twin.X_CO) <= scorer.distinct(flip, h.X_CO))
          return true;
      return false;
    };
    if (sc > best + f.params.search.twin_margin && !disputed()) {
      best = sc;
      twin.explained = explain(m, f.features, twin.X_CO, f.params, f.slack);
      best_h = std::move(twin);
    }
  }
  h = std::move(best_h);
}

}  // namespace

void choose_twins(Frame& f, std::vector<Hypothesis>& detected) {
  if (!f.use_depth()) return;
  for (auto& h : detected) choose_near_symmetric_twin(f, h);
  for (auto& h : detected) choose_half_turned_twin(f, h);
}

}  // namespace binpick::recognition::detail
