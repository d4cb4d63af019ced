// The sensor model against geometry computed here, independently: shadow width from the baseline,
// axial σ from σz = z²σd/(fb) and the Nguyen form, the grazing ramp, edge holes, specular dropout,
// outliers, quantization, lateral jitter (the noise distributions by Kolmogorov-Smirnov tests at
// significance 0.001), determinism across threads and vector builds, and parameter checks.
#include "binpick/render/range_finder.hpp"

#include "../../render/src/vector_build.hpp"
#include "binpick/core/error.hpp"
#include "render_test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <thread>

namespace binpick {
namespace {

using test::all_effects_off;
using test::camera_above;
using test::default_intrinsics;
using test::ks_critical_001;
using test::ks_statistic;
using test::normal_cdf;

TriangleMesh sensor_plane_slab() {
  TriangleMesh m = make_box_mesh({2.0, 2.0, 0.01});
  Pose X = Pose::Identity();
  X.translation() = Eigen::Vector3d(0, 0, -0.01);
  return m.transformed(X);
}

bool sensor_same_bits(const DepthImage& a, const DepthImage& b) {
  return a.depth.size() == b.depth.size() && std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}

struct Stats {
  double mean = 0, sd = 0;
  std::size_t n = 0;
};
Stats residual_stats(const DepthImage& sensed, const DepthImage& ideal) {
  double s = 0, s2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < sensed.depth.size(); ++i) {
    if (!std::isfinite(sensed.depth[i]) || !std::isfinite(ideal.depth[i])) continue;
    const double r = static_cast<double>(sensed.depth[i]) - ideal.depth[i];
    s += r;
    s2 += r * r;
    ++n;
  }
  Stats st;
  st.n = n;
  st.mean = s / n;
  st.sd = std::sqrt(s2 / n - st.mean * st.mean);
  return st;
}

TEST(SensorModel, AllEffectsOffReturnsTheIdealDepthBitForBit) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.03, 0.02, 0.01}));
  const std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({0, 0, 0.05}, {0.3, 0.2, 0.1})}};
  const Frame f = rf.render(inst, camera_above());
  Rng rng(1);
  EXPECT_TRUE(sensor_same_bits(rf.sense(f, inst, camera_above(), all_effects_off(), rng), f.depth));
}

TEST(SensorModel, IdealPresetReturnsTheIdealDepthAndOtherPresetsDoNot) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.03, 0.02, 0.01}));
  const std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({0, 0, 0.05}, {0.3, 0.2, 0.1})}};
  const Frame f = rf.render(inst, camera_above());
  Rng rng(1);
  EXPECT_TRUE(sensor_same_bits(rf.sense(f, inst, camera_above(), sensor_preset(SensorPreset::kIdeal), rng), f.depth));
  for (const auto preset : {SensorPreset::kLightSection, SensorPreset::kKinectLike}) {
    const DepthImage s = rf.sense(f, inst, camera_above(), sensor_preset(preset), rng);
    EXPECT_FALSE(sensor_same_bits(s, f.depth));
    EXPECT_GT(s.valid_count(), f.depth.valid_count() / 2);
  }
}

