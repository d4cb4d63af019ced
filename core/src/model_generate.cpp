// The project's own object models, built from exact geometry: `block` (the paper's Fig. 4
// simulation object) and `casting` (the §8 experiment object), with their convex parts.
#include "binpick/core/model_io.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/grasp_synthesis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace binpick {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Half-space n·x ≤ d.
struct HalfSpace {
  Eigen::Vector3d n;
  double d;
};

HalfSpace through(const Eigen::Vector3d& n, const Eigen::Vector3d& p) { return {n.normalized(), n.normalized().dot(p)}; }

using Polygon = std::vector<Eigen::Vector3d>;

Polygon clip(const Polygon& poly, const HalfSpace& h) {
  Polygon out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector3d& a = poly[i];
    const Eigen::Vector3d& b = poly[(i + 1) % poly.size()];
    const double da = h.n.dot(a) - h.d, db = h.n.dot(b) - h.d;
    if (da <= 0) out.push_back(a);
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  Polygon clean;
  for (const auto& p : out)
    if (clean.empty() || (p - clean.back()).norm() > 1e-12) clean.push_back(p);
  while (clean.size() > 1 && (clean.front() - clean.back()).norm() <= 1e-12) clean.pop_back();
  return clean;
}

double polygon_area(const Polygon& p, const Eigen::Vector3d& n) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) s += p[i].cross(p[(i + 1) % p.size()]);
  return 0.5 * s.dot(n);
}

// The faces of the convex polyhedron ∩ halfspaces, each a polygon counter-clockwise seen from
// outside; faces[i] belongs to halfspace i. Every halfspace must contribute a real face.
std::vector<Polygon> convex_faces(const std::vector<HalfSpace>& hs, const std::string& what) {
  std::vector<Polygon> faces;
  for (std::size_t i = 0; i < hs.size(); ++i) {
    const Eigen::Vector3d n = hs[i].n, u = any_orthogonal(n), v = n.cross(u), c = n * hs[i].d;
    const double big = 1.0;
    Polygon poly{c - big * u - big * v, c + big * u - big * v, c + big * u + big * v, c - big * u + big * v};
    for (std::size_t j = 0; j < hs.size() && !poly.empty(); ++j)
      if (j != i) poly = clip(poly, hs[j]);
    if (poly.size() < 3 || polygon_area(poly, n) < 1e-7)
      throw std::logic_error(what + ": half-space " + std::to_string(i) + " makes no face");
    faces.push_back(poly);
  }
  return faces;
}

void add_polygon_fan(TriangleMesh& m, const Polygon& poly) {
  const int base = static_cast<int>(m.vertices.size());
  for (const auto& p : poly) m.vertices.push_back(p);
  for (std::size_t k = 1; k + 1 < poly.size(); ++k)
    m.triangles.emplace_back(base, base + static_cast<int>(k), base + static_cast<int>(k + 1));
}

TriangleMesh mesh_of_faces(const std::vector<Polygon>& faces, std::size_t skip = static_cast<std::size_t>(-1)) {
  TriangleMesh m;
  for (std::size_t i = 0; i < faces.size(); ++i)
    if (i != skip) add_polygon_fan(m, faces[i]);
  m.weld(1e-9);
  return m;
}

// Ear clipping of a simple counter-clockwise 2-D polygon; triangles as index triples.
std::vector<Eigen::Vector3i> ear_clip(const std::vector<Eigen::Vector2d>& p) {
  std::vector<int> idx(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) idx[i] = static_cast<int>(i);
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  };
  std::vector<Eigen::Vector3i> tris;
  while (idx.size() > 3) {
    bool cut = false;
    for (std::size_t i = 0; i < idx.size() && !cut; ++i) {
      const int a = idx[(i + idx.size() - 1) % idx.size()], b = idx[i], c = idx[(i + 1) % idx.size()];
      if (cross(p[a], p[b], p[c]) <= 1e-14) continue;  // reflex or flat
      bool inside = false;
      for (int q : idx) {
        if (q == a || q == b || q == c) continue;
        if (cross(p[a], p[b], p[q]) >= 0 && cross(p[b], p[c], p[q]) >= 0 && cross(p[c], p[a], p[q]) >= 0) {
          inside = true;
          break;
        }
      }
      if (inside) continue;
      tris.emplace_back(a, b, c);
      idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(i));
      cut = true;
    }
    if (!cut) throw std::logic_error("ear_clip: polygon is not simple");
  }
  tris.emplace_back(idx[0], idx[1], idx[2]);
  return tris;
}

GraspPoint grasp_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double clearance) {
  GraspPoint g;
  g.contact_a_O = a;
  g.contact_b_O = b;
  g.jaw_opening = (b - a).norm() + clearance;
  return g;
}

