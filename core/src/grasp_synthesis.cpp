// Grasp synthesis: probe lines into the mesh give antipodal contact pairs; the gripper's boxes
// are tested against the mesh for each approach; a lazy greedy suppression keeps the best.
#include "binpick/core/grasp_synthesis.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/mesh_bvh.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <queue>
#include <sstream>
#include <unordered_set>

namespace binpick {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Feature-centred grasps closer than this to a better one are the same grasp.
constexpr double kFeatureDuplicateDistance = 0.002;
constexpr double kFeatureDuplicateAngle = 5.0 * kPi / 180.0;
// At most this many entry and exit points per probe line are paired (4 intervals inside the part).
constexpr int kMaxCrossings = 4;

struct SurfacePoint {
  Eigen::Vector3d p;
  Eigen::Vector3d n;  // outward unit normal
};

struct Candidate {
  SurfacePoint a, b;  // a: where the line enters, b: where it leaves (n_b along the axis a → b)
  bool feature = false;
  double bound = 0.0;  // the score with a perfect contact term: an upper bound of the score
  int order = 0;       // generation order, for deterministic ties
};

// A grasp as the suppression compares it: its centre and its jaw axis (sign-free).
struct GraspKey {
  Eigen::Vector3d centre;
  Eigen::Vector3d axis;
};

std::string fmt(double v, const char* spec = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, spec, v);
  return buf;
}

void check_params(const GraspSynthesisParams& p, const GripperModel& g) {
  auto need = [](bool ok, const std::string& what) { require_input(ok, "grasp synthesis: " + what); };
  need(p.friction > 0 && p.friction <= 10, "friction must be in (0, 10], got " + fmt(p.friction));
  need(p.clearance >= 0 && p.clearance <= 1, "clearance must be in [0, 1] m, got " + fmt(p.clearance));
  need(p.min_width >= 0 && p.min_width <= 1, "min_width must be in [0, 1] m, got " + fmt(p.min_width));
  need(p.sample_spacing == 0 || (p.sample_spacing >= 1e-4 && p.sample_spacing <= 0.1),
       "sample_spacing must be 0 (automatic) or in [0.0001, 0.1] m, got " + fmt(p.sample_spacing));
  need(p.approach_samples >= 4 && p.approach_samples <= 360,
       "approach_samples must be in [4, 360], got " + std::to_string(p.approach_samples));
  need(p.contact_tolerance > 0 && p.contact_tolerance <= 0.01,
       "contact_tolerance must be in (0, 0.01] m, got " + fmt(p.contact_tolerance));
  need(p.suppression_distance >= 0 && p.suppression_distance <= 1,
       "suppression_distance must be in [0, 1] m, got " + fmt(p.suppression_distance));
  need(p.suppression_angle >= 0 && p.suppression_angle <= kPi / 2,
       "suppression_angle must be in [0, pi/2] rad, got " + fmt(p.suppression_angle));
  need(p.max_grasps >= 1 && p.max_grasps <= 1000, "max_grasps must be in [1, 1000], got " + std::to_string(p.max_grasps));
  need(g.max_opening > 0 && std::isfinite(g.max_opening), "gripper max_opening must be positive, got " + fmt(g.max_opening));
  need((g.finger_half_extents.array() > 0).all() && g.finger_half_extents.allFinite(),
       "gripper finger_half_extents must be positive");
  need((g.palm_half_extents.array() > 0).all() && g.palm_half_extents.allFinite(), "gripper palm_half_extents must be positive");
  need(g.finger_reach >= 0 && g.finger_reach < 2 * g.finger_half_extents.z(),
       "gripper finger_reach must be in [0, finger length), got " + fmt(g.finger_reach));
}

class Synthesizer {
 public:
  Synthesizer(const ObjectModel& model, const GripperModel& gripper, const GraspSynthesisParams& params)
      : model_(model), gripper_(gripper), params_(params), bvh_(model.mesh) {
    diameter_ = model.diameter > 0 ? model.diameter : model.mesh.diameter();
    cone_ = std::atan(params.friction);
    com_ = model.mesh.centroid();
    spacing_ = params.sample_spacing > 0 ? params.sample_spacing : std::clamp(diameter_ / 30.0, 2e-3, 5e-3);
    suppress_distance_ = params.suppression_distance > 0 ? params.suppression_distance : 2.0 * gripper.finger_half_extents.x();
    symmetries_ = model.symmetries;
    if (symmetries_.empty()) symmetries_.push_back(Eigen::Matrix3d::Identity());
    if (model.continuous_symmetry_axis_O.squaredNorm() > 0) {
      axis_ = model.continuous_symmetry_axis_O.normalized();
      continuous_ = true;
    }
  }