TEST(SensorModel, EmitterShadowOfABoxHasTheWidthTheBaselinePredicts) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const double h = 0.1, H = 1.0, b = 0.2, x0 = -0.08;  // box top height, camera height, baseline, box -x edge
  const int box = rf.add_mesh(make_box_mesh({0.03, 0.05, h / 2}));
  const std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({x0 + 0.03, 0, h / 2 + 1e-4}, {0, 0, 0})}};
  const Pose X_WC = camera_above(H);
  const Frame f = rf.render(inst, X_WC);
  SensorParams p = all_effects_off();
  p.shadow = true;
  p.emitter_offset_C = {b, 0, 0};  // camera x = world x: the emitter is at world x = +0.2
  Rng rng(5);
  const DepthImage s = rf.sense(f, inst, X_WC, p, rng);
  const CameraIntrinsics K = default_intrinsics();
  // Floor points between the emitter's ray over the edge (x_s) and the camera's ray over the edge are
  // seen but not lit. In pixels: fx * b * h / (H (H - h)) = 22.2 px, independent of x0.
  const double x_s = b + (x0 - b) * H / (H - h);
  const double predicted_px = K.fx * (x0 * (H - h + h) / (H * (H - h)) - x_s / H);
  ASSERT_NEAR(predicted_px, K.fx * b * h / (H * (H - h)), 1e-9);
  for (int v : {200, 240, 280}) {
    int shadow = 0, first = -1, last = -1;
    for (int u = 150; u < 300; ++u) {  // around the box, away from the bin walls' own shadows
      if (f.depth.valid(u, v) && !s.valid(u, v)) {
        ++shadow;
        if (first < 0) first = u;
        last = u;
      }
    }
    EXPECT_EQ(last - first + 1, shadow) << "one contiguous band in row " << v;
    EXPECT_NEAR(shadow, predicted_px, 1.0) << "row " << v;
    EXPECT_EQ(f.label.at(last + 1, v), 1) << "the band ends at the box edge";
    EXPECT_NEAR(first, K.cx + K.fx * x_s / H, 1.0);
  }
  // The lit side of the box and the floor far from it keep every pixel.
  for (int u = 360; u < 500; ++u) ASSERT_TRUE(s.valid(u, 240)) << u;
}

TEST(SensorModel, AxialNoiseMatchesTheTriangulationModel) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  const std::vector<RenderInstance> inst = {{slab, 1, Pose::Identity()}};
  SensorParams p = all_effects_off();
  p.axial_noise = true;
  p.sigma_disparity = 0.08;
  p.emitter_offset_C = {0.15, 0.05, 0.0};
  const double b = p.emitter_offset_C.norm();
  for (const double z : {0.6, 1.0, 1.4}) {
    const Frame f = rf.render(inst, camera_above(z));
    Rng rng(11);
    const DepthImage sensed = rf.sense(f, inst, camera_above(z), p, rng);
    const Stats st = residual_stats(sensed, f.depth);
    const double expected = z * z * p.sigma_disparity / (1000.0 * b);
    // Gaussian shape: 68.27 % within 1 σ, 95.45 % within 2 σ, 99.73 % within 3 σ.
    double within[3] = {0, 0, 0};
    for (std::size_t i = 0; i < sensed.depth.size(); ++i) {
      const double r = std::abs(sensed.depth[i] - f.depth.depth[i]) / expected;
      for (int k = 0; k < 3; ++k) within[k] += (r < k + 1) ? 1 : 0;
    }
    EXPECT_NEAR(within[0] / st.n, 0.6827, 0.005);
    EXPECT_NEAR(within[1] / st.n, 0.9545, 0.003);
    EXPECT_NEAR(within[2] / st.n, 0.9973, 0.001);
    EXPECT_EQ(st.n, 640u * 480u);
    EXPECT_NEAR(st.sd / expected, 1.0, 0.10) << "z = " << z;
    EXPECT_NEAR(st.sd / expected, 1.0, 0.02) << "300k samples should be much closer than 10 %";
    EXPECT_NEAR(st.mean, 0.0, 5.0 * expected / std::sqrt(st.n));
  }
}

TEST(SensorModel, AxialNoiseFollowsTheNguyenForm) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  // Tilted 50° about world y so the angle term matters.
  const std::vector<RenderInstance> inst = {{slab, 1, pose_from_xyz_rpy({0, 0, 0}, {0, 0.87, 0})}};
  SensorParams p = all_effects_off();
  p.axial_noise = true;
  p.nguyen_model = true;
  const Pose X_WC = camera_above(1.2);
  const Frame f = rf.render(inst, X_WC);
  Rng rng(12);
  const DepthImage s = rf.sense(f, inst, X_WC, p, rng);
  const CameraIntrinsics K = default_intrinsics();
  const Eigen::Vector3d n_C = X_WC.linear().transpose() * inst[0].X_WO.linear().col(2);
  double expected_var = 0, measured_var = 0;
  std::size_t n = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      if (!f.depth.valid(u, v)) continue;
      const double z = f.depth.at(u, v);
      const Eigen::Vector3d p_C = K.back_project(u, v, z);
      const double theta = std::acos(n_C.dot(-p_C.normalized()));
      const double sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) +
                           0.0001 / std::sqrt(z) * theta * theta / ((M_PI / 2 - theta) * (M_PI / 2 - theta));
      expected_var += sigma * sigma;
      const double r = s.at(u, v) - z;
      measured_var += r * r;
      ++n;
    }
  }
  ASSERT_GT(n, 100000u);
  EXPECT_NEAR(std::sqrt(measured_var / expected_var), 1.0, 0.10);
  EXPECT_NEAR(std::sqrt(measured_var / expected_var), 1.0, 0.02);
}

