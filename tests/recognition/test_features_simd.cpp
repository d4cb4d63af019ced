// The wider vector builds of feature extraction (AVX2, AVX-512 where the CPU offers them) against the
// portable SSE2 path, which is the reference: normals, planes, cylinders and labels equal bit for bit.
#include "binpick/recognition/features.hpp"

#include "../../bench/recognition/heap_frames.hpp"
#include "../../recognition/src/simd_level.hpp"
#include "test_features_raycast.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

namespace binpick::recognition {
namespace {

using binpick::test::Box;
using binpick::test::Cylinder;
using binpick::test::InfinitePlane;
using binpick::test::RaycastScene;
using binpick::test::RectPatch;
using binpick::test::render;
using binpick::test::rot;
using detail::ScopedSimdCap;
using detail::SimdLevel;
using Eigen::Vector3d;

// The levels above the reference that this CPU offers.
std::vector<SimdLevel> wider_levels() {
  std::vector<SimdLevel> out;
  const SimdLevel top = detail::simd_level();
  for (const SimdLevel l : {SimdLevel::kAvx2, SimdLevel::kAvx512})
    if (static_cast<int>(l) <= static_cast<int>(top)) out.push_back(l);
  return out;
}

template <class T>
bool simd_same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}
bool same_bits_v(const Vector3d& a, const Vector3d& b) {
  return simd_same_bits(a.x(), b.x()) && simd_same_bits(a.y(), b.y()) && simd_same_bits(a.z(), b.z());
}

void expect_same_features(const SceneFeatures& ref, const SceneFeatures& got, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(ref.planes.size(), got.planes.size());
  ASSERT_EQ(ref.cylinders.size(), got.cylinders.size());
  for (std::size_t k = 0; k < ref.planes.size(); ++k) {
    const ScenePlane &a = ref.planes[k], &b = got.planes[k];
    SCOPED_TRACE("plane " + std::to_string(k));
    EXPECT_TRUE(same_bits_v(a.normal_C, b.normal_C));
    EXPECT_TRUE(simd_same_bits(a.offset, b.offset));
    EXPECT_TRUE(same_bits_v(a.centroid_C, b.centroid_C));
    EXPECT_TRUE(simd_same_bits(a.area, b.area));
    EXPECT_TRUE(simd_same_bits(a.rms, b.rms));
    EXPECT_EQ(a.pixel_count, b.pixel_count);
    EXPECT_TRUE(same_bits_v(a.rect_center_C, b.rect_center_C));
    EXPECT_TRUE(same_bits_v(a.rect_axis_u_C, b.rect_axis_u_C));
    EXPECT_TRUE(same_bits_v(a.rect_axis_v_C, b.rect_axis_v_C));
    EXPECT_TRUE(simd_same_bits(a.rect_half_u, b.rect_half_u));
    EXPECT_TRUE(simd_same_bits(a.rect_half_v, b.rect_half_v));
  }
  for (std::size_t k = 0; k < ref.cylinders.size(); ++k) {
    const SceneCylinder &a = ref.cylinders[k], &b = got.cylinders[k];
    SCOPED_TRACE("cylinder " + std::to_string(k));
    EXPECT_TRUE(same_bits_v(a.axis_C, b.axis_C));
    EXPECT_TRUE(same_bits_v(a.center_C, b.center_C));
    EXPECT_TRUE(simd_same_bits(a.radius, b.radius));
    EXPECT_TRUE(simd_same_bits(a.half_length, b.half_length));
    EXPECT_TRUE(simd_same_bits(a.area, b.area));
    EXPECT_TRUE(simd_same_bits(a.rms, b.rms));
    EXPECT_EQ(a.pixel_count, b.pixel_count);
  }
  EXPECT_EQ(ref.width, got.width);
  EXPECT_EQ(ref.height, got.height);
  EXPECT_TRUE(ref.region == got.region);
}

// Every path's features of one image against the reference's.
void expect_paths_agree(const DepthImage& depth, const CameraIntrinsics& K, const RecognitionParams& params,
                        const std::string& what) {
  SceneFeatures ref;
  {
    ScopedSimdCap cap(SimdLevel::kSse2);
    ref = extract_features(depth, K, params);
  }
  for (const SimdLevel l : wider_levels()) {
    ScopedSimdCap cap(l);
    expect_same_features(ref, extract_features(depth, K, params), what + " at level " + std::to_string(static_cast<int>(l)));
  }
}

// A bin-like view: boxes, roofs and r 20 mm cylinders over a floor 1 m away.
RaycastScene heap(int objects, std::uint64_t seed) {
  Rng rng = make_rng(seed, 0, "test-features-simd");
  const auto uni = [&rng](double a, double b) { return a + (b - a) * uniform01(rng); };
  RaycastScene scene;
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  for (int k = 0; k < objects; ++k) {
    const Vector3d axis(uni(-1, 1), uni(-1, 1), uni(-1, 1));
    const Eigen::Matrix3d R = rot(axis.normalized(), uni(0.0, 3.14159));
    const Vector3d center(uni(-0.25, 0.25), uni(-0.18, 0.18), uni(0.90, 0.96));
    if (k % 5 == 4) {
      scene.cylinders.push_back(Cylinder{center, R.col(0), 0.02, uni(0.03, 0.06)});
    } else if (k % 4 == 3) {
      for (const double s : {-1.0, 1.0}) {
        const Eigen::Matrix3d Rf = R * rot(Vector3d::UnitY(), s * 0.5236);
        scene.rects.push_back(RectPatch{center + Rf.col(0) * (s * 0.03), Rf.col(0), Rf.col(1), 0.03, 0.025});
      }
    } else {
      scene.boxes.push_back(Box{R, center, Vector3d(uni(0.02, 0.04), uni(0.015, 0.03), uni(0.01, 0.025))});
    }
  }
  return scene;
}

class FeaturesSimd : public ::testing::Test {
 protected:
  void SetUp() override {
    if (wider_levels().empty()) GTEST_SKIP() << "the CPU offers no vector build wider than SSE2";
  }
};

TEST_F(FeaturesSimd, HeapViewsIdealAndNoisyGiveTheReferenceFeatures) {
  const CameraIntrinsics K;
  const RecognitionParams params;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    const RaycastScene scene = heap(20, seed);
    const DepthImage ideal = render(scene, K);
    Rng rng = make_rng(seed, 0, "test-features-simd-noise");
    const DepthImage noisy = render(scene, K, 0.0005, &rng);
    const SceneFeatures f = extract_features(noisy, K, params);
    EXPECT_GE(f.planes.size(), 10u);  // the comparison covers a real segmentation
    expect_paths_agree(ideal, K, params, "ideal seed " + std::to_string(seed));
    expect_paths_agree(noisy, K, params, "noisy seed " + std::to_string(seed));
  }
}

