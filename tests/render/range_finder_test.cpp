// Ideal rendering: exact depth on planes, back-projection onto meshes, labels, visibility, the
// defined behaviour for empty scenes, bad intrinsics, bad instances and a camera inside a solid,
// and the two GL back ends (OSMesa, EGL) giving the same images.
#include "binpick/render/range_finder.hpp"

#include "../../render/src/gl_context.hpp"
#include "binpick/core/error.hpp"
#include "render_test_util.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

namespace binpick {
namespace {

using test::all_effects_off;
using test::camera_above;
using test::default_intrinsics;

// A thin, wide box whose top face is the plane z_O = 0 (the box lies below it).
TriangleMesh range_plane_slab() {
  TriangleMesh m = make_box_mesh({2.0, 2.0, 0.01});
  Pose X = Pose::Identity();
  X.translation() = Eigen::Vector3d(0, 0, -0.01);
  return m.transformed(X);
}

TEST(RangeFinder, PlaneAtKnownDistanceRendersExactDepth) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(range_plane_slab());
  const double height = 0.85;
  const Frame f = rf.render({{slab, 1, Pose::Identity()}}, camera_above(height));
  ASSERT_EQ(f.depth.width, 640);
  ASSERT_EQ(f.depth.height, 480);
  double max_err = 0.0;
  for (std::size_t i = 0; i < f.depth.depth.size(); ++i) {
    ASSERT_TRUE(std::isfinite(f.depth.depth[i])) << "pixel " << i;
    max_err = std::max(max_err, std::abs(f.depth.depth[i] - height));
    ASSERT_EQ(f.label.label[i], 1);
    // World +z (the plane's outward normal) is camera -z.
    ASSERT_NEAR(f.normals_C[i].z(), -1.0f, 1e-5f);
  }
  EXPECT_LT(max_err, 1e-4);
  EXPECT_LT(max_err, 1e-5) << "float z should be far better than the 0.1 mm requirement";
}

TEST(RangeFinder, TiltedPlaneMatchesRayPlaneIntersection) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const int slab = rf.add_mesh(range_plane_slab());
  const Pose X_WO = pose_from_xyz_rpy({0.03, -0.02, 0.1}, {0.5, -0.3, 0.2});
  const Pose X_WC = camera_above(1.0);
  const Frame f = rf.render({{slab, 3, X_WO}}, X_WC);
  const Pose X_CO = X_WC.inverse() * X_WO;
  const Eigen::Vector3d n_C = X_CO.linear().col(2);
  const Eigen::Vector3d q_C = X_CO.translation();
  const CameraIntrinsics K = default_intrinsics();
  double max_err = 0.0;
  int valid = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      if (!f.depth.valid(u, v)) continue;
      ++valid;
      const Eigen::Vector3d ray((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const double z = n_C.dot(q_C) / n_C.dot(ray);
      max_err = std::max(max_err, std::abs(f.depth.at(u, v) - z));
      const Eigen::Vector3f n = f.normals_C[static_cast<std::size_t>(v) * K.width + u];
      ASSERT_NEAR((n.cast<double>() - n_C).norm(), 0.0, 1e-5);
    }
  }
  EXPECT_EQ(valid, K.width * K.height);
  EXPECT_LT(max_err, 1e-4);
}

TEST(RangeFinder, BackProjectedDepthLandsOnTheBoxSurface) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const Eigen::Vector3d half(0.03, 0.02, 0.015);
  const int box = rf.add_mesh(make_box_mesh(half));
  const Pose X_WO = pose_from_xyz_rpy({0.02, -0.01, 0.08}, {0.4, 0.7, -0.9});
  const Pose X_WC = camera_above(1.0);
  const Frame f = rf.render({{box, 1, X_WO}}, X_WC);
  const CameraIntrinsics K = default_intrinsics();
  int box_pixels = 0, floor_pixels = 0;
  double max_box = 0.0, max_floor = 0.0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      if (!f.depth.valid(u, v)) continue;
      const Eigen::Vector3d p_W = X_WC * K.back_project(u, v, f.depth.at(u, v));
      if (f.label.at(u, v) == 1) {
        ++box_pixels;
        const Eigen::Vector3d p_O = X_WO.inverse() * p_W;
        const double sd = (p_O.cwiseAbs() - half).maxCoeff();  // 0 on the surface of the box
        max_box = std::max(max_box, std::abs(sd));
      } else if (std::abs(p_W.x()) < 0.19 && std::abs(p_W.y()) < 0.14 && p_W.z() < 0.05) {
        ++floor_pixels;
        max_floor = std::max(max_floor, std::abs(p_W.z()));
      }
    }
  }
  EXPECT_GT(box_pixels, 1000);  // ~0.06 m x 0.04 m at 0.92 m, f = 1000 px
  EXPECT_GT(floor_pixels, 50000);
  EXPECT_LT(max_box, 1e-4);
  EXPECT_LT(max_floor, 1e-4);
}