TEST(SensorModel, GrazingDropoutFollowsTheConfiguredRamp) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  // 65° about world y: incidence from ~48° to ~83° across the image.
  const std::vector<RenderInstance> inst = {{slab, 1, pose_from_xyz_rpy({0, 0, 0}, {0, 1.134, 0})}};
  SensorParams p = all_effects_off();
  p.grazing_dropout = true;
  p.grazing_start = 0.96;  // 55°
  p.grazing_end = 1.40;    // 80°
  p.emitter_offset_C = {0.2, 0.0, 0.0};
  const Pose X_WC = camera_above(1.0);
  const Frame f = rf.render(inst, X_WC);
  Rng rng(21);
  const DepthImage s = rf.sense(f, inst, X_WC, p, rng);
  const CameraIntrinsics K = default_intrinsics();
  const Eigen::Vector3d n_C = X_WC.linear().transpose() * inst[0].X_WO.linear().col(2);
  auto ramp = [&](double t) { return std::clamp((t - p.grazing_start) / (p.grazing_end - p.grazing_start), 0.0, 1.0); };
  constexpr int kBins = 5;
  double expected[kBins] = {0}, kept[kBins] = {0}, count[kBins] = {0};
  int sure_keep_lost = 0, sure_drop_kept = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      if (!f.depth.valid(u, v)) continue;
      const Eigen::Vector3d q = K.back_project(u, v, f.depth.at(u, v));
      const double tc = std::acos(n_C.dot(-q.normalized()));
      const double te = std::acos(n_C.dot((p.emitter_offset_C - q).normalized()));
      const double keep = (1 - ramp(tc)) * (1 - ramp(te));
      const bool k = s.valid(u, v);
      if (keep == 1.0 && !k) ++sure_keep_lost;
      if (keep == 0.0 && k) ++sure_drop_kept;
      if (keep == 1.0 || keep == 0.0) continue;
      const int bin = std::min(kBins - 1, static_cast<int>(keep * kBins));
      expected[bin] += keep;
      kept[bin] += k ? 1 : 0;
      count[bin] += 1;
    }
  }
  EXPECT_EQ(sure_keep_lost, 0);
  EXPECT_EQ(sure_drop_kept, 0);
  for (int i = 0; i < kBins; ++i) {
    ASSERT_GT(count[i], 2000) << "bin " << i << " needs samples: the plane must span the ramp";
    EXPECT_NEAR(kept[i] / count[i], expected[i] / count[i], 0.02) << "keep-probability bin " << i;
  }
}

TEST(SensorModel, EdgeHolesAppearExactlyAtDepthJumps) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.04, 0.03, 0.02}));
  const std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({0.0, 0.0, 0.021}, {0, 0, 0.4})}};
  const Frame f = rf.render(inst, camera_above());
  SensorParams p = all_effects_off();
  p.edge_holes = true;
  p.edge_jump = 0.01;
  Rng rng(2);
  const DepthImage s = rf.sense(f, inst, camera_above(), p, rng);
  const CameraIntrinsics K = default_intrinsics();
  int holes = 0, mismatched = 0;
  for (int v = 1; v + 1 < K.height; ++v) {
    for (int u = 1; u + 1 < K.width; ++u) {
      if (!f.depth.valid(u, v)) continue;
      const float z = f.depth.at(u, v);
      bool jump = false;
      for (auto [a, b] : {std::pair{u + 1, v}, {u - 1, v}, {u, v + 1}, {u, v - 1}})
        if (f.depth.valid(a, b) && std::abs(f.depth.at(a, b) - z) > p.edge_jump) jump = true;
      holes += jump ? 1 : 0;
      mismatched += (jump == s.valid(u, v)) ? 1 : 0;
    }
  }
  EXPECT_GT(holes, 400);  // the box outline (both sides) plus the bin walls' top edges
  EXPECT_EQ(mismatched, 0);
}

