#include "binpick/core/depth_image.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/png_io.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace binpick {
namespace {

std::filesystem::path depth_temp_dir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(CameraTest, ProjectBackProjectRoundTrip) {
  CameraIntrinsics K;
  const Eigen::Vector3d p(0.1, -0.05, 0.9);
  const Eigen::Vector2d uv = K.project(p);
  EXPECT_TRUE((K.back_project(uv.x(), uv.y(), p.z()) - p).norm() < 1e-12);
  EXPECT_NEAR(K.project({0, 0, 1}).x(), K.cx, 1e-12);
}

TEST(CameraTest, ValidateRejectsAbsurdIntrinsics) {
  CameraIntrinsics K;
  K.fx = 0;
  try {
    K.validate("cam.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cam.json: focal lengths fx, fy must be positive and below 1e6 px, got fx=0.000000 fy=1000.000000");
  }
  K = CameraIntrinsics{};
  K.width = 0;
  EXPECT_THROW(K.validate("x"), InputError);
  K = CameraIntrinsics{};
  K.cx = 5000;
  EXPECT_THROW(K.validate("x"), InputError);
}

TEST(DepthImageTest, Png16RoundTripIsExactAtTheQuantizationStep) {
  const auto dir = depth_temp_dir("binpick_test_depth");
  DepthImage image(64, 48);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u)
      if ((u + v) % 7 != 0) image.at(u, v) = 0.8f + 0.0013f * u + 0.00071f * v;
  const double scale = 0.1;  // mm per unit
  write_depth_png(image, dir / "d.png", scale);
  const DepthImage back = read_depth_png(dir / "d.png", scale);
  ASSERT_EQ(back.width, 64);
  ASSERT_EQ(back.height, 48);
  for (std::size_t i = 0; i < image.depth.size(); ++i) {
    if (!std::isfinite(image.depth[i])) {
      EXPECT_TRUE(std::isnan(back.depth[i]));
      continue;
    }
    EXPECT_LE(std::abs(back.depth[i] - image.depth[i]), 0.5 * scale / 1000.0 + 1e-7);
    // Quantized values survive exactly.
    EXPECT_FLOAT_EQ(back.depth[i], static_cast<float>(std::round(image.depth[i] * 1000.0 / scale) * scale / 1000.0));
  }
  // Writing the read image again gives the same pixels.
  write_depth_png(back, dir / "d2.png", scale);
  const DepthImage again = read_depth_png(dir / "d2.png", scale);
  for (std::size_t i = 0; i < back.depth.size(); ++i)
    EXPECT_TRUE(again.depth[i] == back.depth[i] || (std::isnan(again.depth[i]) && std::isnan(back.depth[i])));
}

TEST(DepthImageTest, TooDeepForSixteenBits) {
  DepthImage image(2, 2);
  image.at(0, 0) = 100.0f;
  EXPECT_THROW(write_depth_png(image, depth_temp_dir("binpick_test_depth") / "deep.png", 0.1), InputError);
  EXPECT_FALSE(std::filesystem::exists(depth_temp_dir("binpick_test_depth") / "deep.png"));
}

TEST(DepthImageTest, CameraJsonRoundTripAndErrors) {
  const auto dir = depth_temp_dir("binpick_test_camera");
  Camera camera;
  camera.intrinsics.fx = 612.5;
  camera.X_WC = camera_pose_looking_down({0.1, 0.2, 1.0});
  write_camera_json(camera, 0.1, dir / "cam.json");
  const CameraFile back = read_camera_json(dir / "cam.json");
  EXPECT_DOUBLE_EQ(back.camera.intrinsics.fx, 612.5);
  EXPECT_DOUBLE_EQ(back.depth_scale_mm, 0.1);
  EXPECT_TRUE(back.camera.X_WC.isApprox(camera.X_WC));

  std::ofstream(dir / "unknown.json") << R"({"fx":1,"fy":1,"cx":0,"cy":0,"width":1,"height":1,"focal":3})";
  try {
    (void)read_camera_json(dir / "unknown.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "unknown.json").string() +
                                         ": unknown key 'focal' (expected fx, fy, cx, cy, width, height, depth_scale, X_WC)");
  }
  std::ofstream(dir / "broken.json") << "{\"fx\": ";
  EXPECT_THROW((void)read_camera_json(dir / "broken.json"), InputError);
  std::ofstream(dir / "missing.json") << R"({"fx":1,"fy":1,"cx":0,"cy":0,"width":1})";
  try {
    (void)read_camera_json(dir / "missing.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "missing.json").string() + ": missing key 'height'");
  }
}

TEST(DepthImageTest, SizeMismatchWithCamera) {
  const auto dir = depth_temp_dir("binpick_test_camera");
  DepthImage image(10, 10);
  write_depth_png(image, dir / "small.png", 1.0);
  CameraFile camera;  // 640x480
  try {
    (void)read_depth_with_camera(dir / "small.png", camera);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "small.png").string() + ": image is 10x10 but the camera says 640x480");
  }
}

TEST(DepthImageTest, PlyRoundTripThroughTheCamera) {
  const auto dir = depth_temp_dir("binpick_test_ply");
  Camera camera;
  camera.intrinsics = CameraIntrinsics{40, 30, 50, 50, 19.5, 14.5};
  DepthImage image(40, 30);
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u)
      if (u != v) {
        image.at(u, v) = 1.0f + 0.01f * u;
      }
  write_ply(image, camera, dir / "c.ply");
  const DepthImage back = read_ply_as_depth(dir / "c.ply", camera);
  EXPECT_EQ(back.valid_count(), image.valid_count());
  for (std::size_t i = 0; i < image.depth.size(); ++i)
    if (std::isfinite(image.depth[i])) {
      EXPECT_NEAR(back.depth[i], image.depth[i], 1e-5);
    }
  std::ofstream(dir / "bad.ply") << "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n";
  EXPECT_THROW((void)read_ply_as_depth(dir / "bad.ply", camera), InputError);
}

TEST(DepthImageTest, PngReaderRejectsNonPngAndColour) {
  const auto dir = depth_temp_dir("binpick_test_png");
  std::ofstream(dir / "not.png") << "definitely not a png";
  int w = 0, h = 0;
  EXPECT_THROW((void)read_png_gray16(dir / "not.png", w, h), InputError);
  RgbImage rgb(4, 4, 10);
  write_png_rgb(rgb, dir / "rgb.png");
  EXPECT_THROW((void)read_png_gray16(dir / "rgb.png", w, h), InputError);
  DepthImage d(4, 4);
  write_depth_colormap_png(d, dir / "all_nan.png");  // no valid pixel: black image, no crash
  EXPECT_TRUE(std::filesystem::exists(dir / "all_nan.png"));
}

}  // namespace
}  // namespace binpick

namespace binpick {
namespace {

TEST(DepthImageRange, NearestAndFarthestValidDepthIgnoringNoReturn) {
  DepthImage image(3, 2);
  EXPECT_EQ(image.finite_range().first, std::numeric_limits<float>::infinity());
  image.at(0, 0) = 0.9f;
  image.at(2, 1) = 1.2f;
  image.at(1, 1) = 0.7f;
  const auto [lo, hi] = image.finite_range();
  EXPECT_EQ(lo, 0.7f);
  EXPECT_EQ(hi, 1.2f);
}

}  // namespace
}  // namespace binpick