TEST(RangeFinder, BinIsDrawnWithLabelZeroAndOutsideIsNoReturn) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const Frame f = rf.render({}, camera_above(1.0));
  EXPECT_NEAR(f.depth.at(320, 240), 1.0, 1e-5);  // bin floor
  EXPECT_EQ(f.label.at(320, 240), 0);
  EXPECT_FALSE(f.depth.valid(0, 0));  // 0.32 m off-axis on the floor: beyond the 0.21 m outer wall
  EXPECT_FALSE(f.depth.valid(639, 479));
  // Top of the +x wall (inner face at x = 0.2, top at z = 0.2, depth 0.8): u = 319.5 + 1000 * 0.205 / 0.8.
  EXPECT_NEAR(f.depth.at(576, 240), 0.8, 1e-5);
}

TEST(RangeFinder, EmptySceneIsAllNaN) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  rf.set_draw_bin(false);
  const Frame f = rf.render({}, camera_above(1.0));
  EXPECT_EQ(f.depth.valid_count(), 0u);
  Rng rng(7);
  SensorParams light;  // light-section defaults, everything on
  const DepthImage sensed = rf.sense(f, {}, camera_above(1.0), light, rng);
  EXPECT_EQ(sensed.valid_count(), 0u);

  // With the bin, but looking up at the sky.
  RangeFinder rf2(default_intrinsics(), BinParams{});
  Pose X_WC = Pose::Identity();
  X_WC.translation() = Eigen::Vector3d(0, 0, 1.0);  // camera z = world +z: looking up
  const Frame up = rf2.render({}, X_WC);
  EXPECT_EQ(up.depth.valid_count(), 0u);
  for (const auto l : up.label.label) ASSERT_EQ(l, 0);
  for (const auto& n : up.normals_C) ASSERT_EQ(n, Eigen::Vector3f::Zero());
}

TEST(RangeFinder, BadIntrinsicsThrowInputError) {
  auto with = [](auto edit) {
    CameraIntrinsics K;
    edit(K);
    return K;
  };
  const BinParams bin;
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.fx = 0; }), bin), InputError);
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.fy = -5; }), bin), InputError);
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.fx = std::nan(""); }), bin), InputError);
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.fx = 1e12; }), bin), InputError);
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.width = 0; }), bin), InputError);
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.height = -3; }), bin), InputError);
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.width = 100000; }), bin), InputError);
  EXPECT_THROW(RangeFinder(with([](CameraIntrinsics& K) { K.cx = 5000; }), bin), InputError);
  BinParams bad_bin;
  bad_bin.wall_thickness = 0.0;
  EXPECT_THROW(RangeFinder(CameraIntrinsics{}, bad_bin), InputError);
}

TEST(RangeFinder, BadMeshesAndInstancesThrowInputError) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  EXPECT_THROW(rf.add_mesh(TriangleMesh{}), InputError);
  TriangleMesh bad = make_box_mesh({0.01, 0.01, 0.01});
  bad.triangles[3] = Eigen::Vector3i(0, 1, 99);
  EXPECT_THROW(rf.add_mesh(bad), InputError);
  TriangleMesh nan_mesh = make_box_mesh({0.01, 0.01, 0.01});
  nan_mesh.vertices[0].x() = std::nan("");
  EXPECT_THROW(rf.add_mesh(nan_mesh), InputError);

  const int box = rf.add_mesh(make_box_mesh({0.01, 0.01, 0.01}));
  EXPECT_EQ(rf.mesh_count(), 1);
  const Pose X_WC = camera_above(1.0);
  EXPECT_THROW((void)rf.render({{box + 1, 1, Pose::Identity()}}, X_WC), InputError);
  EXPECT_THROW((void)rf.render({{-1, 1, Pose::Identity()}}, X_WC), InputError);
  EXPECT_THROW((void)rf.render({{box, 70000, Pose::Identity()}}, X_WC), InputError);
  Pose nan_pose = Pose::Identity();
  nan_pose.translation().x() = std::nan("");
  EXPECT_THROW((void)rf.render({{box, 1, nan_pose}}, X_WC), InputError);
  EXPECT_THROW((void)rf.render({}, nan_pose), InputError);
  Pose scaled = Pose::Identity();
  scaled.linear() *= 2.0;
  EXPECT_THROW((void)rf.render({{box, 1, scaled}}, X_WC), InputError);
}

