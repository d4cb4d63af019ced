// Point-pair tables of models and the votes of a frame's oriented points (Drost et al. 2010).
#include "point_pairs.hpp"

#include "binpick/core/error.hpp"
#include "verify.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <unordered_map>

namespace binpick::recognition {

namespace {

constexpr int kCosTable = 4096;  // entries of the cosine -> angle-bin table

// The rotation taking unit n to +x (about n × x).
Eigen::Matrix3f to_x(const Eigen::Vector3f& n) {
  const Eigen::Vector3f x = Eigen::Vector3f::UnitX();
  const float c = n.dot(x);
  if (c > 1.0f - 1e-6f) return Eigen::Matrix3f::Identity();
  if (c < -1.0f + 1e-6f) return Eigen::AngleAxisf(static_cast<float>(M_PI), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  const Eigen::Vector3f axis = n.cross(x).normalized();
  return Eigen::AngleAxisf(std::acos(c), axis).toRotationMatrix();
}

// atan2 to within 1e-4 rad (a minimax polynomial on [0, 1] and the octant): the turn is binned in
// 12-degree steps, and the library call costs several times more in the hot loop.
float fast_atan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx, s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0.0f) r = 3.14159274f - r;
  return y < 0.0f ? -r : r;
}

struct CosBins {
  std::vector<std::uint8_t> bins;
  explicit CosBins(int angle_bins) : bins(kCosTable) {
    for (int i = 0; i < kCosTable; ++i) {
      const double c = -1.0 + 2.0 * (i + 0.5) / kCosTable;
      bins[i] = static_cast<std::uint8_t>(std::min(angle_bins - 1, static_cast<int>(std::acos(c) / M_PI * angle_bins)));
    }
  }
  [[nodiscard]] int operator()(float c) const {
    const int i = static_cast<int>((c + 1.0f) * (0.5f * kCosTable));
    return bins[static_cast<std::size_t>(std::clamp(i, 0, kCosTable - 1))];
  }
};

// Both points on one plane: such pairs say only that a plane is there, while a face of n points
// holds n^2 of them, so they would fill the table and every lookup; pairs across edges and curved
// surfaces fix the pose.
bool coplanar(int a1, int a2, int a3, int bins) { return a3 == 0 && a1 == bins / 2 && a2 == bins / 2; }

int alpha_bin(float alpha, int bins) {
  const int b =
      static_cast<int>((alpha + static_cast<float>(M_PI)) * (static_cast<float>(bins) / (2.0f * static_cast<float>(M_PI))));
  return std::clamp(b, 0, bins - 1);
}

// One point per voxel: the candidate nearest the voxel's centre; the result is in voxel order.
template <typename Valid>
std::vector<std::size_t> one_per_voxel(const std::vector<Eigen::Vector3f>& p, double step, Valid&& valid) {
  std::unordered_map<std::int64_t, std::pair<float, std::size_t>> best;
  const float inv = static_cast<float>(1.0 / step);
  auto key_of = [&](const Eigen::Vector3f& q, Eigen::Vector3f& centre) {
    std::int64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const float c = std::floor(q[a] * inv);
      centre[a] = (c + 0.5f) / inv;
      k = k * 2097152 + (static_cast<std::int64_t>(c) + 1048576);
    }
    return k;
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!valid(i)) continue;
    Eigen::Vector3f centre;
    const std::int64_t k = key_of(p[i], centre);
    const float d = (p[i] - centre).squaredNorm();
    auto [it, inserted] = best.try_emplace(k, d, i);
    if (!inserted && (d < it->second.first || (d == it->second.first && i < it->second.second))) it->second = {d, i};
  }
  std::vector<std::pair<std::int64_t, std::size_t>> order;
  order.reserve(best.size());
  for (const auto& [k, v] : best) order.emplace_back(k, v.second);
  std::sort(order.begin(), order.end());
  std::vector<std::size_t> out;
  out.reserve(order.size());
  for (const auto& kv : order) out.push_back(kv.second);
  return out;
}

}  // namespace

