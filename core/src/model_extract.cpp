// Mesh validation and the whole-model extraction pipeline (features, pairs, box, symmetries, mass).
#include "binpick/core/model_extract.hpp"

#include "binpick/core/error.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

namespace binpick {
namespace {

std::string fmt_num(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

}  // namespace

namespace {

TriangleMesh validate(TriangleMesh mesh, const std::string& name, const ModelExtractParams& params,
                      std::vector<std::string>* warnings, double* diameter) {
  auto warn = [&](const std::string& w) {
    spdlog::warn("{}", w);
    if (warnings) warnings->push_back(w);
  };
  require_input(!mesh.triangles.empty(), name + ": mesh has no triangles");
  const int nv = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    require_input(v.allFinite(), name + ": vertex " + std::to_string(i) + " is not finite (" + fmt_num(v.x()) + ", " +
                                     fmt_num(v.y()) + ", " + fmt_num(v.z()) + ")");
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    for (int k = 0; k < 3; ++k)
      require_input(f[k] >= 0 && f[k] < nv, name + ": triangle " + std::to_string(t) + " refers to vertex " +
                                                std::to_string(f[k]) + " but the mesh has " + std::to_string(nv) + " vertices");
  }
  // Degenerate triangles carry no surface (STL exporters emit slivers); dropping them keeps
  // every normal defined. An all-degenerate mesh is an error.
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    const bool degenerate =
        f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || longest2 <= 0.0 || (b - a).cross(c - a).norm() <= 1e-9 * longest2;
    if (!degenerate) kept.push_back(f);
  }
  const std::size_t dropped = mesh.triangles.size() - kept.size();
  require_input(!kept.empty(), name + ": every triangle of the mesh is degenerate (zero area)");
  if (dropped > 0) {
    warn(name + ": dropped " + std::to_string(dropped) + " degenerate triangle" + (dropped == 1 ? "" : "s") + " of " +
         std::to_string(mesh.triangles.size()));
    mesh.triangles = std::move(kept);
  }
  const double d = mesh.diameter();
  if (diameter) *diameter = d;
  require_input(d <= params.max_diameter, name + ": the part is " + fmt_num(d) + " m across, more than " +
                                              fmt_num(params.max_diameter) +
                                              " m: wrong units? A mesh in millimetres needs scale: 0.001");
  require_input(d >= params.min_diameter, name + ": the part is " + fmt_num(d) + " m across, less than " +
                                              fmt_num(params.min_diameter) + " m: wrong units? A mesh in metres needs scale: 1");
  if (!mesh.is_watertight())
    warn(name +
         ": mesh is not watertight (open or non-manifold edges): usable for recognition, but a dynamic "
         "body needs convex parts");
  else if (mesh.volume() < 0)
    warn(name + ": mesh is inside out (negative volume): normals point inwards");
  return mesh;
}

}  // namespace

TriangleMesh validate_mesh(TriangleMesh mesh, const std::string& name, const ModelExtractParams& params,
                           std::vector<std::string>* warnings) {
  return validate(std::move(mesh), name, params, warnings, nullptr);
}

ObjectModel extract_model(TriangleMesh mesh, const std::string& name, const ModelExtractParams& params,
                          std::vector<std::string>* warnings) {
  ObjectModel model;
  model.name = name;
  model.source = name;
  model.mesh = validate(std::move(mesh), name, params, warnings, &model.diameter);
  MeshFeatures features = extract_features(model.mesh, params);
  model.planes = std::move(features.planes);
  model.cylinders = std::move(features.cylinders);
  model.pairs = make_pair_table(model.planes, model.cylinders);
  model.boundary_box = tight_boundary_box(model.mesh, model.planes, model.cylinders);
  SymmetryGroup sym = detect_symmetries(model.mesh, model.planes, model.cylinders, params, model.diameter);
  model.symmetries = std::move(sym.rotations);
  model.continuous_symmetry_axis_O = sym.continuous_axis_O;
  model.symmetry_center_O = sym.center_O;
  model.mass = params.density * std::abs(model.mesh.volume());
  return model;
}

void rebuild_pair_table(ObjectModel& model) { model.pairs = make_pair_table(model.planes, model.cylinders); }

int usable_feature_count(const ObjectModel& model) {
  int k = 0;
  for (const auto& p : model.planes) k += p.ignore ? 0 : 1;
  for (const auto& c : model.cylinders) k += c.ignore ? 0 : 1;
  return k;
}

bool usable_as_dynamic_body(const ObjectModel& model, std::string* why) {
  auto fail = [&](const std::string& reason) {
    if (why) *why = model.source.string() + ": " + reason;
    return false;
  };
  if (!model.convex_parts.empty()) {
    for (std::size_t i = 0; i < model.convex_parts.size(); ++i)
      if (model.convex_parts[i].triangles.empty()) return fail("convex part " + std::to_string(i) + " has no triangles");
    if (why) why->clear();
    return true;
  }
  if (model.mesh.empty()) return fail("model has no mesh");
  if (!model.mesh.is_watertight())
    return fail(
        "mesh is not watertight and the model has no convex parts: it cannot be a dynamic body "
        "(add convex_parts to the model file)");
  if (model.mesh.volume() <= 0) return fail("mesh encloses no positive volume (inside out?)");
  if (why) why->clear();
  return true;
}

}  // namespace binpick