  GraspSynthesis run() {
    const auto start = std::chrono::steady_clock::now();
    GraspSynthesis out;
    std::vector<Candidate> features, samples;
    collect(features, samples, out.stats);

    // Feature-centred grasps first: they suppress surface samples but only their own duplicates.
    std::vector<std::pair<GraspPoint, int>> kept;  // grasp, generation order
    std::vector<std::vector<GraspKey>> kept_images;
    {
      std::vector<std::pair<GraspPoint, int>> valid;
      for (const Candidate& c : features)
        if (auto g = clear_grasp(c, out.stats)) {
          g->quality = quality(c);
          valid.emplace_back(*g, c.order);
        }
      std::stable_sort(valid.begin(), valid.end(),
                       [](const auto& x, const auto& y) { return x.first.quality->score > y.first.quality->score; });
      for (auto& [g, order] : valid) {
        if (suppressed(key(g.contact_a_O, g.contact_b_O), kept_images, kFeatureDuplicateDistance, kFeatureDuplicateAngle))
          continue;
        kept_images.push_back(images(g.contact_a_O, g.contact_b_O));
        kept.emplace_back(g, order);
      }
    }
    const std::size_t feature_count = kept.size();

    // Greedy suppression over the samples, lazily: the queue holds an upper bound of each score
    // (a perfect contact term) until the candidate reaches the top, then its score; a candidate
    // on top with its score beats every other left, so it is kept when nothing kept suppresses
    // it and the gripper clears the part. Only those are tested for clearance, the costly part.
    struct Entry {
      double key;
      bool exact;
      int index;
    };
    const auto worse = [&](const Entry& x, const Entry& y) {
      if (x.key != y.key) return x.key < y.key;
      return samples[static_cast<std::size_t>(x.index)].order > samples[static_cast<std::size_t>(y.index)].order;
    };
    std::priority_queue<Entry, std::vector<Entry>, decltype(worse)> queue(worse);
    for (std::size_t i = 0; i < samples.size(); ++i) queue.push({samples[i].bound, false, static_cast<int>(i)});
    std::vector<GraspQuality> scored(samples.size());
    int sampled_kept = 0;
    while (!queue.empty() && sampled_kept < params_.max_grasps) {
      const Entry e = queue.top();
      queue.pop();
      const Candidate& c = samples[static_cast<std::size_t>(e.index)];
      if (suppressed(key(c.a.p, c.b.p), kept_images, suppress_distance_, params_.suppression_angle)) continue;
      if (!e.exact) {
        scored[static_cast<std::size_t>(e.index)] = quality(c);
        queue.push({scored[static_cast<std::size_t>(e.index)].score, true, e.index});
        continue;
      }
      std::optional<GraspPoint> g = clear_grasp(c, out.stats);
      if (!g) continue;
      g->quality = scored[static_cast<std::size_t>(e.index)];
      kept_images.push_back(images(g->contact_a_O, g->contact_b_O));
      kept.emplace_back(*g, c.order);
      ++sampled_kept;
    }

    // Best first; ties keep feature-centred grasps first, then generation order.
    std::vector<std::size_t> rank(kept.size());
    for (std::size_t i = 0; i < rank.size(); ++i) rank[i] = i;
    std::stable_sort(rank.begin(), rank.end(), [&](std::size_t x, std::size_t y) {
      const double sx = kept[x].first.quality->score, sy = kept[y].first.quality->score;
      if (sx != sy) return sx > sy;
      if ((x < feature_count) != (y < feature_count)) return x < feature_count;
      return kept[x].second < kept[y].second;
    });
    for (std::size_t i = 0; i < rank.size() && static_cast<int>(i) < params_.max_grasps; ++i)
      out.grasps.push_back(kept[rank[i]].first);

    out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (out.grasps.empty()) out.warning = no_grasp_warning(out.stats);
    return out;
  }

 private:
  // ---- candidates ----

