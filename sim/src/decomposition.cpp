#include "binpick/sim/decomposition.hpp"

#include "binpick/core/error.hpp"
#include "binpick/sim/convex_hull.hpp"

#include <spdlog/spdlog.h>

#include <map>
#include <tuple>

#ifdef BINPICK_HAVE_HACD
#include <hacdHACD.h>
#endif

namespace binpick::sim {

namespace {

std::string model_label(const ObjectModel& model) {
  std::string label = "model '" + model.name + "'";
  if (!model.source.empty()) label += " (" + model.source.string() + ")";
  return label;
}

/// Vertex clustering on a grid: a crude decimation so HACD stays within seconds on scanned meshes.
TriangleMesh cluster_vertices(const TriangleMesh& mesh, double cell) {
  std::map<std::tuple<long, long, long>, int> index_of_cell;
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts;
  std::vector<int> remap(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& p = mesh.vertices[i];
    const auto key = std::make_tuple(static_cast<long>(std::floor(p.x() / cell)), static_cast<long>(std::floor(p.y() / cell)),
                                     static_cast<long>(std::floor(p.z() / cell)));
    auto [it, inserted] = index_of_cell.try_emplace(key, static_cast<int>(sums.size()));
    if (inserted) {
      sums.push_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[static_cast<std::size_t>(it->second)] += p;
    counts[static_cast<std::size_t>(it->second)] += 1;
    remap[i] = it->second;
  }
  TriangleMesh out;
  for (std::size_t i = 0; i < sums.size(); ++i) out.vertices.push_back(sums[i] / counts[i]);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3i r(remap[static_cast<std::size_t>(t.x())], remap[static_cast<std::size_t>(t.y())],
                            remap[static_cast<std::size_t>(t.z())]);
    if (r.x() != r.y() && r.y() != r.z() && r.x() != r.z()) out.triangles.push_back(r);
  }
  return out;
}

}  // namespace

bool have_hacd() {
#ifdef BINPICK_HAVE_HACD
  return true;
#else
  return false;
#endif
}

std::vector<TriangleMesh> decompose_convex(const TriangleMesh& input, const std::string& what,
                                           const DecompositionParams& params) {
  require_input(!input.triangles.empty() && !input.vertices.empty(),
                what + ": mesh has no triangles: expected a closed mesh to decompose");
  const auto single_hull = [&]() {
    TriangleMesh hull = convex_hull(input.vertices);
    require_input(!hull.empty(), what + ": mesh is flat (no volume): expected a solid");
    return std::vector<TriangleMesh>{hull};
  };
#ifdef BINPICK_HAVE_HACD
  TriangleMesh mesh = input;
  const double diameter = mesh.bounding_box().size().norm();
  for (double cell = diameter / 200.0; mesh.triangles.size() > static_cast<std::size_t>(params.max_triangles); cell *= 1.5) {
    mesh = cluster_vertices(input, cell);
  }
  std::vector<HACD::Vec3<HACD::Real>> points;
  points.reserve(mesh.vertices.size());
  for (const auto& p : mesh.vertices) points.emplace_back(p.x(), p.y(), p.z());
  std::vector<HACD::Vec3<long>> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) triangles.emplace_back(t.x(), t.y(), t.z());
  const auto run_hacd = [&](std::size_t min_clusters, double concavity, std::vector<TriangleMesh>& parts) {
    std::vector<HACD::Vec3<HACD::Real>> work = points;  // HACD normalises its input in place
    HACD::HACD hacd;
    hacd.SetPoints(work.data());
    hacd.SetNPoints(work.size());
    hacd.SetTriangles(triangles.data());
    hacd.SetNTriangles(triangles.size());
    hacd.SetCompacityWeight(0.1);
    hacd.SetVolumeWeight(0.0);
    hacd.SetNClusters(min_clusters);
    hacd.SetNVerticesPerCH(static_cast<std::size_t>(params.max_vertices_per_hull));
    // HACD rescales the mesh so its bounding-box diagonal is 2 * scale and measures concavity in
    // those units.
    const double scale = 1000.0;
    hacd.SetScaleFactor(scale);
    hacd.SetConcavity(concavity * 2.0 * scale);
    // Extra distance points (ray hits inside the solid) let HACD see concavity on coarse meshes.
    hacd.SetAddExtraDistPoints(true);
    hacd.SetAddNeighboursDistPoints(false);
    hacd.SetAddFacesPoints(true);
    if (!hacd.Compute()) return false;
    parts.clear();
    for (std::size_t c = 0; c < hacd.GetNClusters(); ++c) {
      std::vector<HACD::Vec3<HACD::Real>> ch_points(hacd.GetNPointsCH(c));
      std::vector<HACD::Vec3<long>> ch_triangles(hacd.GetNTrianglesCH(c));
      if (ch_points.size() < 4 || !hacd.GetCH(c, ch_points.data(), ch_triangles.data())) continue;
      std::vector<Eigen::Vector3d> hull_points;
      for (const auto& p : ch_points) hull_points.emplace_back(p.X(), p.Y(), p.Z());
      TriangleMesh hull = convex_hull(hull_points);
      if (!hull.empty()) parts.push_back(std::move(hull));
    }
    return true;
  };
  std::vector<TriangleMesh> parts;
  if (!run_hacd(static_cast<std::size_t>(std::max(1, params.min_clusters)), params.concavity, parts)) {
    spdlog::warn("{}: HACD decomposition failed; using a single convex hull", what);
    return single_hull();
  }
  if (static_cast<int>(parts.size()) > params.max_parts) {
    // Too many parts for cheap contacts: let HACD merge on (no concavity limit) to max_parts.
    spdlog::info("{}: HACD gave {} parts; merging down to {}", what, parts.size(), params.max_parts);
    if (!run_hacd(static_cast<std::size_t>(params.max_parts), 1e9, parts)) return single_hull();
  }
  if (parts.empty()) {
    spdlog::warn("{}: HACD produced no usable part; using a single convex hull", what);
    return single_hull();
  }
  return parts;
#else
  (void)params;
  spdlog::warn("{}: built without HACD; approximating the mesh by a single convex hull", what);
  return single_hull();
#endif
}

std::vector<TriangleMesh> physics_parts(const ObjectModel& model, bool decompose) {
  const std::string label = model_label(model);
  if (!model.convex_parts.empty()) {
    std::vector<TriangleMesh> parts;
    for (std::size_t i = 0; i < model.convex_parts.size(); ++i) {
      TriangleMesh hull = convex_hull(model.convex_parts[i].vertices);
      require_input(!hull.empty(),
                    label + ": convex_parts[" + std::to_string(i) + "] is flat or has < 4 points: expected a solid convex part");
      parts.push_back(std::move(hull));
    }
    return parts;
  }
  require_input(
      decompose,
      label + ": no convex_parts and drop.decompose is off: expected convex parts in the model or decomposition enabled");
  require_input(!model.mesh.empty(), label + ": no convex_parts and an empty mesh: expected a mesh to decompose");
  return decompose_convex(model.mesh, label);
}

}  // namespace binpick::sim
