// Depth verification: surface samples spread by area, support of a pose against a ray-cast image
// (true pose confirmed, a shifted one seen through), and recognize() keeping one detection per
// object when the image is used to rank and suppress hypotheses.
#include "../../recognition/src/verify.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"
#include "../../recognition/src/search_samples.hpp"

#include "../../recognition/src/simd_level.hpp"
#include "../../recognition/src/verify_detail.hpp"
#include "test_paths.hpp"
#include "test_features_raycast.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

namespace binpick::recognition {
namespace {

// The plain form of depth_support() (std::lround, a branch per test), which the optimized one
// must reproduce count for count and pixel for pixel.
DepthSupport reference_support(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth,
                               const CameraIntrinsics& K, double inlier_tol, double through_margin) {
  DepthSupport d;
  const Eigen::Matrix3d R = X_CO.linear();
  const Eigen::Vector3d t = X_CO.translation();
  for (std::size_t i = 0; i < samples.p_O.size(); ++i) {
    const Eigen::Vector3d p = R * samples.p_O[i] + t;
    if (p.z() <= 1e-3 || (R * samples.n_O[i]).dot(p) >= 0.0) continue;
    const double uf = K.fx * p.x() / p.z() + K.cx, vf = K.fy * p.y() / p.z() + K.cy;
    const int u = static_cast<int>(std::lround(uf)), v = static_cast<int>(std::lround(vf));
    if (u < 0 || v < 0 || u >= depth.width || v >= depth.height) continue;
    ++d.facing;
    const float z = depth.at(u, v);
    if (!std::isfinite(z)) continue;
    ++d.measured;
    const double dz = static_cast<double>(z) - p.z();
    if (std::abs(dz) <= inlier_tol) {
      ++d.inliers;
      d.inlier_pixels.push_back(v * depth.width + u);
    } else if (dz > through_margin) {
      bool beyond = true;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= depth.width || vv >= depth.height) continue;
          const float zz = depth.at(uu, vv);
          if (std::isfinite(zz) && static_cast<double>(zz) <= p.z() + through_margin) beyond = false;
        }
      if (beyond) ++d.through;
    }
  }
  return d;
}

TEST(SampleSurface, CountFollowsAreaAndNormalsPointOutward) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  const double area = 8.0 * (half.x() * half.y() + half.y() * half.z() + half.x() * half.z());
  const SurfaceSamples s = sample_surface(box, 0.004);
  ASSERT_EQ(s.p_O.size(), s.n_O.size());
  EXPECT_NEAR(static_cast<double>(s.p_O.size()), area / (0.004 * 0.004), 2.0);
  for (std::size_t i = 0; i < s.p_O.size(); ++i) {
    EXPECT_GT(s.p_O[i].dot(s.n_O[i]), 0.0);  // outward, the box is centred at its origin
    EXPECT_LE((s.p_O[i].cwiseAbs() - half).maxCoeff(), 1e-9);
  }
  EXPECT_THROW(sample_surface(box, 0.0), InputError);
}

TEST(DepthSupport, TruePoseIsConfirmedAndAShiftedOneIsSeenThrough) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.6);
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({R, Eigen::Vector3d(0.0, 0.0, 0.95), half});
  const CameraIntrinsics K;
  const DepthImage depth = test::render(scene, K);
  const SurfaceSamples s = sample_surface(box, 0.004);
  const DepthSupport truth = depth_support(s, testing::make_pose(R, {0.0, 0.0, 0.95}), depth, K, 0.004, 0.005, true);
  EXPECT_GT(truth.facing, 100);
  EXPECT_GT(truth.inliers, 0.95 * truth.measured);
  EXPECT_LT(truth.through_fraction(), 0.02);  // a few silhouette pixels round onto the floor
  EXPECT_EQ(truth.inlier_pixels.size(), static_cast<std::size_t>(truth.inliers));
  // 3 cm nearer the camera: the image sees the box's surface behind every sample.
  const DepthSupport near = depth_support(s, testing::make_pose(R, {0.0, 0.0, 0.92}), depth, K, 0.004, 0.005);
  EXPECT_EQ(near.inliers, 0);
  EXPECT_GT(near.through_fraction(), 0.9);
  // A sample hidden behind something nearer is neither confirmed nor contradicted.
  const DepthSupport behind = depth_support(s, testing::make_pose(R, {0.0, 0.0, 0.99}), depth, K, 0.004, 0.005);
  EXPECT_EQ(behind.through, 0);
}