TEST(RangeFinder, CameraInsideAnObjectSeesNothing) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.2, 0.2, 0.2}));
  Pose X_WO = Pose::Identity();
  X_WO.translation() = Eigen::Vector3d(0, 0, 1.0);  // the camera sits at the box centre
  const Pose X_WC = camera_above(1.0);
  const Frame f = rf.render({{box, 5, X_WO}}, X_WC);
  EXPECT_EQ(f.depth.valid_count(), 0u);
  for (const auto l : f.label.label) ASSERT_EQ(l, 5);  // what blocks the view is that object
  Rng rng(3);
  const DepthImage sensed = rf.sense(f, {{box, 5, X_WO}}, X_WC, SensorParams{}, rng);
  EXPECT_EQ(sensed.valid_count(), 0u);
  const auto vis = rf.visibility(f, {{box, 5, X_WO}}, X_WC);
  ASSERT_EQ(vis.size(), 1u);
  EXPECT_EQ(vis[0].visible_pixels, 640u * 480u);
}

TEST(RangeFinder, VisibilityCountsOcclusionAgainstAnUnoccludedRender) {
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.04, 0.04, 0.01}));
  const Pose X_WC = camera_above(1.0);
  const Pose lower = pose_from_xyz_rpy({-0.1, 0.0, 0.01}, {0, 0, 0});
  const Pose upper = pose_from_xyz_rpy({-0.06, 0.0, 0.05}, {0, 0, 0});    // covers the +x half of `lower`
  const Pose alone = pose_from_xyz_rpy({0.1, 0.05, 0.011}, {0, 0, 0.3});  // 1 mm clear: no z-fight with the floor
  const Pose buried = pose_from_xyz_rpy({0.1, -0.08, -0.05}, {0, 0, 0});  // below the floor
  const std::vector<RenderInstance> inst = {{box, 1, lower}, {box, 2, upper}, {box, 3, alone}, {box, 4, buried}};
  const auto vis = rf.visibility(inst, X_WC);
  ASSERT_EQ(vis.size(), 4u);
  EXPECT_EQ(vis[0].label, 1);
  // Lower top face spans x in [-0.14, -0.06] at depth 0.98; the upper box hides x > -0.1 * 0.98/0.94 ... in
  // image terms: visible u < 319.5 + 1000 * (-0.10) / 0.94 against the lower face's u in [176.6, 258.3].
  const double u_lo = 319.5 - 140.0 / 0.98, u_hi = 319.5 - 60.0 / 0.98, u_cut = 319.5 - 100.0 / 0.94;
  EXPECT_NEAR(vis[0].fraction, (u_cut - u_lo) / (u_hi - u_lo), 0.03);
  EXPECT_DOUBLE_EQ(vis[1].fraction, 1.0);
  EXPECT_DOUBLE_EQ(vis[2].fraction, 1.0);
  EXPECT_GT(vis[2].unoccluded_pixels, 5000u);
  EXPECT_EQ(vis[3].visible_pixels, 0u);
  EXPECT_GT(vis[3].unoccluded_pixels, 1000u);
  EXPECT_DOUBLE_EQ(vis[3].fraction, 0.0);
}