PointPairModel make_point_pair_model(const ObjectModel& model, double step, int angle_bins) {
  require_input(std::isfinite(step) && step > 0.0, "point pairs: expected a step > 0 m, got " + std::to_string(step));
  require_input(angle_bins >= 4 && angle_bins <= 64, "point pairs: expected 4..64 angle bins, got " + std::to_string(angle_bins));
  PointPairModel m;
  m.step = step;
  m.max_distance = model.diameter > 0.0 ? model.diameter : 2.0 * model.boundary_box.half_extents.norm();
  m.angle_bins = angle_bins;
  m.alpha_bins = 2 * angle_bins;
  m.distance_bins = static_cast<int>(std::ceil(m.max_distance / step)) + 1;
  const SurfaceSamples dense = sample_surface(model, step / 3.0);
  std::vector<Eigen::Vector3f> p(dense.p_O.size()), n(dense.p_O.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = dense.p_O[i].cast<float>();
    n[i] = dense.n_O[i].cast<float>().normalized();
  }
  for (std::size_t i : one_per_voxel(p, step, [](std::size_t) { return true; })) {
    m.p_O.push_back(p[i]);
    m.n_O.push_back(n[i]);
    m.R_gO.push_back(to_x(n[i]));
  }
  require_input(m.p_O.size() < (1u << 24), "point pairs: too many model points (step too small for the part)");
  const CosBins cos_bin(angle_bins);
  const int A = angle_bins;
  const std::size_t keys = static_cast<std::size_t>(m.distance_bins) * A * A * A;
  std::vector<std::uint32_t> count(keys + 1, 0);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // (key, entry)
  const float reach = static_cast<float>(m.max_distance), inv_step = static_cast<float>(1.0 / step);
  for (std::size_t r = 0; r < m.p_O.size(); ++r)
    for (std::size_t i = 0; i < m.p_O.size(); ++i) {
      if (i == r) continue;
      const Eigen::Vector3f d = m.p_O[i] - m.p_O[r];
      const float dist = d.norm();
      if (dist > reach || dist < 1e-6f) continue;
      const Eigen::Vector3f u = d / dist;
      const int db = std::min(m.distance_bins - 1, static_cast<int>(dist * inv_step));
      const int a1 = cos_bin(m.n_O[r].dot(u)), a2 = cos_bin(m.n_O[i].dot(u)), a3 = cos_bin(m.n_O[r].dot(m.n_O[i]));
      if (coplanar(a1, a2, a3, A)) continue;
      const std::uint32_t k = static_cast<std::uint32_t>(((db * A + a1) * A + a2) * A + a3);
      const Eigen::Vector3f q = m.R_gO[r] * d;
      const int ab = alpha_bin(fast_atan2(q.z(), q.y()), m.alpha_bins);
      pairs.emplace_back(k, static_cast<std::uint32_t>(r << 8) | static_cast<std::uint32_t>(ab));
      ++count[k + 1];
    }
  m.begin.assign(keys + 1, 0);
  for (std::size_t k = 0; k < keys; ++k) m.begin[k + 1] = m.begin[k] + count[k + 1];
  m.entries.resize(pairs.size());
  std::vector<std::uint32_t> fill(m.begin.begin(), m.begin.end() - 1);
  for (const auto& [k, e] : pairs) m.entries[fill[k]++] = e;
  return m;
}

ScenePoints sample_scene_points(const SceneFeatures& features, double step, double background_extent) {
  ScenePoints s;
  const int W = features.cloud_width, H = features.cloud_height, st = features.cloud_step;
  if (W == 0 || H == 0) return s;
  std::vector<char> background(features.planes.size(), 0);
  for (std::size_t k = 0; k < features.planes.size(); ++k)
    background[k] =
        features.planes[k].rect_half_u > 0.5 * background_extent && features.planes[k].rect_half_v > 0.5 * background_extent;
  const auto valid = [&](std::size_t i) {
    const Eigen::Vector3f& p = features.cloud_points[i];
    const Eigen::Vector3f& n = features.cloud_normals[i];
    if (!std::isfinite(p.z()) || !std::isfinite(n.z())) return false;
    const int u = static_cast<int>(i % W) * st, v = static_cast<int>(i / W) * st;
    if (u >= features.width || v >= features.height) return false;
    const int label = features.region[static_cast<std::size_t>(v) * features.width + u];
    return !(label >= 0 && label < static_cast<int>(features.planes.size()) && background[label]);
  };
  for (std::size_t i : one_per_voxel(features.cloud_points, step, valid)) {
    s.p_C.push_back(features.cloud_points[i]);
    s.n_C.push_back(features.cloud_normals[i].normalized());
  }
  return s;
}