  void collect(std::vector<Candidate>& features, std::vector<Candidate>& samples, GraspSynthesisStats& stats) {
    std::unordered_set<std::uint64_t> seen;  // exact duplicates (the same pair found from both sides)
    int order = 0;
    const auto add = [&](const Eigen::Vector3d& through, const Eigen::Vector3d& dir, bool feature) {
      for (Candidate c : probe(through, dir)) {
        if (!antipodal(c, stats)) continue;
        const Eigen::Vector3d centre = 0.5 * (c.a.p + c.b.p);
        Eigen::Vector3d axis = (c.b.p - c.a.p).normalized();
        if (axis.x() < 0 || (axis.x() == 0 && (axis.y() < 0 || (axis.y() == 0 && axis.z() < 0)))) axis = -axis;
        const auto q = [](double v, double step) { return static_cast<std::uint64_t>(std::llround(v / step) & 0x3ff); };
        // 10 bits per coordinate: centres 0.1 mm apart (mod 10 cm), axes 0.01 apart; a rare
        // collision of far-apart grasps only drops a near-copy of one of them.
        const std::uint64_t hash = q(centre.x(), 1e-4) | q(centre.y(), 1e-4) << 10 | q(centre.z(), 1e-4) << 20 |
                                   q(axis.x(), 0.01) << 30 | q(axis.y(), 0.01) << 40 | q(axis.z(), 0.01) << 50 |
                                   static_cast<std::uint64_t>(feature) << 60;
        if (!seen.insert(hash).second) continue;
        c.feature = feature;
        c.order = order++;
        (feature ? features : samples).push_back(c);
      }
    };
    for (const PlanarFeature& plane : model_.planes) {
      ++stats.feature_centres;
      add(plane.centroid_O, -plane.normal_O, true);
    }
    for (const CylindricalFeature& cyl : model_.cylinders) {
      ++stats.feature_centres;
      add(cyl.center_O, cyl.axis_O, true);
    }
    for (const SurfacePoint& s : surface_samples()) {
      ++stats.surface_samples;
      add(s.p, -s.n, false);
    }
  }