TEST(SensorModel, SpecularDropoutAtTheMirrorPointAndBiasedOutliers) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  const std::vector<RenderInstance> inst = {{slab, 1, Pose::Identity()}};
  const Frame f = rf.render(inst, camera_above(1.0));
  SensorParams p = all_effects_off();
  p.specular = true;
  p.emitter_offset_C = {0.2, 0.0, 0.0};
  p.specular_cone = 0.05;
  p.outlier_rate = 0.01;
  p.outlier_bias = 0.005;
  Rng rng(4);
  const DepthImage s = rf.sense(f, inst, camera_above(1.0), p, rng);
  // On a floor under a camera at height 1 with the emitter 0.2 m to the side, the mirror point is
  // half-way: x = 0.1 m, pixel u = 319.5 + 100.
  EXPECT_FALSE(s.valid(420, 240));
  EXPECT_FALSE(s.valid(419, 239));
  EXPECT_TRUE(s.valid(320, 240) || std::abs(s.at(320, 240) - 1.0) > 0.001);
  std::size_t dropped = 0, outliers = 0, valid = 0;
  double min_bias = 1, max_bias = 0;
  for (std::size_t i = 0; i < s.depth.size(); ++i) {
    if (!s.valid(static_cast<int>(i % 640), static_cast<int>(i / 640))) {
      ++dropped;
      continue;
    }
    ++valid;
    const double r = s.depth[i] - f.depth.depth[i];
    if (r != 0.0) {
      ++outliers;
      min_bias = std::min(min_bias, r);
      max_bias = std::max(max_bias, r);
    }
  }
  // Mirror cone of 0.05 rad: the reflected ray turns by 2 rad per rad of surface position angle,
  // so the spot is a disc of radius ~ 0.05 / 2 * 1 m * (cos² ...) ~ 25 mm = 25 px -> ~2000 px.
  EXPECT_GT(dropped, 1000u);
  EXPECT_LT(dropped, 4000u);
  EXPECT_NEAR(static_cast<double>(outliers) / valid, p.outlier_rate, 0.0015);
  EXPECT_GE(min_bias, 0.5 * p.outlier_bias - 1e-6);
  EXPECT_LE(max_bias, 1.5 * p.outlier_bias + 1e-6);
}

TEST(SensorModel, OutliersWithoutSpecularDropout) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  const std::vector<RenderInstance> inst = {{slab, 1, Pose::Identity()}};
  const Frame f = rf.render(inst, camera_above(1.0));
  SensorParams p = all_effects_off();
  p.outlier_rate = 0.02;
  p.outlier_bias = 0.003;
  Rng rng(9);
  const DepthImage s = rf.sense(f, inst, camera_above(1.0), p, rng);
  std::size_t moved = 0, negative = 0;
  for (std::size_t i = 0; i < s.depth.size(); ++i) {
    const double r = s.depth[i] - f.depth.depth[i];
    moved += (r != 0.0) ? 1 : 0;
    negative += (r < 0.0) ? 1 : 0;
  }
  EXPECT_EQ(s.valid_count(), f.depth.valid_count());
  EXPECT_NEAR(static_cast<double>(moved) / s.depth.size(), 0.02, 0.002);
  EXPECT_EQ(negative, 0u);
}