TEST(RangeFinder, UnoccludedCountsMatchAFullRenderOfTheObjectAlone) {
  // visibility() renders each object only inside its projected bounding box; the counts must equal
  // those of a full-image render, also for objects cut by the image border or close to the camera.
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.05, 0.03, 0.02}));
  const Pose X_WC = camera_above(1.0);
  const std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({0.33, 0.0, 0.1}, {0.2, 0.1, 0.3})},
                                            {box, 2, pose_from_xyz_rpy({0.0, -0.25, 0.3}, {1.0, 0.2, 0.0})},
                                            {box, 3, pose_from_xyz_rpy({0.0, 0.0, 0.97}, {0.0, 0.0, 0.5})},
                                            {box, 4, pose_from_xyz_rpy({2.0, 0.0, 0.1}, {0, 0, 0})}};
  const auto vis = rf.visibility(inst, X_WC);
  RangeFinder alone(default_intrinsics(), BinParams{});
  alone.set_draw_bin(false);
  const int box2 = alone.add_mesh(make_box_mesh({0.05, 0.03, 0.02}));
  for (std::size_t i = 0; i < inst.size(); ++i) {
    const Frame f = alone.render({{box2, inst[i].label, inst[i].X_WO}}, X_WC);
    std::size_t n = 0;
    for (const auto l : f.label.label) n += (l == inst[i].label) ? 1 : 0;
    EXPECT_EQ(vis[i].unoccluded_pixels, n) << "instance " << i;
  }
  EXPECT_GT(vis[0].unoccluded_pixels, 0u);
  EXPECT_EQ(vis[3].unoccluded_pixels, 0u);  // outside the field of view
  EXPECT_EQ(vis[3].fraction, 0.0);
}

TEST(RangeFinder, SilhouettesAreTheFullRendersOfEachObjectAlone) {
  // Pixel for pixel what a full-image render of the object alone covers, whether or not
  // visibility() has drawn it before; the visible pixels of each label lie inside.
  RangeFinder rf(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.05, 0.03, 0.02}));
  const Pose X_WC = camera_above(1.0);
  const std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({0.33, 0.0, 0.1}, {0.2, 0.1, 0.3})},
                                            {box, 2, pose_from_xyz_rpy({0.3, 0.02, 0.13}, {1.0, 0.2, 0.0})},
                                            {box, 3, pose_from_xyz_rpy({2.0, 0.0, 0.1}, {0, 0, 0})}};
  const Frame scene = rf.render(inst, X_WC);
  RangeFinder alone(default_intrinsics(), BinParams{});
  alone.set_draw_bin(false);
  const int box2 = alone.add_mesh(make_box_mesh({0.05, 0.03, 0.02}));
  for (const bool after_visibility : {false, true}) {
    if (after_visibility) (void)rf.visibility(scene, inst, X_WC);
    RangeFinder fresh(default_intrinsics(), BinParams{});
    RangeFinder& r = after_visibility ? rf : fresh;
    if (!after_visibility) (void)fresh.add_mesh(make_box_mesh({0.05, 0.03, 0.02}));
    const auto s = r.silhouettes(inst, X_WC);
    ASSERT_EQ(s.size(), inst.size());
    for (std::size_t i = 0; i < inst.size(); ++i) {
      const Frame f = alone.render({{box2, inst[i].label, inst[i].X_WO}}, X_WC);
      std::size_t differ = 0, visible_outside = 0, covered = 0;
      for (int v = 0; v < f.label.height; ++v)
        for (int u = 0; u < f.label.width; ++u) {
          const bool want = f.label.at(u, v) == inst[i].label;
          differ += want != s[i].at(u, v);
          covered += s[i].at(u, v);
          visible_outside += scene.label.at(u, v) == inst[i].label && !s[i].at(u, v);
        }
      EXPECT_EQ(differ, 0u) << "instance " << i << (after_visibility ? " after visibility()" : "");
      EXPECT_EQ(visible_outside, 0u) << "instance " << i;
      if (i < 2) EXPECT_GT(covered, 0u);
    }
    EXPECT_EQ(s[2].width * s[2].height, 0) << "outside the field of view: an empty window";
  }
}