// Bitwise equal doubles (0.0 and -0.0 differ; no NaN arises from these finite inputs).
bool verify_same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// group_samples() as first written (a root per sample), which the faster one must reproduce bit for
// bit: the same runs and bounds.
std::vector<SampleGroup> plain_groups(const SurfaceSamples& s) {
  std::vector<SampleGroup> out;
  const std::size_t count = s.p_O.size();
  for (std::size_t b = 0; b < count;) {
    std::size_t e = b + 1;
    while (e < count && e - b < 64 && s.n_O[e].dot(s.n_O[b]) >= 0.969 && (s.p_O[e] - s.p_O[b]).norm() <= 0.04) ++e;
    SampleGroup g;
    g.begin = static_cast<std::uint32_t>(b);
    g.end = static_cast<std::uint32_t>(e);
    Eigen::Vector3d lo = s.p_O[b], hi = s.p_O[b], n = Eigen::Vector3d::Zero();
    for (std::size_t i = b; i < e; ++i) {
      lo = lo.cwiseMin(s.p_O[i]);
      hi = hi.cwiseMax(s.p_O[i]);
      n += s.n_O[i];
    }
    g.centre_O = 0.5 * (lo + hi);
    g.centre_norm = g.centre_O.norm();
    g.normal_O = n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d(s.n_O[b].normalized());
    for (std::size_t i = b; i < e; ++i) {
      g.radius = std::max(g.radius, (s.p_O[i] - g.centre_O).norm());
      g.cone = std::max(g.cone, (s.n_O[i] - g.normal_O).norm());
    }
    out.push_back(g);
    b = e;
  }
  return out;
}