  // One point per (spacing cell, dominant normal direction), from a lattice on every triangle:
  // deterministic, even in area, and bounded on finely tessellated meshes.
  std::vector<SurfacePoint> surface_samples() const {
    const TriangleMesh& m = model_.mesh;
    const Eigen::Vector3d origin = m.bounding_box().min;
    std::unordered_set<std::uint64_t> cells;
    std::vector<SurfacePoint> out;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const Eigen::Vector3d n = m.face_normal(t);
      if (n.squaredNorm() == 0) continue;
      int dominant = 0;
      n.cwiseAbs().maxCoeff(&dominant);
      const std::uint64_t bucket = static_cast<std::uint64_t>(2 * dominant + (n[dominant] < 0 ? 1 : 0));
      const Eigen::Vector3d& v0 = m.vertices[m.triangles[t][0]];
      const Eigen::Vector3d e1 = m.vertices[m.triangles[t][1]] - v0, e2 = m.vertices[m.triangles[t][2]] - v0;
      const double longest = std::max({e1.norm(), e2.norm(), (e2 - e1).norm()});
      const int k = std::max(1, static_cast<int>(std::ceil(longest / spacing_)));
      const auto emit = [&](double alpha, double beta) {
        const Eigen::Vector3d p = v0 + alpha * e1 + beta * e2;
        const Eigen::Vector3d cell = ((p - origin) / spacing_).array().floor();
        const std::uint64_t key = static_cast<std::uint64_t>(cell.x()) | static_cast<std::uint64_t>(cell.y()) << 20 |
                                  static_cast<std::uint64_t>(cell.z()) << 40 | bucket << 60;
        if (cells.insert(key).second) out.push_back({p, n});
      };
      // Centroids of the k² congruent sub-triangles.
      for (int i = 0; i < k; ++i)
        for (int j = 0; i + j < k; ++j) {
          emit((i + 1.0 / 3) / k, (j + 1.0 / 3) / k);
          if (i + j + 2 <= k) emit((i + 2.0 / 3) / k, (j + 2.0 / 3) / k);
        }
    }
    return out;
  }

  // The points where the line through `through` along `dir` crosses the surface, in order, as
  // (point, outward normal, entering?). Coincident crossings (an edge shared by two triangles)
  // count once.
  struct Crossing {
    SurfacePoint s;
    double t;
    bool entering;
  };
  std::vector<Crossing> crossings(const Eigen::Vector3d& through, const Eigen::Vector3d& dir) const {
    const double reach = 2.0 * diameter_;
    const Eigen::Vector3d origin = through - reach * dir;
    std::vector<RayHit> hits;
    bvh_.ray_hits(origin, dir, 0.0, 2.0 * reach, hits);
    std::vector<Crossing> out;
    for (const RayHit& h : hits) {
      const Eigen::Vector3d n = bvh_.mesh().face_normal(static_cast<std::size_t>(h.triangle));
      const double facing = n.dot(dir);
      if (std::abs(facing) < 1e-9) continue;  // the line runs in the triangle's plane
      const bool entering = facing < 0;
      if (!out.empty() && out.back().entering == entering && h.t - out.back().t < 1e-9) continue;
      out.push_back({{origin + h.t * dir, n}, h.t, entering});
    }
    return out;
  }

  std::vector<Candidate> probe(const Eigen::Vector3d& through, const Eigen::Vector3d& dir) const {
    const std::vector<Crossing> cs = crossings(through, dir);
    std::vector<Candidate> out;
    int entries = 0;
    for (std::size_t i = 0; i < cs.size() && entries < kMaxCrossings; ++i) {
      if (!cs[i].entering) continue;
      ++entries;
      int exits = 0;
      for (std::size_t j = i + 1; j < cs.size() && exits < kMaxCrossings; ++j) {
        if (cs[j].entering) continue;
        ++exits;
        Candidate c;
        c.a = cs[i].s;
        c.b = cs[j].s;
        out.push_back(c);
      }
    }
    return out;
  }

  // Angles of the two normals from the axis a → b (each normal should point away from the other contact).
  static std::pair<double, double> normal_angles(const SurfacePoint& a, const SurfacePoint& b) {
    const Eigen::Vector3d u = (b.p - a.p).normalized();
    return {std::acos(std::clamp(-a.n.dot(u), -1.0, 1.0)), std::acos(std::clamp(b.n.dot(u), -1.0, 1.0))};
  }

  // Turns the axis to the bisector of the opposed normals and finds the contacts on it again; keeps
  // the pair when both normals then lie in the friction cone. Sets the bound.
  bool antipodal(Candidate& c, GraspSynthesisStats& stats) const {
    if ((c.b.p - c.a.p).norm() < std::max(params_.min_width, 1e-9)) return false;
    const Eigen::Vector3d u = (c.b.p - c.a.p).normalized();
    const Eigen::Vector3d bisector = c.b.n - c.a.n;
    if (bisector.norm() > 1e-9 && bisector.normalized().dot(u) < std::cos(1e-7)) {
      const Eigen::Vector3d v = bisector.normalized();
      const Eigen::Vector3d mid = 0.5 * (c.a.p + c.b.p);
      const std::vector<Crossing> cs = crossings(mid, v);
      const double t_mid = 2.0 * diameter_;
      // The crossings just before and after the midpoint, if they bound the part there.
      for (std::size_t k = 0; k + 1 < cs.size(); ++k) {
        if (cs[k].t <= t_mid && cs[k + 1].t > t_mid) {
          if (cs[k].entering && !cs[k + 1].entering) {
            Candidate r = c;
            r.a = cs[k].s;
            r.b = cs[k + 1].s;
            const auto [ra, rb] = normal_angles(r.a, r.b);
            const auto [oa, ob] = normal_angles(c.a, c.b);
            if (std::max(ra, rb) < std::max(oa, ob) && (r.b.p - r.a.p).norm() >= params_.min_width) c = r;
          }
          break;
        }
      }
    }
    const auto [angle_a, angle_b] = normal_angles(c.a, c.b);
    if (std::max(angle_a, angle_b) > cone_) return false;
    const double width = (c.b.p - c.a.p).norm();
    ++stats.antipodal;
    stats.narrowest = stats.antipodal == 1 ? width : std::min(stats.narrowest, width);
    if (width + params_.clearance > gripper_.max_opening) return false;
    ++stats.within_opening;
    // Material on the axis just beyond a contact blocks that finger's closing from every
    // approach: two short rays settle what the box tests of every direction would.
    const Eigen::Vector3d u_ab = (c.b.p - c.a.p) / width;
    const double beyond = 0.5 * params_.clearance + 2.0 * gripper_.finger_half_extents.y();
    std::vector<RayHit> hits;
    bvh_.ray_hits(c.b.p + params_.contact_tolerance * u_ab, u_ab, 0.0, beyond, hits);
    if (!hits.empty()) return false;
    bvh_.ray_hits(c.a.p - params_.contact_tolerance * u_ab, -u_ab, 0.0, beyond, hits);
    if (!hits.empty()) return false;
    c.bound = (com_term(c.a.p, c.b.p) + 1.0 + (cone_ - std::max(angle_a, angle_b)) / cone_) / 3.0;
    return true;
  }

  double com_offset(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    const Eigen::Vector3d u = (b - a).normalized();
    const Eigen::Vector3d r = com_ - 0.5 * (a + b);
    return (r - r.dot(u) * u).norm();
  }
  double com_term(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    return std::max(0.0, 1.0 - com_offset(a, b) / (0.5 * diameter_));
  }

  // ---- one candidate: score, then clearance for each approach ----

  GraspQuality quality(const Candidate& c) const {
    const Eigen::Vector3d u = (c.b.p - c.a.p).normalized();
    const Eigen::Vector3d e0 = any_orthogonal(u), e1 = u.cross(e0);
    GraspQuality q;
    q.com_offset = com_offset(c.a.p, c.b.p);
    q.contact = std::min(contact_share(c.a.p, -u, e0, e1), contact_share(c.b.p, u, e0, e1));
    const auto [angle_a, angle_b] = normal_angles(c.a, c.b);
    q.cone_margin = cone_ - std::max(angle_a, angle_b);
    q.score = (com_term(c.a.p, c.b.p) + q.contact + q.cone_margin / cone_) / 3.0;
    return q;
  }

  // The grasp (without its quality) when some approach clears the part, with the largest run of
  // clear approach directions.
  std::optional<GraspPoint> clear_grasp(const Candidate& c, GraspSynthesisStats& stats) const {
    ++stats.evaluated;
    const double width = (c.b.p - c.a.p).norm();
    const double opening = width + params_.clearance;
    const Eigen::Vector3d u = (c.b.p - c.a.p) / width;
    const Eigen::Vector3d centre = 0.5 * (c.a.p + c.b.p);
    const Eigen::Vector3d e0 = any_orthogonal(u), e1 = u.cross(e0);
    const int n = params_.approach_samples;
    std::vector<bool> clear(static_cast<std::size_t>(n));
    int clear_count = 0;
    for (int k = 0; k < n; ++k) {
      const double phi = 2.0 * kPi * k / n;
      const Eigen::Vector3d z = std::cos(phi) * e0 + std::sin(phi) * e1;
      clear[static_cast<std::size_t>(k)] = gripper_clears(centre, u, z, width, opening);
      clear_count += clear[static_cast<std::size_t>(k)] ? 1 : 0;
    }
    if (clear_count == 0) return std::nullopt;
    ++stats.clear;

    GraspPoint g;
    g.contact_a_O = c.a.p;
    g.contact_b_O = c.b.p;
    g.jaw_opening = opening;
    if (clear_count < n) {
      // The longest run of clear directions (cyclic); the first of equal runs.
      int best_start = 0, best_length = 0;
      for (int s = 0; s < n; ++s) {
        if (!clear[static_cast<std::size_t>(s)] || clear[static_cast<std::size_t>((s + n - 1) % n)]) continue;
        int length = 0;
        while (length < n && clear[static_cast<std::size_t>((s + length) % n)]) ++length;
        if (length > best_length) {
          best_length = length;
          best_start = s;
        }
      }
      const double step = 2.0 * kPi / n;
      const double phi = (best_start + 0.5 * (best_length - 1)) * step;
      g.approach_O = std::cos(phi) * e0 + std::sin(phi) * e1;
      g.approach_range = 0.5 * (best_length - 1) * step;
    }
    return g;
  }

  // Fingers and palm at the grasp with approach z (the gripper frame: y = jaw axis u, z = approach).
  bool gripper_clears(const Eigen::Vector3d& centre, const Eigen::Vector3d& u, const Eigen::Vector3d& z, double width,
                      double opening) const {
    Eigen::Matrix3d R;
    R.col(0) = u.cross(z);
    R.col(1) = u;
    R.col(2) = z;
    const auto box = [&](double x_half, double y0, double y1, double z0, double z1) {
      OrientedBox b;
      b.half_extents = Eigen::Vector3d(x_half, 0.5 * std::abs(y1 - y0), 0.5 * (z1 - z0));
      b.X_AB.linear() = R;
      b.X_AB.translation() = centre + R * Eigen::Vector3d(0, 0.5 * (y0 + y1), 0.5 * (z0 + z1));
      return b;
    };
    const Eigen::Vector3d& f = gripper_.finger_half_extents;
    const Eigen::Vector3d& p = gripper_.palm_half_extents;
    const double tip = gripper_.finger_reach;
    const double finger_top = tip - 2.0 * f.z();
    const double sweep = diameter_;  // from here on along the approach the gripper is clear of the part
    const double inner = 0.5 * width + params_.contact_tolerance, open = 0.5 * opening, outer = open + 2.0 * f.y();
    for (const double s : {-1.0, 1.0}) {
      // Closing: from the open position to just short of the contact.
      if (bvh_.intersects(box(f.x(), s * inner, s * outer, finger_top, tip))) return false;
    }
    if (bvh_.intersects(box(p.x(), -p.y(), p.y(), finger_top - 2.0 * p.z() - sweep, finger_top))) return false;
    for (const double s : {-1.0, 1.0}) {
      // The open finger on its way down to the grasp.
      if (bvh_.intersects(box(f.x(), s * open, s * outer, finger_top - sweep, finger_top))) return false;
    }
    return true;
  }

  // Share of the disc of radius finger_half_extents.x about `contact` (in the plane normal to
  // `outward`) where the surface lies within contact_tolerance of that plane, on a 9 x 9 grid.
  // Each triangle near the patch marks the grid points it passes within the tolerance (what a
  // short ray through each point would find, without casting one per point and triangle).
  double contact_share(const Eigen::Vector3d& contact, const Eigen::Vector3d& outward, const Eigen::Vector3d& e0,
                       const Eigen::Vector3d& e1) const {
    constexpr int kGrid = 9;
    const double r = gripper_.finger_half_extents.x();
    const double tol = params_.contact_tolerance;
    const double h = 2.0 * r / (kGrid - 1);
    OrientedBox slab;
    slab.X_AB.linear().col(0) = e0;
    slab.X_AB.linear().col(1) = e1;
    slab.X_AB.linear().col(2) = outward;
    slab.X_AB.translation() = contact;
    slab.half_extents = Eigen::Vector3d(r * (1 + 1e-6), r * (1 + 1e-6), 1.5 * tol);
    std::vector<int> near;
    bvh_.triangles_in(slab, near);
    bool touching[kGrid][kGrid] = {};
    const TriangleMesh& m = bvh_.mesh();
    for (const int t : near) {
      Eigen::Vector3d q[3];  // (along e0, along e1, along outward) from the contact
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d d = m.vertices[m.triangles[static_cast<std::size_t>(t)][k]] - contact;
        q[k] = Eigen::Vector3d(d.dot(e0), d.dot(e1), d.dot(outward));
      }
      const double det = (q[1].x() - q[0].x()) * (q[2].y() - q[0].y()) - (q[2].x() - q[0].x()) * (q[1].y() - q[0].y());
      if (std::abs(det) < 1e-18) continue;  // seen edge-on: no point of it faces the pad
      const double x_lo = std::min({q[0].x(), q[1].x(), q[2].x()}), x_hi = std::max({q[0].x(), q[1].x(), q[2].x()});
      const double y_lo = std::min({q[0].y(), q[1].y(), q[2].y()}), y_hi = std::max({q[0].y(), q[1].y(), q[2].y()});
      const int i0 = std::max(0, static_cast<int>(std::ceil((x_lo + r) / h - 1e-9)));
      const int i1 = std::min(kGrid - 1, static_cast<int>(std::floor((x_hi + r) / h + 1e-9)));
      const int j0 = std::max(0, static_cast<int>(std::ceil((y_lo + r) / h - 1e-9)));
      const int j1 = std::min(kGrid - 1, static_cast<int>(std::floor((y_hi + r) / h + 1e-9)));
      for (int i = i0; i <= i1; ++i)
        for (int j = j0; j <= j1; ++j) {
          if (touching[i][j]) continue;
          const double x = i * h - r, y = j * h - r;
          // Barycentric coordinates of (x, y) in the projected triangle.
          const double b1 = ((x - q[0].x()) * (q[2].y() - q[0].y()) - (q[2].x() - q[0].x()) * (y - q[0].y())) / det;
          const double b2 = ((q[1].x() - q[0].x()) * (y - q[0].y()) - (x - q[0].x()) * (q[1].y() - q[0].y())) / det;
          if (b1 < -1e-12 || b2 < -1e-12 || b1 + b2 > 1 + 1e-12) continue;
          const double z = q[0].z() + b1 * (q[1].z() - q[0].z()) + b2 * (q[2].z() - q[0].z());
          if (std::abs(z) < tol) touching[i][j] = true;
        }
    }
    int inside = 0, count = 0;
    for (int i = 0; i < kGrid; ++i)
      for (int j = 0; j < kGrid; ++j) {
        const double x = i * h - r, y = j * h - r;
        if (x * x + y * y > r * r * (1 + 1e-9)) continue;
        ++inside;
        count += touching[i][j] ? 1 : 0;
      }
    return inside > 0 ? static_cast<double>(count) / inside : 0.0;
  }

  // ---- symmetry-aware suppression ----

  static GraspKey key(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return {0.5 * (a + b), (b - a).normalized()}; }

  // The grasp's images under the discrete symmetries (rotations about symmetry_center_O).
  std::vector<GraspKey> images(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    const Eigen::Vector3d& c = model_.symmetry_center_O;
    std::vector<GraspKey> out;
    for (const Eigen::Matrix3d& R : symmetries_) out.push_back(key(R * (a - c) + c, R * (b - c) + c));
    return out;
  }

  // Whether `g`, or g turned about the revolution axis, is within `distance` and `angle` of one
  // of the kept grasps' images. The turns tried bring g's centre, or its jaw axis, onto the
  // other's half-plane about the axis: the turns that can make the two match.
  bool suppressed(const GraspKey& g, const std::vector<std::vector<GraspKey>>& kept, double distance, double angle) const {
    const double cos_angle = std::cos(angle);
    const auto close = [&](const GraspKey& x, const GraspKey& y) {
      return (x.centre - y.centre).norm() <= distance && std::abs(x.axis.dot(y.axis)) >= cos_angle;
    };
    const Eigen::Vector3d& c = model_.symmetry_center_O;
    const auto in_plane = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(v - v.dot(axis_) * axis_); };
    // Signed angle about the axis from p to q (both normal to it).
    const auto turn = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
      return std::atan2(axis_.dot(p.cross(q)), p.dot(q));
    };
    for (const auto& imgs : kept)
      for (const GraspKey& k : imgs) {
        if (close(g, k)) return true;
        if (!continuous_) continue;
        std::vector<double> turns;
        const Eigen::Vector3d rg = in_plane(g.centre - c), rk = in_plane(k.centre - c);
        if (rg.norm() > 1e-9 && rk.norm() > 1e-9) turns.push_back(turn(rg, rk));
        const Eigen::Vector3d ug = in_plane(g.axis), uk = in_plane(k.axis);
        if (ug.norm() > 1e-9 && uk.norm() > 1e-9) {
          turns.push_back(turn(ug, uk));
          turns.push_back(turn(ug, -uk));  // the jaw axis has no sign
        }
        for (const double t : turns) {
          const Eigen::Matrix3d R = Eigen::AngleAxisd(t, axis_).toRotationMatrix();
          if (close({R * (g.centre - c) + c, R * g.axis}, k)) return true;
        }
      }
    return false;
  }

  std::string no_grasp_warning(const GraspSynthesisStats& s) const {
    const std::string head = model_.name + ": no grasp synthesized: ";
    if (s.antipodal == 0)
      return head + "no two surface points face each other within the friction cone (friction " + fmt(params_.friction) +
             ", cone " + fmt(cone_ * 180.0 / kPi, "%.1f") + " deg)";
    if (s.within_opening == 0)
      return head + "the part is too wide for the jaws: its narrowest antipodal contact pair is " +
             fmt(1e3 * s.narrowest, "%.1f") + " mm apart, which with the clearance of " + fmt(1e3 * params_.clearance, "%.1f") +
             " mm needs an opening of " + fmt(1e3 * (s.narrowest + params_.clearance), "%.1f") + " mm; the gripper opens to " +
             fmt(1e3 * gripper_.max_opening, "%.1f") + " mm";
    return head + "none of the " + std::to_string(s.within_opening) +
           " contact pairs that fit the jaws has an approach on which the fingers and palm clear the part";
  }

  const ObjectModel& model_;
  const GripperModel& gripper_;
  const GraspSynthesisParams& params_;
  MeshBvh bvh_;
  double diameter_ = 0.0;
  double cone_ = 0.0;
  Eigen::Vector3d com_ = Eigen::Vector3d::Zero();
  double spacing_ = 0.0;
  double suppress_distance_ = 0.0;
  std::vector<Eigen::Matrix3d> symmetries_;
  bool continuous_ = false;
  Eigen::Vector3d axis_ = Eigen::Vector3d::Zero();  // the revolution axis (through symmetry_center_O)
};