TEST(RangeFinder, RememberedUnoccludedCountsFollowMovedObjectsAndCameras) {
  // Counts of unmoved objects are remembered between calls; a moved object or camera must get the
  // count of a fresh range finder, never the stale one.
  RangeFinder rf(default_intrinsics(), BinParams{});
  RangeFinder fresh(default_intrinsics(), BinParams{});
  const int box = rf.add_mesh(make_box_mesh({0.05, 0.03, 0.02}));
  const int box_fresh = fresh.add_mesh(make_box_mesh({0.05, 0.03, 0.02}));
  std::vector<RenderInstance> inst = {{box, 1, pose_from_xyz_rpy({0.05, 0.0, 0.1}, {0.2, 0.1, 0.3})},
                                      {box, 2, pose_from_xyz_rpy({-0.1, 0.05, 0.05}, {0.0, 0.0, 0.0})}};
  auto counts_fresh = [&](const std::vector<RenderInstance>& in, const Pose& X_WC) {
    std::vector<RenderInstance> copy = in;
    for (auto& r : copy) r.mesh = box_fresh;
    std::vector<std::size_t> n;
    for (const auto& v : fresh.visibility(copy, X_WC)) n.push_back(v.unoccluded_pixels);
    return n;
  };
  auto counts = [&](const std::vector<RenderInstance>& in, const Pose& X_WC) {
    std::vector<std::size_t> n;
    for (const auto& v : rf.visibility(in, X_WC)) n.push_back(v.unoccluded_pixels);
    return n;
  };
  const Pose X_WC = camera_above(1.0);
  const auto first = counts(inst, X_WC);
  EXPECT_EQ(counts(inst, X_WC), first);
  EXPECT_EQ(first, counts_fresh(inst, X_WC));
  inst[0].X_WO = pose_from_xyz_rpy({0.05, 0.0, 0.3}, {1.2, 0.1, 0.3});  // nearer and on its side
  const auto moved = counts(inst, X_WC);
  EXPECT_NE(moved[0], first[0]);
  EXPECT_EQ(moved[1], first[1]);
  EXPECT_EQ(moved, counts_fresh(inst, X_WC));
  const Pose higher = camera_above(1.5);
  EXPECT_EQ(counts(inst, higher), counts_fresh(inst, higher));
  EXPECT_LT(counts(inst, higher)[1], first[1]);
}

TEST(RangeFinder, TwoRangeFindersInterleavedGiveTheSameImages) {
  RangeFinder a(default_intrinsics(), BinParams{});
  CameraIntrinsics small;
  small.width = 160;
  small.height = 120;
  small.fx = small.fy = 250;
  small.cx = 79.5;
  small.cy = 59.5;
  RangeFinder b(small, BinParams{});
  const int box_a = a.add_mesh(make_box_mesh({0.03, 0.02, 0.01}));
  const int box_b = b.add_mesh(make_box_mesh({0.03, 0.02, 0.01}));
  const Pose X_WO = pose_from_xyz_rpy({0.0, 0.0, 0.05}, {0.2, 0.1, 0.3});
  const Frame fa1 = a.render({{box_a, 1, X_WO}}, camera_above());
  const Frame fb = b.render({{box_b, 1, X_WO}}, camera_above());
  {
    RangeFinder c(small, BinParams{});  // created, used and destroyed between two renders of `a`
    (void)c.render({}, camera_above());
  }
  const Frame fa2 = a.render({{box_a, 1, X_WO}}, camera_above());
  EXPECT_EQ(fb.depth.width, 160);
  EXPECT_NEAR(fb.depth.at(80, 60), 1.0 - 0.05 - 0.01, 2e-3);
  ASSERT_EQ(fa1.depth.depth.size(), fa2.depth.depth.size());
  EXPECT_EQ(0, std::memcmp(fa1.depth.depth.data(), fa2.depth.depth.data(), fa1.depth.depth.size() * sizeof(float)));
}

// The same surface with every triangle on its own vertices: not closed by index, so never culled.
TriangleMesh unwelded(const TriangleMesh& m) {
  TriangleMesh out;
  for (const auto& t : m.triangles) {
    const int base = static_cast<int>(out.vertices.size());
    for (int k = 0; k < 3; ++k) out.vertices.push_back(m.vertices[static_cast<std::size_t>(t[k])]);
    out.triangles.emplace_back(base, base + 1, base + 2);
  }
  return out;
}