TEST(SensorModel, QuantizationSnapsToTheStep) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.04, 0.03, 0.02}));
  const std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({0.0, 0.0, 0.05}, {0.5, 0.3, 0.4})}};
  const Frame f = rf.render(inst, camera_above());
  SensorParams p = all_effects_off();
  p.quantization = true;
  p.quantization_step = 0.0005;
  Rng rng(2);
  const DepthImage s = rf.sense(f, inst, camera_above(), p, rng);
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.depth.size(); ++i) {
    if (!std::isfinite(s.depth[i])) continue;
    ++n;
    const double k = s.depth[i] / p.quantization_step;
    ASSERT_NEAR(k, std::round(k), 1e-3);
    ASSERT_LE(std::abs(s.depth[i] - f.depth.depth[i]), 0.5 * p.quantization_step + 1e-6);
  }
  EXPECT_EQ(n, f.depth.valid_count());
}

TEST(SensorModel, LateralJitterOnASlopeGivesTheExpectedDepthSpread) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  const std::vector<RenderInstance> inst = {{slab, 1, pose_from_xyz_rpy({0, 0, 0}, {0, 0.6, 0})}};
  const Pose X_WC = camera_above(1.0);
  const Frame f = rf.render(inst, X_WC);
  SensorParams p = all_effects_off();
  p.lateral_noise = true;
  p.sigma_lateral_px = 0.3;
  Rng rng(8);
  const DepthImage s = rf.sense(f, inst, X_WC, p, rng);
  // Depth gradient along u at the image centre, from the ideal image.
  const double g = 0.5 * (f.depth.at(321, 240) - f.depth.at(319, 240));
  double s2 = 0;
  int n = 0;
  for (int v = 200; v < 280; ++v) {
    for (int u = 280; u < 360; ++u) {
      const double r = s.at(u, v) - f.depth.at(u, v);
      s2 += r * r;
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(s2 / n) / (std::abs(g) * p.sigma_lateral_px), 1.0, 0.1);
}

TEST(SensorModel, SameSeedSameImageDifferentSeedDifferentImage) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.04, 0.03, 0.02}));
  std::vector<RenderInstance> inst;
  for (int k = 0; k < 5; ++k)
    inst.push_back(
        {box, k + 1, pose_from_xyz_rpy({-0.12 + 0.06 * k, 0.02 * k - 0.04, 0.03 + 0.01 * k}, {0.3 * k, 0.2, 0.5 * k})});
  const Pose X_WC = camera_above();
  const Frame f = rf.render(inst, X_WC);
  const SensorParams p;  // light-section defaults: every effect on
  Rng a(42), b(42), c(43);
  const DepthImage sa = rf.sense(f, inst, X_WC, p, a);
  const DepthImage sb = rf.sense(f, inst, X_WC, p, b);
  const DepthImage sc = rf.sense(f, inst, X_WC, p, c);
  EXPECT_TRUE(sensor_same_bits(sa, sb));
  EXPECT_FALSE(sensor_same_bits(sa, sc));
  EXPECT_GT(sa.valid_count(), f.depth.valid_count() / 2);  // walls seen at grazing angles drop out
  EXPECT_LT(sa.valid_count(), f.depth.valid_count());
}

TEST(SensorModel, AxialResidualsAreNormalWithTheTriangulationSigma) {
  // Every pixel of a floor 1.2 m below the camera: (sensed - ideal)/σz with σz = z²·σd/(f·b) must
  // be N(0, 1) (KS over 307 200 residuals at significance 0.001).
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  const std::vector<RenderInstance> inst = {{slab, 1, Pose::Identity()}};
  SensorParams p = all_effects_off();
  p.axial_noise = true;
  p.sigma_disparity = 0.05;
  p.emitter_offset_C = {0.2, 0.0, 0.0};
  const Pose X_WC = camera_above(1.2);
  const Frame f = rf.render(inst, X_WC);
  Rng rng(31);
  const DepthImage s = rf.sense(f, inst, X_WC, p, rng);
  std::vector<double> r;
  for (std::size_t i = 0; i < s.depth.size(); ++i) {
    const double z = f.depth.depth[i];
    r.push_back((s.depth[i] - z) / (z * z * p.sigma_disparity / (1000.0 * 0.2)));
  }
  ASSERT_EQ(r.size(), 640u * 480u);
  const double d = ks_statistic(r, normal_cdf);
  EXPECT_LT(d, ks_critical_001(r.size())) << "KS D = " << d;
}