// ---- block: a 60 × 45 × 35 mm block with five unequal cuts (Fig. 4 in spirit) ----

std::vector<HalfSpace> block_halfspaces() {
  const double hx = 0.030, hy = 0.0225, hz = 0.0175;
  using V = Eigen::Vector3d;
  return {
      {V::UnitX(), hx},
      {-V::UnitX(), hx},
      {V::UnitY(), hy},
      {-V::UnitY(), hy},
      {V::UnitZ(), hz},
      {-V::UnitZ(), hz},
      // Chamfer along the top +x edge, 12 mm × 10 mm.
      through(V(0.010, 0, 0.012), V(hx - 0.012, 0, hz)),
      // Slope on the top −x edge, 8 mm × 15 mm.
      through(V(-0.015, 0, 0.008), V(-hx + 0.008, 0, hz)),
      // Chamfer along the top −y edge, 8 mm × 6 mm.
      through(V(0, -0.006, 0.008), V(0, -hy + 0.008, hz)),
      // Corner cut at the top (+x, +y) corner.
      through(V(0.4, 1.0, 0.8), V(0.004, hy, hz)),
      // Vertical chamfer on the (−x, −y) edge, 9 mm.
      through(V(-1, -1, 0), V(-hx + 0.009, -hy, 0)),
  };
}

// ---- casting: a Ø40 × 70 mm cylinder (grasped at its end faces) with a web below it and a
//      tapered boss on the web, 110 mm tall overall; no face pair makes it symmetric ----

constexpr double kCylR = 0.020, kCylHalfLen = 0.035;
constexpr int kCylSegments = 32;
constexpr double kWebLeft = -0.016, kWebRight = 0.015, kWebBottom = -0.058;
constexpr double kBossTop = kWebBottom, kBossBottom = -0.090;

std::vector<Eigen::Vector2d> cylinder_profile() {
  std::vector<Eigen::Vector2d> c;
  for (int k = 0; k < kCylSegments; ++k) {
    const double a = 2 * kPi * (k + 0.5) / kCylSegments;  // half-step: a facet faces straight up
    c.emplace_back(kCylR * std::cos(a), kCylR * std::sin(a));
  }
  return c;  // (y, z), counter-clockwise seen from +x
}

std::vector<Eigen::Vector2d> web_profile() {
  return {{kWebLeft, 0.0}, {kWebLeft, -0.050}, {-0.010, kWebBottom}, {0.007, kWebBottom}, {kWebRight, -0.046}, {kWebRight, 0.0}};
}

// Union of the cylinder polygon and the web polygon (the web's top lies inside the cylinder and
// its sides cut the lower arc): the cylinder arc outside the web, then the web outline.
std::vector<Eigen::Vector2d> casting_profile() {
  const auto c = cylinder_profile();
  auto inside_web = [](const Eigen::Vector2d& p) { return p.y() < 0 && p.x() > kWebLeft && p.x() < kWebRight; };
  auto cut = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, double y) {
    return Eigen::Vector2d(a + (b - a) * ((y - a.x()) / (b.x() - a.x())));
  };
  // Start at the first cylinder vertex after the web (counter-clockwise), walk until the web.
  const int n = static_cast<int>(c.size());
  int start = 0;
  while (!(inside_web(c[(start + n - 1) % n]) && !inside_web(c[start]))) ++start;
  std::vector<Eigen::Vector2d> out;
  const Eigen::Vector2d right = cut(c[(start + n - 1) % n], c[start], kWebRight);
  out.push_back(right);
  int k = start;
  while (!inside_web(c[k % n])) {
    out.push_back(c[k % n]);
    ++k;
  }
  out.push_back(cut(c[(k - 1) % n], c[k % n], kWebLeft));
  const auto w = web_profile();
  for (int i = 1; i <= 4; ++i) out.push_back(w[i]);  // down the left side, bottom, up the right
  return out;
}

// Boss below the web: top face is the rectangle x∈[-26, 18] mm, y∈[-7, 4] mm on the web bottom.
std::vector<HalfSpace> boss_halfspaces() {
  using V = Eigen::Vector3d;
  const double x0 = -0.026, x1 = 0.018, y0 = -0.007, y1 = 0.004;
  return {
      {V::UnitZ(), kBossTop},
      {-V::UnitZ(), -kBossBottom},
      through(V(0.032, 0, -0.008), V(x1, 0, kBossTop)),      // +x: tapers 8 mm inwards
      {-V::UnitX(), -x0},                                    // −x: vertical
      {V::UnitY(), y1},                                      // +y: vertical
      through(V(0, -0.032, -0.004), V(0, y0, kBossTop)),     // −y: tapers 4 mm inwards
      through(V(-1, 0, -1), V(x0 + 0.009, 0, kBossBottom)),  // chamfer on the bottom −x edge
  };
}