TEST(RangeFinder, CullingBackFacesOfClosedMeshesChangesNoPixel) {
  // Closed meshes seen from outside are drawn with back faces culled; the images (depth, labels,
  // normals, sensed depth, visibility) must be bit-identical to drawing every face. Includes the
  // project casting, an object nearly touching the camera (no culling there) and the bin.
  const TriangleMesh casting = load_mesh(std::string(BINPICK_SOURCE_DIR) + "/models/casting/casting.stl");
  const TriangleMesh box = make_box_mesh({0.05, 0.03, 0.02});
  ASSERT_TRUE(casting.is_watertight());
  ASSERT_TRUE(box.is_watertight());
  RangeFinder culled(default_intrinsics(), BinParams{});
  RangeFinder full(default_intrinsics(), BinParams{});
  const int c1 = culled.add_mesh(casting), b1 = culled.add_mesh(box);
  const int c2 = full.add_mesh(unwelded(casting)), b2 = full.add_mesh(unwelded(box));
  ASSERT_EQ(c1, c2);
  ASSERT_EQ(b1, b2);
  std::vector<RenderInstance> inst;
  for (int i = 0; i < 12; ++i) {
    const double a = 0.7 * i;
    inst.push_back({i % 2 ? b1 : c1, i + 1,
                    pose_from_xyz_rpy({0.12 * std::cos(a), 0.09 * std::sin(a), 0.03 + 0.01 * i}, {a, 0.5 * a, 1.3 * a})});
  }
  // 3 cm below the camera (inside the no-cull margin), over the right part of the image.
  inst.push_back({b1, 13, pose_from_xyz_rpy({0.03, 0.0, 0.95}, {0.0, 0.0, 0.0})});
  const Pose X_WC = camera_above(1.0);
  const Frame a = culled.render(inst, X_WC), b = full.render(inst, X_WC);
  ASSERT_EQ(0, std::memcmp(a.depth.depth.data(), b.depth.depth.data(), a.depth.depth.size() * sizeof(float)));
  EXPECT_EQ(a.label.label, b.label.label);
  EXPECT_EQ(0, std::memcmp(a.normals_C.data(), b.normals_C.data(), a.normals_C.size() * sizeof(Eigen::Vector3f)));
  Rng r1(5), r2(5);
  const DepthImage sa = culled.sense(a, inst, X_WC, SensorParams{}, r1), sb = full.sense(b, inst, X_WC, SensorParams{}, r2);
  EXPECT_EQ(0, std::memcmp(sa.depth.data(), sb.depth.data(), sa.depth.size() * sizeof(float)));
  const auto va = culled.visibility(a, inst, X_WC), vb = full.visibility(b, inst, X_WC);
  for (std::size_t i = 0; i < inst.size(); ++i) EXPECT_EQ(va[i].unoccluded_pixels, vb[i].unoccluded_pixels) << i;
  EXPECT_GT(a.depth.valid_count(), 1000u);
}

// The bin and twelve boxes and castings at varied poses, some touching, one near the camera.
std::vector<RenderInstance> varied_scene(RangeFinder& rf) {
  const int box = rf.add_mesh(make_box_mesh({0.04, 0.03, 0.02}));
  const int casting = rf.add_mesh(load_mesh(std::string(BINPICK_SOURCE_DIR) + "/models/casting/casting.stl"));
  std::vector<RenderInstance> inst;
  for (int i = 0; i < 12; ++i) {
    const double a = 0.7 * i;
    inst.push_back({i % 2 ? box : casting, i + 1,
                    pose_from_xyz_rpy({0.12 * std::cos(a), 0.09 * std::sin(a), 0.03 + 0.01 * i}, {a, 0.5 * a, 1.3 * a})});
  }
  return inst;
}

constexpr const char* kNoSurfaceless = "libEGL here has no EGL_MESA_platform_surfaceless (Debian: libegl-mesa0)";