TEST(GroupSamples, RunsAndBoundsAreThoseOfThePlainForm) {
  const ObjectModel casting = load_model(std::filesystem::path(BINPICK_SOURCE_DIR) / "models" / "casting" / "casting.yaml");
  std::vector<SurfaceSamples> sets = {sample_surface(casting, 0.004), sample_surface(casting, 0.008)};
  // Points a random walk apart, many of them at about 4 cm from a run's first: both sides of the limit.
  Rng rng(53);
  SurfaceSamples walk;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d step(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    p = i % 5 == 0 ? Eigen::Vector3d(walk.p_O.empty() ? p : walk.p_O[walk.p_O.size() - 1 - i % 3]) + 0.04 * step.normalized()
                   : Eigen::Vector3d(p + 0.004 * step);
    walk.p_O.push_back(p);
    walk.n_O.push_back(Eigen::Vector3d(1.0, 0.1 * standard_normal(rng), 0.1 * standard_normal(rng)).normalized());
  }
  sets.push_back(walk);
  std::size_t groups = 0;
  long long mismatches = 0;
  for (SurfaceSamples& s : sets) {
    group_samples(s);
    const std::vector<SampleGroup> want = plain_groups(s);
    ASSERT_EQ(s.groups.size(), want.size());
    for (std::size_t k = 0; k < want.size(); ++k) {
      const SampleGroup &g = s.groups[k], &w = want[k];
      mismatches += g.begin != w.begin || g.end != w.end || !verify_same_bits(g.radius, w.radius) || !verify_same_bits(g.cone, w.cone) ||
                    g.centre_O != w.centre_O || g.normal_O != w.normal_O || !verify_same_bits(g.centre_norm, w.centre_norm);
    }
    groups += want.size();
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(groups, 1000u);
}

TEST(DepthSupport, PosedPairsAreBitForBitEigensExpressions) {
  Rng rng(5);
  int mismatches = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d axis(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    const Eigen::Matrix3d R = testing::rot(axis, M_PI * uniform01(rng));
    const Eigen::Vector3d t(0.3 * standard_normal(rng), 0.3 * standard_normal(rng), 1.0 + 0.1 * standard_normal(rng));
    for (int k = 0; k < 200; ++k) {
      Eigen::Vector3d p[2], n[2];
      for (int s = 0; s < 2; ++s) {
        p[s] = 0.05 * Eigen::Vector3d(standard_normal(rng), standard_normal(rng), standard_normal(rng));
        n[s] = Eigen::Vector3d(standard_normal(rng), standard_normal(rng), standard_normal(rng)).normalized();
      }
      const detail::PosedPair q = detail::pose_pair(R, t, p[0], p[1], n[0], n[1]);
      for (int s = 0; s < 2; ++s) {
        const Eigen::Vector3d want = R * p[s] + t;
        const double dot = (R * n[s]).dot(want);
        mismatches += !verify_same_bits(q.x[s], want.x()) + !verify_same_bits(q.y[s], want.y()) + !verify_same_bits(q.z[s], want.z()) +
                      !verify_same_bits(q.facing_dot[s], dot);
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(DepthSupport, MatchesThePlainFormOnRandomPosesHolesAndImageBorders) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.6), Eigen::Vector3d(0.05, 0.0, 0.95), half});
  const CameraIntrinsics K;
  DepthImage depth = test::render(scene, K);
  Rng rng(11);
  for (int k = 0; k < 2000; ++k)  // holes, some inside the box's silhouette
    depth.at(static_cast<int>(uniform01(rng) * (K.width - 1)), static_cast<int>(uniform01(rng) * (K.height - 1))) =
        std::numeric_limits<float>::quiet_NaN();
  const SurfaceSamples s = sample_surface(box, 0.003);
  int through = 0, partial = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // Poses near the box, across the image (partly outside it), and some behind the camera.
    const Eigen::Vector3d c(0.8 * (uniform01(rng) - 0.5), 0.6 * (uniform01(rng) - 0.5),
                            trial % 50 == 0 ? -0.02 : 0.9 + 0.1 * uniform01(rng));
    const Eigen::Vector3d axis(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    const Pose X = testing::make_pose(testing::rot(axis, M_PI * uniform01(rng)), c);
    const DepthSupport want = reference_support(s, X, depth, K, 0.004, 0.005);
    const DepthSupport got = depth_support(s, X, depth, K, 0.004, 0.005, true);
    EXPECT_EQ(got.facing, want.facing);
    EXPECT_EQ(got.measured, want.measured);
    EXPECT_EQ(got.inliers, want.inliers);
    EXPECT_EQ(got.through, want.through);
    EXPECT_EQ(got.inlier_pixels, want.inlier_pixels);
    through += want.through > 0;
    partial += want.facing > 0 && want.facing < static_cast<int>(s.p_O.size()) / 4;
  }
  EXPECT_GT(through, 10);  // the poses exercised every branch
  EXPECT_GT(partial, 10);
}

// The group skip (SurfaceSamples::groups) on a mesh with curved faces of many facets, whose groups
// span several normals: every field and pixel as without groups and as the plain form, on poses
// all round (each group faces the camera, faces away, or straddles the limit at some of them).
TEST(DepthSupport, GroupSkipMatchesAllSamplesOnTheCastingsFacets) {
  const ObjectModel casting = load_model(std::filesystem::path(BINPICK_SOURCE_DIR) / "models" / "casting" / "casting.yaml");
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.97), Eigen::Vector3d(0.04, 0.03, 0.02)});
  const CameraIntrinsics K;
  const DepthImage depth = test::render(scene, K);
  for (const double spacing : {0.004, 0.008}) {
    const SurfaceSamples grouped = sample_surface(casting, spacing);
    ASSERT_FALSE(grouped.groups.empty());
    EXPECT_LT(grouped.groups.size(), grouped.p_O.size() / 2);  // runs, not single samples
    SurfaceSamples plain = grouped;
    plain.groups.clear();
    Rng rng(23);
    int skipped_some = 0;
    for (int trial = 0; trial < 400; ++trial) {
      const Eigen::Vector3d c(0.3 * (uniform01(rng) - 0.5), 0.3 * (uniform01(rng) - 0.5), 0.9 + 0.1 * uniform01(rng));
      const Eigen::Vector3d axis(standard_normal(rng), standard_normal(rng), standard_normal(rng));
      const Pose X = testing::make_pose(testing::rot(axis, M_PI * uniform01(rng)), c);
      const DepthSupport want = reference_support(plain, X, depth, K, 0.004, 0.005);
      const DepthSupport all = depth_support(plain, X, depth, K, 0.004, 0.005, true);
      const DepthSupport got = depth_support(grouped, X, depth, K, 0.004, 0.005, true);
      EXPECT_EQ(got.facing, want.facing);
      EXPECT_EQ(got.measured, want.measured);
      EXPECT_EQ(got.inliers, want.inliers);
      EXPECT_EQ(got.through, want.through);
      EXPECT_EQ(got.inlier_pixels, want.inlier_pixels);
      EXPECT_EQ(all.inlier_pixels, want.inlier_pixels);
      skipped_some += want.facing < static_cast<int>(plain.p_O.size()) * 3 / 4;
    }
    EXPECT_GT(skipped_some, 300);  // most poses leave many samples facing away
  }
}