std::vector<HalfSpace> prism_halfspaces(const std::vector<Eigen::Vector2d>& convex_profile, double half_len) {
  std::vector<HalfSpace> hs{{Eigen::Vector3d::UnitX(), half_len}, {-Eigen::Vector3d::UnitX(), half_len}};
  const std::size_t n = convex_profile.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = convex_profile[i], b = convex_profile[(i + 1) % n], d = b - a;
    const Eigen::Vector3d normal(0, d.y(), -d.x());  // right of the edge: outward for CCW
    hs.push_back(through(normal, Eigen::Vector3d(0, a.x(), a.y())));
  }
  return hs;
}

TriangleMesh casting_mesh(const Polygon& boss_top) {
  const auto prof = casting_profile();
  const int n = static_cast<int>(prof.size());
  TriangleMesh m;
  auto P = [&](int i, double x) { return Eigen::Vector3d(x, prof[i % n].x(), prof[i % n].y()); };
  const double x0 = -kCylHalfLen, x1 = kCylHalfLen;
  // Side faces; the web bottom gets a hole where the boss joins it.
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d a0 = P(i, x0), b0 = P(i + 1, x0), a1 = P(i, x1), b1 = P(i + 1, x1);
    const bool bottom = std::abs(prof[i].y() - kWebBottom) < 1e-12 && std::abs(prof[(i + 1) % n].y() - kWebBottom) < 1e-12;
    if (!bottom) {
      add_polygon_fan(m, {a0, b0, b1, a1});
      continue;
    }
    // Outer quad a0 b0 b1 a1 (outward −z) and the boss top (outward +z, so reversed here) as a
    // frame of four quads between corresponding corners.
    Polygon outer{a0, b0, b1, a1};
    Polygon inner(boss_top.rbegin(), boss_top.rend());
    // Align the inner corners with the outer ones (nearest in direction from the centre).
    Eigen::Vector3d oc = Eigen::Vector3d::Zero(), ic = Eigen::Vector3d::Zero();
    for (const auto& p : outer) oc += p / 4.0;
    for (const auto& p : inner) ic += p / static_cast<double>(inner.size());
    if (inner.size() != 4) throw std::logic_error("casting: boss top must be a quadrilateral");
    int shift = 0;
    double best = -1e300;
    for (int s = 0; s < 4; ++s) {
      const double score = (outer[0] - oc).normalized().dot((inner[s] - ic).normalized());
      if (score > best) {
        best = score;
        shift = s;
      }
    }
    for (int k = 0; k < 4; ++k)
      add_polygon_fan(m, {outer[k], outer[(k + 1) % 4], inner[(k + 1 + shift) % 4], inner[(k + shift) % 4]});
  }
  // End caps (the grasp faces): the profile triangulated, +x as is, −x reversed.
  const auto tris = ear_clip(prof);
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? x1 : x0;
    const int base = static_cast<int>(m.vertices.size());
    for (int i = 0; i < n; ++i) m.vertices.push_back(P(i, x));
    for (const auto& t : tris)
      m.triangles.push_back(side == 0 ? Eigen::Vector3i(base + t[0], base + t[1], base + t[2])
                                      : Eigen::Vector3i(base + t[0], base + t[2], base + t[1]));
  }
  // The boss without its top face.
  const auto boss_faces = convex_faces(boss_halfspaces(), "casting boss");
  for (std::size_t i = 1; i < boss_faces.size(); ++i) add_polygon_fan(m, boss_faces[i]);
  m.weld(1e-9);
  return m;
}

void check_closed(const TriangleMesh& m, const std::string& what) {
  if (!m.is_watertight() || !(m.volume() > 0)) throw std::logic_error(what + ": generated mesh is not closed and outward");
}

}  // namespace

TriangleMesh make_prism_mesh(const std::vector<Eigen::Vector2d>& profile_yz, double half_length) {
  const int n = static_cast<int>(profile_yz.size());
  if (n < 3 || !(half_length > 0)) throw std::logic_error("make_prism_mesh: needs 3 profile points and a length");
  TriangleMesh m;
  for (int side = 0; side < 2; ++side)
    for (const auto& p : profile_yz) m.vertices.emplace_back(side == 0 ? half_length : -half_length, p.x(), p.y());
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;  // +x cap vertex i, -x cap vertex n + i
    m.triangles.emplace_back(i, n + i, n + j);
    m.triangles.emplace_back(i, n + j, j);
  }
  for (const auto& t : ear_clip(profile_yz)) {
    m.triangles.emplace_back(t[0], t[1], t[2]);
    m.triangles.emplace_back(n + t[0], n + t[2], n + t[1]);
  }
  check_closed(m, "make_prism_mesh");
  return m;
}