TEST(SensorModel, LateralJitterIsNormalWithSigmaLateralOnEachAxis) {
  // On a plane tilted about one image axis, 1/z is affine in the other pixel coordinate only, so
  // each sensed depth gives back exactly where its ray was moved: that shift over sigma_lateral_px
  // must be N(0, 1) (KS at significance 0.001), for the shifts along u and along v.
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  const CameraIntrinsics K = default_intrinsics();
  const Pose X_WC = camera_above(1.0);
  for (const bool along_u : {true, false}) {
    // Camera x = world x, camera y = -world y: a turn about world y tilts along u, about x along v.
    const Pose X_WO = pose_from_xyz_rpy({0, 0, 0}, along_u ? Eigen::Vector3d(0, 0.5, 0) : Eigen::Vector3d(0.5, 0, 0));
    const std::vector<RenderInstance> inst = {{slab, 1, X_WO}};
    const Frame f = rf.render(inst, X_WC);
    SensorParams p = all_effects_off();
    p.lateral_noise = true;
    p.sigma_lateral_px = 0.3;
    Rng rng(along_u ? 41 : 42);
    const DepthImage s = rf.sense(f, inst, X_WC, p, rng);
    // The plane n·p = w in C; n·(x, y, 1)·z = w along the ray through (x, y) on the image plane.
    const Pose X_CO = X_WC.inverse() * X_WO;
    const Eigen::Vector3d n = X_CO.linear().col(2);
    const double w = n.dot(X_CO.translation());
    std::vector<double> shift;
    for (int v = 20; v < K.height - 20; ++v) {
      for (int u = 20; u < K.width - 20; ++u) {
        const double z = s.at(u, v);
        if (!std::isfinite(z)) continue;
        const double x = (u - K.cx) / K.fx, y = (v - K.cy) / K.fy;
        // w/z = n_x x' + n_y y' + n_z with the other coordinate unmoved in n (its n component is 0).
        const double moved = along_u ? (w / z - n.y() * y - n.z()) / n.x() : (w / z - n.x() * x - n.z()) / n.y();
        shift.push_back((along_u ? (moved - x) * K.fx : (moved - y) * K.fy) / p.sigma_lateral_px);
      }
    }
    ASSERT_GT(shift.size(), 250000u);
    const double d = ks_statistic(shift, normal_cdf);
    EXPECT_LT(d, ks_critical_001(shift.size())) << (along_u ? "u" : "v") << ": KS D = " << d;
  }
}

TEST(SensorModel, GrazingDropoutKeepsAsManyPixelsAsTheRampPredicts) {
  // Over every pixel of a plane that spans the ramp, the kept count K of independent Bernoulli
  // trials with probabilities q_i has mean Σq and variance Σq(1-q): |K - Σq| / sd < 4.5 (p ≈ 7e-6).
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(sensor_plane_slab());
  const std::vector<RenderInstance> inst = {{slab, 1, pose_from_xyz_rpy({0, 0, 0}, {0, 1.134, 0})}};
  SensorParams p = all_effects_off();
  p.grazing_dropout = true;
  p.grazing_start = 0.96;
  p.grazing_end = 1.40;
  p.emitter_offset_C = {0.2, 0.0, 0.0};
  const Pose X_WC = camera_above(1.0);
  const Frame f = rf.render(inst, X_WC);
  Rng rng(22);
  const DepthImage s = rf.sense(f, inst, X_WC, p, rng);
  const CameraIntrinsics K = default_intrinsics();
  const Eigen::Vector3d n_C = X_WC.linear().transpose() * inst[0].X_WO.linear().col(2);
  auto ramp = [&](double t) { return std::clamp((t - p.grazing_start) / (p.grazing_end - p.grazing_start), 0.0, 1.0); };
  double expected = 0, variance = 0, kept = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      if (!f.depth.valid(u, v)) continue;
      const Eigen::Vector3d q = K.back_project(u, v, f.depth.at(u, v));
      const double keep =
          (1 - ramp(std::acos(n_C.dot(-q.normalized())))) * (1 - ramp(std::acos(n_C.dot((p.emitter_offset_C - q).normalized()))));
      expected += keep;
      variance += keep * (1 - keep);
      kept += s.valid(u, v) ? 1 : 0;
    }
  }
  ASSERT_GT(variance, 10000.0) << "the plane must span the ramp";
  EXPECT_LT(std::abs(kept - expected) / std::sqrt(variance), 4.5) << kept << " kept, " << expected << " expected";
}