std::vector<PointPairPose> vote_point_pairs(const PointPairModel& model, const ScenePoints& scene, int reference_step,
                                            int min_votes) {
  std::vector<PointPairPose> out;
  const std::size_t n = scene.p_C.size();
  if (model.empty() || n < 2) return out;
  const float reach = static_cast<float>(model.max_distance), reach2 = reach * reach;
  const float inv_step = static_cast<float>(1.0 / model.step);
  const int A = model.angle_bins, NA = model.alpha_bins;
  const CosBins cos_bin(A);
  // Scene points bucketed by cells of the model's reach: a reference's partners lie in 27 cells.
  const float inv_cell = 1.0f / reach;
  auto cell_of = [&](const Eigen::Vector3f& p, int a) { return static_cast<int>(std::floor(p[a] * inv_cell)); };
  auto cell_key = [](int x, int y, int z) {
    return (static_cast<std::int64_t>(x) + 4096) * 67108864 + (static_cast<std::int64_t>(y) + 4096) * 8192 + (z + 4096);
  };
  std::vector<std::pair<std::int64_t, std::uint32_t>> cells(n);
  for (std::size_t i = 0; i < n; ++i)
    cells[i] = {cell_key(cell_of(scene.p_C[i], 0), cell_of(scene.p_C[i], 1), cell_of(scene.p_C[i], 2)),
                static_cast<std::uint32_t>(i)};
  std::sort(cells.begin(), cells.end());
  auto range_of = [&](std::int64_t key) {
    const auto lo = std::lower_bound(cells.begin(), cells.end(), std::make_pair(key, std::uint32_t{0}));
    auto hi = lo;
    while (hi != cells.end() && hi->first == key) ++hi;
    return std::make_pair(lo, hi);
  };
  const std::size_t acc_size = model.p_O.size() * static_cast<std::size_t>(NA);
  std::vector<std::uint16_t> acc(acc_size);
  for (std::size_t r = 0; r < n; r += static_cast<std::size_t>(std::max(1, reference_step))) {
    std::fill(acc.begin(), acc.end(), 0);
    const Eigen::Vector3f& pr = scene.p_C[r];
    const Eigen::Vector3f& nr = scene.n_C[r];
    const Eigen::Matrix3f R_gs = to_x(nr);
    std::uint16_t best = 0;
    std::size_t best_at = 0;
    const int cx = cell_of(pr, 0), cy = cell_of(pr, 1), cz = cell_of(pr, 2);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto [lo, hi] = range_of(cell_key(cx + dx, cy + dy, cz + dz));
          for (auto it = lo; it != hi; ++it) {
            const std::size_t i = it->second;
            if (i == r) continue;
            const Eigen::Vector3f d = scene.p_C[i] - pr;
            const float dist2 = d.squaredNorm();
            if (dist2 > reach2 || dist2 < 1e-12f) continue;
            const float dist = std::sqrt(dist2);
            const Eigen::Vector3f u = d / dist;
            const int db = static_cast<int>(dist * inv_step);
            if (db >= model.distance_bins) continue;
            const int a1 = cos_bin(nr.dot(u)), a2 = cos_bin(scene.n_C[i].dot(u)), a3 = cos_bin(nr.dot(scene.n_C[i]));
            if (coplanar(a1, a2, a3, A)) continue;
            const std::size_t k = static_cast<std::size_t>(((db * A + a1) * A + a2) * A + a3);
            const std::uint32_t e0 = model.begin[k], e1 = model.begin[k + 1];
            if (e0 == e1) continue;
            const Eigen::Vector3f q = R_gs * d;
            const int as = alpha_bin(fast_atan2(q.z(), q.y()), NA);
            for (std::uint32_t e = e0; e < e1; ++e) {
              const std::uint32_t entry = model.entries[e];
              int turn = as - static_cast<int>(entry & 255u);
              if (turn < 0) turn += NA;
              const std::size_t slot = static_cast<std::size_t>(entry >> 8) * NA + static_cast<std::size_t>(turn);
              const std::uint16_t v = ++acc[slot];
              if (v > best || (v == best && slot < best_at)) {
                best = v;
                best_at = slot;
              }
            }
          }
        }
    if (best < min_votes) continue;
    const std::size_t m = best_at / static_cast<std::size_t>(NA);
    const double turn = static_cast<double>(best_at % static_cast<std::size_t>(NA)) * 2.0 * M_PI / NA;
    const Eigen::Matrix3d R_CO = R_gs.cast<double>().transpose() *
                                 Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                 model.R_gO[m].cast<double>();
    PointPairPose pose;
    pose.X_CO.linear() = R_CO;
    pose.X_CO.translation() = pr.cast<double>() - R_CO * model.p_O[m].cast<double>();
    pose.votes = best;
    pose.reference = static_cast<int>(r);
    out.push_back(pose);
  }
  return out;
}

}  // namespace binpick::recognition