// The vector builds (AVX2, AVX-512, as the CPU offers) against the portable SSE2 path, field for
// field and pixel for pixel: the casting's samples (whole, as prefixes of odd lengths, without
// groups, with stale columns, none at all) on poses across the image and partly outside it, some
// behind the camera, against a heap with holes; pixels kept and not.
TEST(DepthSupport, VectorBuildsMatchThePortablePathBitForBit) {
  const detail::SimdLevel offered = detail::simd_level();
  if (offered == detail::SimdLevel::kSse2) GTEST_SKIP() << "this CPU (or BINPICK_SIMD) offers no vector build above SSE2";
  const ObjectModel casting = load_model(std::filesystem::path(BINPICK_SOURCE_DIR) / "models" / "casting" / "casting.yaml");
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  Rng rng(31);
  for (int b = 0; b < 12; ++b)
    scene.boxes.push_back(
        {testing::rot(Eigen::Vector3d(standard_normal(rng), standard_normal(rng), standard_normal(rng)), uniform01(rng)),
         Eigen::Vector3d(0.5 * (uniform01(rng) - 0.5), 0.4 * (uniform01(rng) - 0.5), 0.93 + 0.04 * uniform01(rng)),
         Eigen::Vector3d(0.04, 0.03, 0.02)});
  const CameraIntrinsics K;
  DepthImage depth = test::render(scene, K);
  for (int k = 0; k < 5000; ++k)
    depth.at(static_cast<int>(uniform01(rng) * (K.width - 1)), static_cast<int>(uniform01(rng) * (K.height - 1))) =
        std::numeric_limits<float>::quiet_NaN();
  std::vector<SurfaceSamples> sets;
  for (const double spacing : {0.004, 0.008}) {
    const SurfaceSamples all = sample_surface(casting, spacing);
    sets.push_back(all);
    SurfaceSamples ungrouped = all;
    ungrouped.groups.clear();
    sets.push_back(ungrouped);
    // A search's subset: odd runs between the skipped samples.
    sets.push_back(samples_for_search(all, testing::make_pose(Eigen::Matrix3d::Identity(), {0.0, 0.0, 0.95}),
                                      Eigen::Vector3d::Zero(), 0.1, 0.01));
  }
  for (const std::size_t n : {0, 1, 3, 5, 7, 8, 9, 15, 17, 63, 65, 129}) {
    SurfaceSamples prefix;
    prefix.spacing = sets[0].spacing;
    prefix.p_O.assign(sets[0].p_O.begin(), sets[0].p_O.begin() + static_cast<std::ptrdiff_t>(n));
    prefix.n_O.assign(sets[0].n_O.begin(), sets[0].n_O.begin() + static_cast<std::ptrdiff_t>(n));
    group_samples(prefix);
    sets.push_back(prefix);
  }
  SurfaceSamples stale = sets[0];  // a sample added without regrouping: columns and groups stale
  stale.p_O.push_back(Eigen::Vector3d(0.01, 0.0, 0.02));
  stale.n_O.push_back(Eigen::Vector3d::UnitZ());
  sets.push_back(stale);
  sets.emplace_back();  // no samples, never grouped
  long long mismatches = 0, inliers = 0, through = 0, outside = 0, compared = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3d c(0.9 * (uniform01(rng) - 0.5), 0.7 * (uniform01(rng) - 0.5),
                            trial % 40 == 0 ? 0.01 : 0.9 + 0.1 * uniform01(rng));
    const Eigen::Vector3d axis(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    const Pose X = testing::make_pose(testing::rot(axis, M_PI * uniform01(rng)), c);
    const bool keep = trial % 3 != 0;
    for (const SurfaceSamples& s : sets) {
      DepthSupport want;
      {
        detail::ScopedSimdCap portable(detail::SimdLevel::kSse2);
        want = depth_support(s, X, depth, K, 0.004, 0.005, keep);
      }
      for (const detail::SimdLevel level : {detail::SimdLevel::kAvx2, detail::SimdLevel::kAvx512}) {
        if (static_cast<int>(level) > static_cast<int>(offered)) continue;
        detail::ScopedSimdCap cap(level);
        const DepthSupport got = depth_support(s, X, depth, K, 0.004, 0.005, keep);
        mismatches += got.facing != want.facing || got.measured != want.measured || got.inliers != want.inliers ||
                      got.through != want.through || got.inlier_pixels != want.inlier_pixels;
        ++compared;
      }
      inliers += want.inliers;
      through += want.through;
      outside += want.facing > 0 && want.facing < static_cast<int>(s.p_O.size()) / 4;
      EXPECT_EQ(want.inlier_pixels.size(), keep ? static_cast<std::size_t>(want.inliers) : 0u);
    }
  }
  EXPECT_EQ(mismatches, 0) << "of " << compared << " comparisons";
  EXPECT_GT(inliers, 10000);  // the poses exercised every branch
  EXPECT_GT(through, 1000);
  EXPECT_GT(outside, 100);
}