// A bin with five boxes and every effect of the light-section preset.
struct LightSectionScene {
  std::vector<RenderInstance> instances;
  Pose X_WC = camera_above();
  void add_to(RangeFinder& rf) {
    const int box = rf.add_mesh(make_box_mesh({0.04, 0.03, 0.02}));
    instances.clear();
    for (int k = 0; k < 5; ++k)
      instances.push_back(
          {box, k + 1, pose_from_xyz_rpy({-0.12 + 0.06 * k, 0.02 * k - 0.04, 0.03 + 0.01 * k}, {0.3 * k, 0.2, 0.5 * k})});
  }
  DepthImage sense(RangeFinder& rf, std::uint64_t seed) const {
    const Frame f = rf.render(instances, X_WC);
    Rng rng(seed);
    return rf.sense(f, instances, X_WC, SensorParams{}, rng);
  }
};

TEST(SensorModel, SameImageInAnyThreadAndInEveryVectorBuild) {
  LightSectionScene scene;
  RangeFinder rf(default_intrinsics(), BinParams{});
  scene.add_to(rf);
  const DepthImage reference = scene.sense(rf, 77);
  {
    render_detail::ScopedPortableVectors sse2;  // the 4-lane builds against the 8-lane ones (where the CPU has them)
    EXPECT_TRUE(sensor_same_bits(scene.sense(rf, 77), reference));
  }
  // Two threads at once, each with its own range finder, as in a batch with --jobs 2.
  DepthImage a, b;
  auto run = [&](DepthImage& out) {
    LightSectionScene mine;
    RangeFinder own(default_intrinsics(), BinParams{});
    mine.add_to(own);
    out = mine.sense(own, 77);
  };
  std::thread ta(run, std::ref(a)), tb(run, std::ref(b));
  ta.join();
  tb.join();
  EXPECT_TRUE(sensor_same_bits(a, reference));
  EXPECT_TRUE(sensor_same_bits(b, reference));
}

TEST(SensorModel, OutOfRangeParametersThrowInputErrorNamingTheKey) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const Frame f = rf.render({}, camera_above());
  auto message = [&](auto edit) -> std::string {
    SensorParams p;
    edit(p);
    Rng rng(1);
    try {
      (void)rf.sense(f, {}, camera_above(), p, rng);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message([](SensorParams& p) { p.grazing_end = 0.5; }).find("sensor.grazing_end"), std::string::npos);
  EXPECT_NE(message([](SensorParams& p) { p.sigma_disparity = -1; }).find("sensor.sigma_disparity"), std::string::npos);
  EXPECT_NE(message([](SensorParams& p) { p.quantization_step = 0; }).find("sensor.quantization_step"), std::string::npos);
  EXPECT_NE(message([](SensorParams& p) { p.outlier_rate = 2; }).find("sensor.outlier_rate"), std::string::npos);
  EXPECT_NE(message([](SensorParams& p) { p.emitter_offset_C.setZero(); }).find("sensor.emitter_offset_C"), std::string::npos);
  EXPECT_NE(message([](SensorParams& p) { p.edge_jump = std::nan(""); }).find("sensor.edge_jump"), std::string::npos);
  Frame wrong;
  Rng rng(1);
  EXPECT_THROW((void)rf.sense(wrong, {}, camera_above(), SensorParams{}, rng), InputError);
}

}  // namespace
}  // namespace binpick