TEST(RangeFinder, EglAndOsMesaBackEndsGiveTheSameImages) {
  if (!render_backend_available(RenderBackend::kOsMesa)) GTEST_SKIP() << "this build has no OSMesa back end to compare with";
  if (!render_detail::egl_surfaceless_platform_present()) GTEST_SKIP() << kNoSurfaceless;
  RangeFinder osmesa(default_intrinsics(), BinParams{}, RenderBackend::kOsMesa);
  RangeFinder egl(default_intrinsics(), BinParams{}, RenderBackend::kEgl);
  EXPECT_EQ(osmesa.backend(), RenderBackend::kOsMesa);
  EXPECT_EQ(egl.backend(), RenderBackend::kEgl);
  const std::vector<RenderInstance> inst = varied_scene(osmesa);
  ASSERT_EQ(varied_scene(egl).size(), inst.size());
  const Pose X_WC = camera_above(1.0);
  const Frame a = osmesa.render(inst, X_WC), b = egl.render(inst, X_WC);
  std::size_t both = 0, only_one = 0;
  double max_diff = 0.0;
  for (std::size_t i = 0; i < a.depth.depth.size(); ++i) {
    const bool va = std::isfinite(a.depth.depth[i]), vb = std::isfinite(b.depth.depth[i]);
    if (va && vb) {
      ++both;
      max_diff = std::max(max_diff, std::abs(static_cast<double>(a.depth.depth[i]) - b.depth.depth[i]));
    } else if (va != vb) {
      ++only_one;
    }
  }
  EXPECT_GT(both, 200000u);
  EXPECT_EQ(only_one, 0u);
  EXPECT_LE(max_diff, 1e-5) << "metres";
  EXPECT_EQ(a.label.label, b.label.label);
  // The emitter pass and the sensor model on top: the same seed, the same image.
  Rng r1(3), r2(3);
  const DepthImage sa = osmesa.sense(a, inst, X_WC, SensorParams{}, r1), sb = egl.sense(b, inst, X_WC, SensorParams{}, r2);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < sa.depth.size(); ++i)
    differ += (std::isfinite(sa.depth[i]) != std::isfinite(sb.depth[i]) ||
               (std::isfinite(sa.depth[i]) && std::abs(sa.depth[i] - sb.depth[i]) > 1e-5))
                  ? 1
                  : 0;
  EXPECT_EQ(differ, 0u);
  const auto vis_a = osmesa.visibility(a, inst, X_WC), vis_b = egl.visibility(b, inst, X_WC);
  for (std::size_t i = 0; i < inst.size(); ++i) EXPECT_EQ(vis_a[i].unoccluded_pixels, vis_b[i].unoccluded_pixels) << i;
}

TEST(RangeFinder, BackEndsInterleavedOnOneThreadGiveTheirOwnImages) {
  // Switching between contexts of both back ends rebinds each before use.
  if (!render_backend_available(RenderBackend::kOsMesa)) GTEST_SKIP() << "this build has no OSMesa back end";
  if (!render_detail::egl_surfaceless_platform_present()) GTEST_SKIP() << kNoSurfaceless;
  RangeFinder osmesa(default_intrinsics(), BinParams{}, RenderBackend::kOsMesa);
  RangeFinder egl(default_intrinsics(), BinParams{}, RenderBackend::kEgl);
  const std::vector<RenderInstance> inst = varied_scene(osmesa);
  (void)varied_scene(egl);
  const Pose near = camera_above(0.8), far = camera_above(1.1);
  const Frame alone = osmesa.render(inst, near);
  for (int round = 0; round < 3; ++round) {
    const Frame e = egl.render(inst, far);
    const Frame o = osmesa.render(inst, near);
    EXPECT_EQ(0, std::memcmp(o.depth.depth.data(), alone.depth.depth.data(), o.depth.depth.size() * sizeof(float))) << round;
    EXPECT_GT(e.depth.valid_count(), 100000u);
  }
}

TEST(RangeFinder, RenderBackendNamesAreParsed) {
  EXPECT_EQ(parse_render_backend("egl"), RenderBackend::kEgl);
  const RenderBackend fallback = render_backend_available(RenderBackend::kOsMesa) ? RenderBackend::kOsMesa : RenderBackend::kEgl;
  EXPECT_EQ(parse_render_backend(nullptr), fallback);
  EXPECT_EQ(parse_render_backend(""), fallback);
  if (render_backend_available(RenderBackend::kOsMesa)) {
    EXPECT_EQ(parse_render_backend("osmesa"), RenderBackend::kOsMesa);
  }
  EXPECT_STREQ(to_string(RenderBackend::kEgl), "egl");
  EXPECT_STREQ(to_string(RenderBackend::kOsMesa), "osmesa");
  try {
    (void)parse_render_backend("vulkan");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "environment variable BINPICK_RENDER_BACKEND: expected osmesa or egl, got 'vulkan'");
  }
}

TEST(RangeFinder, BinMeshIsClosedAndSized) {
  const TriangleMesh bin = make_bin_mesh(BinParams{});
  const Aabb box = bin.bounding_box();
  EXPECT_NEAR(box.min.x(), -0.21, 1e-12);
  EXPECT_NEAR(box.max.y(), 0.16, 1e-12);
  EXPECT_NEAR(box.min.z(), -0.01, 1e-12);
  EXPECT_NEAR(box.max.z(), 0.2, 1e-12);
  BinParams bad;
  bad.inner_size.x() = -1;
  EXPECT_THROW(make_bin_mesh(bad), InputError);
}

}  // namespace
}  // namespace binpick