TEST(RecognizeWithDepth, OneDetectionPerObjectAndNoneContradicted) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const std::vector<ObjectModel> models{testing::make_box_model(half, true)};
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  std::vector<GroundTruthObject> gt;
  Rng rng(7);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d::UnitZ(), 2 * M_PI * uniform01(rng)) *
                              testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.5 + 0.3 * uniform01(rng));
    const Eigen::Vector3d c(-0.2 + 0.2 * (i % 3), -0.1 + 0.2 * (i / 3), 0.95);
    scene.boxes.push_back({R, c, half});
    gt.push_back({i, 0, testing::make_pose(R, c), 1.0});
  }
  Camera camera;
  const DepthImage depth = test::render(scene, camera.intrinsics);
  RecognitionParams params;
  params.high_threshold = 3;
  const RecognitionResult r = recognize(models, depth, camera, params);
  const EvaluationResult e = evaluate(models, r, gt);
  EXPECT_GE(e.correct, 4);
  EXPECT_EQ(e.false_detections, 0);
  for (std::size_t a = 0; a < r.detected.size(); ++a)
    for (std::size_t b = a + 1; b < r.detected.size(); ++b)
      EXPECT_GT((r.detected[a].X_WO.translation() - r.detected[b].X_WO.translation()).norm(), half.minCoeff());
  // Without the image the same features give no more correct detections.
  params.verify = false;
  const EvaluationResult plain = evaluate(models, recognize(models, depth, camera, params), gt);
  EXPECT_LE(plain.correct, e.correct);
}

}  // namespace
}  // namespace binpick::recognition
