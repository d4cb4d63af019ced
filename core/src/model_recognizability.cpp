// Recognizability of an object model: pairs of usable features classified by the degrees of freedom
// they fix, against the vote paths recognition has.
#include "binpick/core/model_recognizability.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

namespace binpick {
namespace {

struct Usable {
  FeatureType type;
  Eigen::Vector3d dir;    // plane normal or cylinder axis, unit
  Eigen::Vector3d point;  // a point on the plane or on the axis
};

// The vote paths of recognition and the pair classes each takes. Pair votes (the paper's, in
// recognition/src/voting.cpp) match two directions at least min_pair_angle from parallel; a new
// vote path (edges, point pairs, ...) adds the classes it poses here.
bool voted_by_recognition(const PairClass& c) { return !c.parallel; }

void add_position_rows(const Usable& f, Eigen::Matrix3d& M) {
  if (f.type == FeatureType::kPlane) {
    M += f.dir * f.dir.transpose();
  } else {
    M += Eigen::Matrix3d::Identity() - f.dir * f.dir.transpose();  // the two directions ⊥ the axis
  }
}

// Eigenvalues of the scatter of constraint rows: a direction is fixed when the rows hold at least
// as much of it as one row min_pair_angle away from it would (1 - cos).
int rank_of(const Eigen::Matrix3d& M, double min_pair_angle, Eigen::Vector3d* weakest = nullptr) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  const double floor = 1.0 - std::cos(min_pair_angle);
  int rank = 0;
  for (int i = 0; i < 3; ++i) rank += es.eigenvalues()(i) >= floor ? 1 : 0;
  if (weakest) *weakest = es.eigenvectors().col(0).normalized();
  return rank;
}

std::string direction_text(Eigen::Vector3d d) {
  int k = 0;
  d.cwiseAbs().maxCoeff(&k);
  if (d[k] < 0) d = -d;
  std::string s = "[";
  for (int i = 0; i < 3; ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", std::abs(d[i]) < 5e-4 ? 0.0 : d[i]);
    std::string t = buf;
    while (t.back() == '0') t.pop_back();
    if (t.back() == '.') t.pop_back();
    s += (i ? ", " : "") + t;
  }
  return s + "]";
}

std::string fixed_text(double v, const char* format) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

const char* type_name(FeatureType t) { return t == FeatureType::kPlane ? "plane" : "cylinder"; }

}  // namespace

std::string PairClass::name() const {
  // Parallel axes on one line leave the turn about it free; apart, they fix it: two classes.
  const bool coaxial = parallel && first == FeatureType::kCylinder && rotations == 2;
  return std::string(type_name(first)) + "-" + type_name(second) +
         (coaxial    ? ", coaxial"
          : parallel ? ", parallel"
                     : ", non-parallel");
}