TEST_F(FeaturesSimd, OddSizesSmallImagesAndHolesGiveTheReferenceFeatures) {
  const RecognitionParams params;
  const RaycastScene scene = heap(12, 7);
  // Odd widths leave a tail after the last eight pixels in every row loop; below 128×96 the image
  // is not binned.
  for (const auto& [w, h] : {std::pair{637, 479}, std::pair{203, 151}, std::pair{120, 90}, std::pair{61, 45}}) {
    CameraIntrinsics K;
    K.width = w;
    K.height = h;
    K.cx = 0.5 * (w - 1);
    K.cy = 0.5 * (h - 1);
    Rng rng = make_rng(7, 0, "test-features-simd-odd");
    DepthImage depth = render(scene, K, 0.0005, &rng);
    // Holes: a stripe of NaN and one of non-positive depths.
    for (int v = 0; v < h; ++v) {
      depth.depth[static_cast<std::size_t>(v) * w + w / 3] = std::numeric_limits<float>::quiet_NaN();
      depth.depth[static_cast<std::size_t>(v) * w + w / 2] = -1.0f;
    }
    expect_paths_agree(depth, K, params, std::to_string(w) + "x" + std::to_string(h));
  }
}

TEST_F(FeaturesSimd, FullResolutionNormalsEqualTheReference) {
  const CameraIntrinsics K;
  Rng rng = make_rng(5, 0, "test-features-simd-normals");
  const DepthImage depth = render(heap(20, 5), K, 0.0005, &rng);
  for (const int h : {1, 3, 5}) {
    std::vector<Eigen::Vector3f> ref;
    {
      ScopedSimdCap cap(SimdLevel::kSse2);
      ref = estimate_normals(depth, K, h);
    }
    for (const SimdLevel l : wider_levels()) {
      ScopedSimdCap cap(l);
      const std::vector<Eigen::Vector3f> got = estimate_normals(depth, K, h);
      ASSERT_EQ(ref.size(), got.size());
      EXPECT_EQ(std::memcmp(ref.data(), got.data(), ref.size() * sizeof(Eigen::Vector3f)), 0) << "half window " << h;
    }
  }
}

// Rendered heap frames: the two in tests/data/frames (20 castings, `binpick render` of
// scenes/default.yaml and scenes/heap-ideal.yaml, seed 3), and those of BINPICK_BENCH_FRAMES when
// it names a folder of them (as for the benchmarks).
TEST_F(FeaturesSimd, HeapFramesGiveTheReferenceFeatures) {
  const std::vector<bench::HeapFrame> committed = bench::heap_frames_in(BINPICK_TEST_DATA "/frames");
  ASSERT_EQ(committed.size(), 2u) << "tests/data/frames";
  const RecognitionParams params;
  const auto check = [&params](const std::vector<bench::HeapFrame>& frames, const std::string& where) {
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const std::string what = where + " frame " + std::to_string(k);
      // The comparison covers a real segmentation of a heap.
      EXPECT_GE(extract_features(frames[k].depth, frames[k].intrinsics, params).planes.size(), 10u) << what;
      expect_paths_agree(frames[k].depth, frames[k].intrinsics, params, what);
    }
  };
  check(committed, "tests/data/frames");
  check(bench::heap_frames(), "BINPICK_BENCH_FRAMES");
}

}  // namespace
}  // namespace binpick::recognition
