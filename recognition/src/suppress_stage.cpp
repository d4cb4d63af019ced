// Duplicate suppression: strongest first (most surface confirmed by the image, else most patches
// explained); a hypothesis whose confirmed pixels a stronger one already took, or mostly made of its
// features, or at the same pose, is the same object seen through other votes.
#include "rivals.hpp"
#include "stages.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

namespace binpick::recognition::detail {

namespace {

Eigen::Vector3d box_centre(const ObjectModel& m, const Pose& X_CO) { return X_CO * m.boundary_box.X_AB.translation(); }
double min_half_extent(const ObjectModel& m) { return m.boundary_box.half_extents.minCoeff(); }
double model_diameter(const ObjectModel& m) { return m.diameter > 0.0 ? m.diameter : 2.0 * m.boundary_box.half_extents.norm(); }

// Claims on a grid of claim_cell_px-pixel cells: samples are a few pixels apart, so two poses of the
// same surface confirm neighbouring pixels rather than the same ones.
class ClaimGrid {
 public:
  ClaimGrid(const DepthImage& depth, int cell_px, WorkspaceData& ws)
      : width_(depth.width), cell_(cell_px), cols_(depth.width / cell_px + 1), claimed_(ws.claimed), bits_(ws.cell_bits) {
    claimed_.assign(static_cast<std::size_t>(cols_) * (depth.height / cell_px + 1), 0);
    bits_.assign((claimed_.size() + 63) / 64, 0);
  }
  [[nodiscard]] int cell(std::int32_t px) const { return (px / width_) / cell_ * cols_ + (px % width_) / cell_; }
  [[nodiscard]] bool claimed(std::int32_t px) const { return claimed_[cell(px)] != 0; }
  void claim(std::int32_t px) { claimed_[cell(px)] = 1; }
  // The distinct cells of some pixels in increasing order, through a bitmap over the grid: set, then
  // read back (and cleared) between the lowest and the highest word touched.
  std::vector<std::int32_t> sorted_cells(const std::vector<std::int32_t>& pixels) {
    std::vector<std::int32_t> cells;
    if (pixels.empty()) return cells;
    std::size_t lo = bits_.size(), hi = 0;
    for (const auto px : pixels) {
      const auto c = static_cast<std::size_t>(cell(px));
      bits_[c / 64] |= std::uint64_t{1} << (c % 64);
      lo = std::min(lo, c / 64);
      hi = std::max(hi, c / 64);
    }
    for (std::size_t w = lo; w <= hi; ++w) {
      for (std::uint64_t b = bits_[w]; b != 0; b &= b - 1)
        cells.push_back(static_cast<std::int32_t>(64 * w + static_cast<std::size_t>(__builtin_ctzll(b))));
      bits_[w] = 0;
    }
    return cells;
  }

 private:
  int width_, cell_, cols_;
  std::vector<char>& claimed_;
  std::vector<std::uint64_t>& bits_;
};

// A single-face pose and a rival turned otherwise that confirm mostly the same cells explain one
// object; the strength order counts confirmed samples only, so a block's half-turned twin posed from
// another of its faces could win on them while hiding much of its surface behind the seen one (§7
// seed 3: the twin confirmed 121 samples and hid 66, the true pose 118 and 3). The rival that
// explains the seen surface better stays.
void drop_beaten_rivals(Frame& f, std::vector<Hypothesis>& detected, ClaimGrid& grid) {
  std::vector<RivalPose> rivals(detected.size());
  for (std::size_t i = 0; i < detected.size(); ++i) {
    const Hypothesis& h = detected[i];
    RivalPose& r = rivals[i];
    r.model = h.model;
    r.R_CO = h.X_CO.linear();
    r.single_face = h.face_plane >= 0;
    r.score = h.rival_score;
    r.cells = grid.sorted_cells(f.scorer->fine(h).inlier_pixels);
  }
  RivalParams rp;
  rp.min_angle = 2.0 * f.params.hough_bin;
  rp.min_overlap = f.params.verification.rival_overlap;
  rp.min_shared = f.params.verification.min_inliers;
  rp.margin = f.params.single_face.margin;
  std::vector<std::vector<Eigen::Matrix3d>> symmetries;
  symmetries.reserve(f.models.size());
  for (const auto& m : f.models) symmetries.push_back(m.object().symmetries);
  const std::vector<char> beaten = beaten_rivals(rivals, symmetries, rp);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < detected.size(); ++i)
    if (!beaten[i]) detected[kept++] = std::move(detected[i]);
  f.stats.suppressed += static_cast<int>(detected.size() - kept);
  detected.resize(kept);
}

}  // namespace

std::vector<Hypothesis> suppress_duplicates(Frame& f, std::vector<Hypothesis> detected, std::vector<SceneRef>& explained,
                                            WorkspaceData& ws) {
  std::stable_sort(detected.begin(), detected.end(), [](const Hypothesis& a, const Hypothesis& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.explained.planes != b.explained.planes) return a.explained.planes > b.explained.planes;
    if (std::abs(a.explained.fit - b.explained.fit) > 1e-6) return a.explained.fit > b.explained.fit;
    if (a.support != b.support) return a.support > b.support;
    return a.peak_votes > b.peak_votes;
  });
  const bool use_depth = f.use_depth();
  const VerifyParams& v = f.params.verification;
  std::vector<Hypothesis> accepted;
  const RotationAngleBound same_turn(2.0 * f.params.hough_bin);  // rotations this close are one orientation
  std::optional<ClaimGrid> grid;
  if (use_depth) {
    grid.emplace(*f.depth, v.claim_cell_px, ws);
    drop_beaten_rivals(f, detected, *grid);
  }
  for (auto& h : detected) {
    const ObjectModel& model = f.object(h.model);
    bool duplicate = false;
    for (const auto& a : accepted) {
      const ObjectModel& other = f.object(a.model);
      if (!use_depth && overlap_fraction(h.features, a.features) >= 0.5) duplicate = true;
      if (a.model == h.model && (a.X_CO.translation() - h.X_CO.translation()).norm() < 0.1 * model_diameter(model) &&
          same_turn.below(a.X_CO.linear(), h.X_CO.linear(), model.symmetries))
        duplicate = true;
      // Two solids cannot share their centres: a differently turned pose there (e.g. the half turn
      // that maps a plane and a cylinder axis onto themselves) is the same object, weaker.
      if (use_depth && (box_centre(other, a.X_CO) - box_centre(model, h.X_CO)).norm() <
                           std::min(min_half_extent(other), min_half_extent(model)))
        duplicate = true;
    }
    DepthSupport s;
    if (use_depth && !duplicate) {
      s = f.scorer->fine(h);
      int free = 0;
      for (const auto px : s.inlier_pixels) free += grid->claimed(px) ? 0 : 1;
      if (free < v.min_free_inlier_fraction * static_cast<double>(s.inliers) || free < v.min_inliers) duplicate = true;
    }
    if (duplicate) {
      ++f.stats.suppressed;
      continue;
    }
    for (const auto px : s.inlier_pixels) grid->claim(px);
    accepted.push_back(h);
    for (const auto& feature : h.features)
      if (std::find(explained.begin(), explained.end(), feature) == explained.end()) explained.push_back(feature);
  }
  return accepted;
}

}  // namespace binpick::recognition::detail