Recognizability recognizability(const ObjectModel& model, const RecognizabilityParams& params) {
  Recognizability r;
  std::vector<Usable> usable;
  for (const auto& p : model.planes) {
    if (p.ignore) {
      ++r.ignored_features;
    } else if (p.area < params.min_area) {
      ++r.small_features;
    } else {
      ++r.usable_planes;
      usable.push_back({FeatureType::kPlane, p.normal_O.normalized(), p.offset * p.normal_O.normalized()});
    }
  }
  for (const auto& c : model.cylinders) {
    if (c.ignore) {
      ++r.ignored_features;
    } else if (c.area < params.min_area) {
      ++r.small_features;
    } else {
      ++r.usable_cylinders;
      usable.push_back({FeatureType::kCylinder, c.axis_O.normalized(), c.center_O});
    }
  }

  const double cos_parallel = std::cos(params.min_pair_angle);
  const Eigen::Vector3d revolution = model.continuous_symmetry_axis_O.norm() > 0
                                         ? Eigen::Vector3d(model.continuous_symmetry_axis_O.normalized())
                                         : Eigen::Vector3d::Zero();
  using Key = std::tuple<int, int, bool, int, int, bool>;
  std::map<Key, long long> counts;
  for (std::size_t i = 0; i < usable.size(); ++i)
    for (std::size_t j = i + 1; j < usable.size(); ++j) {
      const Usable* a = &usable[i];
      const Usable* b = &usable[j];
      if (a->type == FeatureType::kCylinder && b->type == FeatureType::kPlane) std::swap(a, b);
      const bool parallel = std::abs(a->dir.dot(b->dir)) >= cos_parallel;
      int rotations = parallel ? 2 : 3;
      if (parallel && a->type == FeatureType::kCylinder) {
        // Two parallel axes apart from each other fix the turn about them; coaxial ones do not.
        const Eigen::Vector3d d = b->point - a->point;
        if ((d - a->dir * a->dir.dot(d)).norm() > params.coaxial_distance) rotations = 3;
      }
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      add_position_rows(*a, M);
      add_position_rows(*b, M);
      const int translations = rank_of(M, params.min_pair_angle);
      const bool about_axis = rotations == 2 && revolution.norm() > 0 && std::abs(revolution.dot(a->dir)) >= cos_parallel;
      ++counts[Key{static_cast<int>(a->type), static_cast<int>(b->type), parallel, rotations, translations, about_axis}];
      ++r.pairs;
    }
  for (const auto& [key, n] : counts) {
    PairClass c;
    c.first = static_cast<FeatureType>(std::get<0>(key));
    c.second = static_cast<FeatureType>(std::get<1>(key));
    c.parallel = std::get<2>(key);
    c.rotations = std::get<3>(key);
    c.translations = std::get<4>(key);
    c.about_revolution_axis = std::get<5>(key);
    c.voted = voted_by_recognition(c);
    c.count = static_cast<int>(n);
    if (c.voted && c.fixes_orientation()) r.posing_pairs += n;
    r.pair_classes.push_back(c);
  }
  std::stable_sort(r.pair_classes.begin(), r.pair_classes.end(), [](const PairClass& a, const PairClass& b) {
    if (a.voted != b.voted) return a.voted;
    if (a.fixes_orientation() != b.fixes_orientation()) return a.fixes_orientation();
    return a.rotations + a.translations > b.rotations + b.translations;
  });

  Eigen::Matrix3d all = Eigen::Matrix3d::Zero();
  for (const auto& f : usable) add_position_rows(f, all);
  r.translations = usable.empty() ? 0 : rank_of(all, params.min_pair_angle, &r.free_direction_O);
  if (r.translations == 3) r.free_direction_O.setZero();

  const std::string usable_what = "planes and cylinders of at least " + fixed_text(params.min_area * 1e4, "%.1f cm²");
  const std::string head = model.name + ": cannot be posed by pair votes: ";
  const int k = static_cast<int>(usable.size());
  if (r.posing_pairs == 0) {
    if (k == 0) {
      r.warnings.push_back(head + "it has no usable feature (" + usable_what + ", not ignored)");
    } else if (k == 1) {
      r.warnings.push_back(head + "it has one usable feature (" + usable_what + ", not ignored) and a vote needs two");
    } else {
      bool all_parallel = true;
      for (const auto& f : usable) all_parallel &= std::abs(f.dir.dot(usable[0].dir)) >= cos_parallel;
      std::string w = head;
      if (all_parallel) {
        w += "its " + std::to_string(k) + " usable features (" + usable_what + ") are all parallel to " +
             direction_text(usable[0].dir) + ", and a vote needs two directions at least " +
             fixed_text(params.min_pair_angle * 180.0 / M_PI, "%.1f°") + " apart";
        if (revolution.norm() > 0 && std::abs(revolution.dot(usable[0].dir)) >= cos_parallel)
          w += " (the turn about it is the part's revolution symmetry, but pair votes skip parallel pairs)";
      } else {
        w += "no pair of its " + std::to_string(k) + " usable features (" + usable_what + ") is of a kind a vote path takes";
      }
      r.warnings.push_back(w);
    }
  } else if (r.translations < 3) {
    r.warnings.push_back(model.name + ": no usable feature fixes the position along " + direction_text(r.free_direction_O) +
                         ": pair votes leave it to the covering rectangles");
  }
  return r;
}

}  // namespace binpick
