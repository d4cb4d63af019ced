// Ray casts and box overlap against the triangle tree, checked against brute force on a box and
// on a finely tessellated sphere.
#include "binpick/core/mesh_bvh.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace binpick {
namespace {

TriangleMesh sphere(double r, int rings, int segments) {
  TriangleMesh m;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      m.vertices.emplace_back(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th));
    }
  const auto v = [&](int i, int j) { return i * segments + (j % segments); };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      if (i > 0) m.triangles.emplace_back(v(i, j), v(i + 1, j), v(i, j + 1));
      if (i + 1 < rings) m.triangles.emplace_back(v(i, j + 1), v(i + 1, j), v(i + 1, j + 1));
    }
  return m;
}

TEST(MeshBvh, RayThroughABoxCrossesTwoFaces) {
  const MeshBvh bvh(make_box_mesh({0.02, 0.015, 0.01}));
  std::vector<RayHit> hits;
  bvh.ray_hits({-1, 0.001, 0.002}, {1, 0, 0}, 0.0, 10.0, hits);
  ASSERT_EQ(hits.size(), 2u);
  EXPECT_NEAR(hits[0].t, 1 - 0.02, 1e-12);
  EXPECT_NEAR(hits[1].t, 1 + 0.02, 1e-12);
  EXPECT_LT(bvh.mesh().face_normal(static_cast<std::size_t>(hits[0].triangle)).x(), -0.99);
  EXPECT_GT(bvh.mesh().face_normal(static_cast<std::size_t>(hits[1].triangle)).x(), 0.99);
  bvh.ray_hits({-1, 0.001, 0.002}, {1, 0, 0}, 0.0, 0.97, hits);  // stops short of the first face
  EXPECT_TRUE(hits.empty());
  bvh.ray_hits({-1, 0.05, 0.0}, {1, 0, 0}, 0.0, 10.0, hits);  // passes beside the box
  EXPECT_TRUE(hits.empty());
}

TEST(MeshBvh, RayHitsMatchBruteForceOnATessellatedSphere) {
  const TriangleMesh m = sphere(0.05, 40, 80);
  const MeshBvh bvh(m);
  std::vector<RayHit> hits;
  int tested = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d origin(0.1 * std::cos(k * 0.7), 0.1 * std::sin(k * 1.3), 0.1 * std::cos(k * 2.9));
    const Eigen::Vector3d dir = (Eigen::Vector3d(0.01 * std::sin(k), 0.02 * std::cos(3.0 * k), 0.0) - origin).normalized();
    bvh.ray_hits(origin, dir, 0.0, 1.0, hits);
    int brute = 0;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      // The plane hit, then inside-the-triangle by barycentric signs.
      const Eigen::Vector3d a = m.vertices[m.triangles[t][0]], b = m.vertices[m.triangles[t][1]],
                            c = m.vertices[m.triangles[t][2]];
      const Eigen::Vector3d n = (b - a).cross(c - a);
      const double den = n.dot(dir);
      if (std::abs(den) < 1e-18) continue;
      const double s = n.dot(a - origin) / den;
      if (s <= 0 || s >= 1) continue;
      const Eigen::Vector3d p = origin + s * dir;
      if (n.dot((b - a).cross(p - a)) >= 0 && n.dot((c - b).cross(p - b)) >= 0 && n.dot((a - c).cross(p - c)) >= 0) ++brute;
    }
    EXPECT_EQ(static_cast<int>(hits.size()), brute) << "ray " << k;
    for (std::size_t i = 1; i < hits.size(); ++i) EXPECT_LE(hits[i - 1].t, hits[i].t);
    tested += brute > 0 ? 1 : 0;
  }
  EXPECT_GT(tested, 150) << "most rays aim at the sphere";
}

TEST(MeshBvh, BoxOverlapNeedsAnInteriorPoint) {
  const MeshBvh bvh(make_box_mesh({0.02, 0.015, 0.01}));
  OrientedBox probe;
  probe.half_extents = Eigen::Vector3d(0.005, 0.005, 0.005);
  probe.X_AB.translation() = Eigen::Vector3d(0.024, 0, 0);  // 1 mm into the +x face
  EXPECT_TRUE(bvh.intersects(probe));
  probe.X_AB.translation() = Eigen::Vector3d(0.025, 0, 0);  // touching the face only
  EXPECT_FALSE(bvh.intersects(probe));
  probe.X_AB.translation() = Eigen::Vector3d(0.026, 0, 0);
  EXPECT_FALSE(bvh.intersects(probe));
  // Turned by 45° about z: its edge reaches sqrt(2) × 5 mm = 7.07 mm from its centre.
  probe.X_AB.linear() = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  probe.X_AB.translation() = Eigen::Vector3d(0.0265, 0, 0);
  EXPECT_TRUE(bvh.intersects(probe));
  probe.X_AB.translation() = Eigen::Vector3d(0.0275, 0, 0);
  EXPECT_FALSE(bvh.intersects(probe));
  // A box wholly inside the solid meets no triangle: overlap is with the surface.
  probe.X_AB = Pose::Identity();
  probe.half_extents = Eigen::Vector3d(0.001, 0.001, 0.001);
  EXPECT_FALSE(bvh.intersects(probe));
}

TEST(MeshBvh, TriangleBoxSeparatingAxes) {
  const Eigen::Vector3d h(1, 1, 1);
  // Across the corner (1, 1, 1), where x + y + z = 3: only the triangle's normal separates them.
  EXPECT_TRUE(triangle_overlaps_box({2.9, 0, 0}, {0, 2.9, 0}, {0, 0, 2.9}, h));
  EXPECT_FALSE(triangle_overlaps_box({3.1, 0, 0}, {0, 3.1, 0}, {0, 0, 3.1}, h));  // beyond the corner (1,1,1)
  EXPECT_TRUE(triangle_overlaps_box({-5, -5, 0}, {5, -5, 0}, {0, 5, 0}, h));      // a big one through the middle
  EXPECT_FALSE(triangle_overlaps_box({1, -5, -5}, {1, 5, -5}, {1, 0, 5}, h));     // lying on the face x = 1
  // Beside an edge of the box, separated only by an edge-cross-edge axis: the segment from
  // (2, 0, -5) to (0, 2, 5) passes the edge x = y = 1 at x + y = 2 without entering.
  EXPECT_FALSE(triangle_overlaps_box({2.05, 0, -5}, {0, 2.05, 5}, {3, 3, 0}, h));
  EXPECT_TRUE(triangle_overlaps_box({1.95, 0, -5}, {0, 1.95, 5}, {3, 3, 0}, h));
}

}  // namespace
}  // namespace binpick