GeneratedModel make_block_model() {
  GeneratedModel g;
  g.name = "block";
  g.mesh = mesh_of_faces(convex_faces(block_halfspaces(), "block"));
  check_closed(g.mesh, "block");
  g.convex_parts.push_back(g.mesh);  // the block is convex: it is its own convex part
  g.spec.name = "block";
  g.spec.mesh = "block.stl";
  g.spec.density = 7200.0;
  g.spec.convex_parts = {"block_part0.stl"};
  PlaneOverride base;  // the paper ignores the base plane
  base.normal_O = -Eigen::Vector3d::UnitZ();
  base.ignore = true;
  g.spec.plane_overrides.push_back(base);
  // Across the 45 mm width, below the −y chamfer.
  g.spec.grasps.push_back(grasp_between({0, -0.0225, -0.004}, {0, 0.0225, -0.004}, 0.010));
  return g;
}

GeneratedModel make_casting_model() {
  GeneratedModel g;
  g.name = "casting";
  const auto boss_faces = convex_faces(boss_halfspaces(), "casting boss");
  g.mesh = casting_mesh(boss_faces[0]);
  check_closed(g.mesh, "casting");
  g.convex_parts.push_back(mesh_of_faces(convex_faces(prism_halfspaces(cylinder_profile(), kCylHalfLen), "cylinder")));
  g.convex_parts.push_back(mesh_of_faces(convex_faces(prism_halfspaces(web_profile(), kCylHalfLen), "web")));
  g.convex_parts.push_back(mesh_of_faces(boss_faces));
  for (std::size_t i = 0; i < g.convex_parts.size(); ++i) check_closed(g.convex_parts[i], "casting part " + std::to_string(i));
  g.spec.name = "casting";
  g.spec.mesh = "casting.stl";
  g.spec.density = 7200.0;  // cast iron
  g.spec.convex_parts = {"casting_part0.stl", "casting_part1.stl", "casting_part2.stl"};
  // The two end faces of the large cylinder are the grasp points (paper §8).
  g.spec.grasps.push_back(grasp_between({-kCylHalfLen, 0, 0}, {kCylHalfLen, 0, 0}, 0.010));
  return g;
}

namespace {

// The hand-written grasps first (the paper's choice for the casting), then the synthesized ones
// that are not one of them again (contacts within 2 mm in either order, axes within 5°).
std::vector<GraspPoint> hand_then_synthesized(const std::vector<GraspPoint>& hand, const std::vector<GraspPoint>& synthesized) {
  std::vector<GraspPoint> out = hand;
  const auto same = [](const GraspPoint& x, const GraspPoint& y) {
    const bool contacts = ((x.contact_a_O - y.contact_a_O).norm() <= 0.002 && (x.contact_b_O - y.contact_b_O).norm() <= 0.002) ||
                          ((x.contact_a_O - y.contact_b_O).norm() <= 0.002 && (x.contact_b_O - y.contact_a_O).norm() <= 0.002);
    return contacts && std::abs(x.jaw_axis_O().dot(y.jaw_axis_O())) >= std::cos(5.0 * kPi / 180.0);
  };
  for (const GraspPoint& s : synthesized)
    if (std::none_of(hand.begin(), hand.end(), [&](const GraspPoint& h) { return same(h, s); })) out.push_back(s);
  return out;
}

}  // namespace

void generate_project_models(const std::filesystem::path& models_dir) {
  for (GeneratedModel g : {make_block_model(), make_casting_model()}) {
    const std::filesystem::path dir = models_dir / g.name;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    require_input(!ec, dir.string() + ": cannot create folder: " + ec.message());
    save_stl(g.mesh, dir / g.spec.mesh);
    for (std::size_t i = 0; i < g.convex_parts.size(); ++i) save_stl(g.convex_parts[i], dir / g.spec.convex_parts[i]);
    // Extract from the files as written (float32 STL), exactly as load_model will.
    const std::filesystem::path yaml = dir / (g.name + ".yaml");
    const ObjectModel model = build_model(g.spec, dir, yaml.string());
    // Grasps for the default gripper, ranked, after the hand-written ones.
    g.spec.grasps = hand_then_synthesized(g.spec.grasps, synthesize_grasps(model, GripperModel{}).grasps);
    write_model_file(model, g.spec, yaml);
  }
}

}  // namespace binpick