std::string vec_mm(const Eigen::Vector3d& v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "[%6.1f %6.1f %6.1f]", 1e3 * v.x(), 1e3 * v.y(), 1e3 * v.z());
  return buf;
}

}  // namespace

GraspSynthesis synthesize_grasps(const ObjectModel& model, const GripperModel& gripper, const GraspSynthesisParams& params) {
  check_params(params, gripper);
  require_input(!model.mesh.empty(), model.name + ": grasp synthesis needs a mesh with triangles");
  return Synthesizer(model, gripper, params).run();
}

std::string describe_grasps(const std::vector<GraspPoint>& grasps, int rows) {
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "  %-4s %5s  %8s  %-22s  %-19s  %-34s  %6s  %7s  %s\n", "#", "score", "width mm", "centre mm",
                "jaw axis", "approach", "com mm", "contact", "cone margin");
  os << line;
  for (std::size_t i = 0; i < grasps.size() && static_cast<int>(i) < rows; ++i) {
    const GraspPoint& g = grasps[i];
    const Eigen::Vector3d axis = g.jaw_axis_O();
    std::string approach = "any";
    if (g.approach_O.norm() > 0)
      approach = "+-" + fmt(g.approach_range * 180.0 / kPi, "%.0f") + " deg about [" + fmt(g.approach_O.x(), "%.2f") + " " +
                 fmt(g.approach_O.y(), "%.2f") + " " + fmt(g.approach_O.z(), "%.2f") + "]";
    if (g.quality) {
      std::snprintf(line, sizeof line, "  g%-3zu %5.3f  %8.1f  %s  [%5.2f %5.2f %5.2f]  %-34s  %6.1f  %7.2f  %5.1f deg\n", i,
                    g.quality->score, 1e3 * (g.contact_b_O - g.contact_a_O).norm(), vec_mm(g.center_O()).c_str(), axis.x(),
                    axis.y(), axis.z(), approach.c_str(), 1e3 * g.quality->com_offset, g.quality->contact,
                    g.quality->cone_margin * 180.0 / kPi);
    } else {
      std::snprintf(line, sizeof line, "  g%-3zu   -    %8.1f  %s  [%5.2f %5.2f %5.2f]  %-34s  (hand-written)\n", i,
                    1e3 * (g.contact_b_O - g.contact_a_O).norm(), vec_mm(g.center_O()).c_str(), axis.x(), axis.y(), axis.z(),
                    approach.c_str());
    }
    os << line;
  }
  if (static_cast<int>(grasps.size()) > rows) os << "  ... " << grasps.size() - static_cast<std::size_t>(rows) << " more\n";
  return os.str();
}

std::string describe_grasp_search(const GraspSynthesis& result, const GripperModel& gripper, const GraspSynthesisParams& params) {
  const GraspSynthesisStats& s = result.stats;
  std::ostringstream os;
  os << "grasps: " << result.grasps.size() << " synthesized for jaws opening to " << fmt(1e3 * gripper.max_opening, "%.0f")
     << " mm (friction " << fmt(params.friction) << ", clearance " << fmt(1e3 * params.clearance, "%.1f")
     << " mm): " << s.surface_samples << " surface samples and " << s.feature_centres << " feature centres probed, "
     << s.antipodal << " antipodal pairs, " << s.within_opening << " fit the jaws, " << s.evaluated << " evaluated, " << s.clear
     << " clear of the part (" << fmt(s.seconds, "%.2f") << " s)\n";
  return os.str();
}

}  // namespace binpick
