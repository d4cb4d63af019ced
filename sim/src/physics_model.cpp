#include "binpick/sim/physics_model.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/mesh.hpp"
#include "binpick/sim/convex_hull.hpp"
#include "binpick/sim/decomposition.hpp"
#include "binpick/sim/primitive_fit.hpp"
#include "bullet_conversions.hpp"
#include "physics_model_impl.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace binpick::sim {

using sim_detail::to_bt;

namespace {

/// A part within 0.2 mm of a box or cylinder is simulated as one: a fifth of the collision margin,
/// far below what the range finder or the grasp tolerances resolve.
constexpr double kPrimitiveTolerance = 0.0002;

ModelShape build_shape(const ObjectModel& model, const DropParams& drop) {
  const std::string label = "model '" + model.name + "'" + (model.source.empty() ? "" : " (" + model.source.string() + ")");
  require_input(std::isfinite(model.mass) && model.mass > 0.0,
                label + ": mass = " + std::to_string(model.mass) + ": expected > 0 kg");
  const std::vector<TriangleMesh> parts = physics_parts(model, drop.decompose);
  ModelShape shape;
  // Mass properties from the closed mesh when there is one (the true solid), else from the union of
  // the hulls (overlaps counted twice: a small error accepted for meshes that are not closed).
  MassProperties mp;
  if (!model.mesh.empty() && model.mesh.is_watertight()) mp = mass_properties(model.mesh);
  if (!(mp.volume > 0.0)) {
    mp = MassProperties{};
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    std::vector<MassProperties> each;
    for (const auto& part : parts) {
      each.push_back(mass_properties(part));
      mp.volume += each.back().volume;
      moment += each.back().volume * each.back().center_of_mass;
    }
    require_input(mp.volume > 0.0, label + ": convex parts have no volume: expected solid parts");
    mp.center_of_mass = moment / mp.volume;
    for (const auto& e : each) {
      const Eigen::Vector3d d = e.center_of_mass - mp.center_of_mass;
      mp.inertia_per_density +=
          e.inertia_per_density + e.volume * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    }
  }
  const double density = model.mass / mp.volume;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mp.inertia_per_density * density);
  Eigen::Matrix3d R_OB = eig.eigenvectors();
  if (R_OB.determinant() < 0) R_OB.col(2) *= -1.0;
  shape.X_OB.linear() = R_OB;
  shape.X_OB.translation() = mp.center_of_mass;
  shape.X_BO = shape.X_OB.inverse();
  const Eigen::Vector3d principal = eig.eigenvalues().cwiseMax(1e-12);
  shape.local_inertia = to_bt(principal);
  shape.mass = model.mass;
  shape.volume = mp.volume;
  shape.compound = std::make_unique<btCompoundShape>(true, static_cast<int>(parts.size()));
  for (const auto& part : parts) {
    std::vector<Eigen::Vector3d> points_B;
    for (const auto& p : part.vertices) {
      shape.points_O.push_back(p);
      points_B.push_back(shape.X_BO * p);
      shape.bounding_radius = std::max(shape.bounding_radius, points_B.back().norm());
    }
    // A part that is a box becomes a btBoxShape: box-box pairs (with the box bin too) get Bullet's
    // dedicated collider (up to 4 points at once, no GJK). Its margin is inside the given size,
    // like the hulls'. Cylinders stay hulls, measured: a btCylinderShapeX makes a step 20-25 %
    // cheaper, but its GJK contacts come one point at a time and a true cylinder rolls where the
    // faceted hull rests: 100 project castings then took 2824 and > 3000 steps (one seed not
    // settled, 70 bodies moving) against 1818 and 1272 with the hull.
    const PrimitiveFit fit = fit_primitive(part.vertices, kPrimitiveTolerance);
    if (fit.kind == PrimitiveFit::kBox) {
      auto child = std::make_unique<btBoxShape>(to_bt(fit.half_extents));
      child->setMargin(static_cast<btScalar>(std::min(drop.margin, 0.5 * fit.half_extents.minCoeff())));
      shape.compound->addChildShape(to_bt(shape.X_BO * fit.X_AP), child.get());
      shape.children.push_back(std::move(child));
      continue;
    }
    // Shrink by the margin so that hull + margin = the true surface. In the object frame: the
    // model's faces are usually axis-aligned there, so float round-off does not split vertices.
    TriangleMesh shrunk = margin_hull(part.vertices, drop.margin);
    auto child = std::make_unique<btConvexHullShape>();
    for (const auto& p : shrunk.vertices) child->addPoint(to_bt(shape.X_BO * p), false);
    // Polyhedral features: face-clipping contact manifolds, steadier resting contacts than GJK alone.
    child->initializePolyhedralFeatures();
    // Margin before the cached local box: a box cached with Bullet's default 4 cm margin makes
    // every body's box overlap every other's in a bin and runs GJK on all those pairs.
    child->setMargin(static_cast<btScalar>(drop.margin));
    child->recalcLocalAabb();
    shape.compound->addChildShape(btTransform::getIdentity(), child.get());
    shape.children.push_back(std::move(child));
  }
  shape.compound->setMargin(static_cast<btScalar>(drop.margin));
  return shape;
}

}  // namespace

PhysicsModel::PhysicsModel(std::vector<ObjectModel> models, const DropParams& drop) {
  auto impl = std::make_unique<Impl>();
  impl->margin = drop.margin;
  impl->decompose = drop.decompose;
  impl->models = std::move(models);
  impl->shapes.reserve(impl->models.size());
  for (const auto& model : impl->models) impl->shapes.push_back(build_shape(model, drop));
  impl_ = std::move(impl);
}

PhysicsModel::~PhysicsModel() = default;

const std::vector<ObjectModel>& PhysicsModel::models() const { return impl_->models; }
double PhysicsModel::margin() const { return impl_->margin; }
bool PhysicsModel::decompose() const { return impl_->decompose; }

int PhysicsModel::hull_vertex_count(int model) const {
  require_input(model >= 0 && static_cast<std::size_t>(model) < impl_->shapes.size(),
                "hull_vertex_count: model = " + std::to_string(model) + ": expected an index below " +
                    std::to_string(impl_->shapes.size()));
  int count = 0;
  for (const auto& child : impl_->shapes[static_cast<std::size_t>(model)].children) {
    if (child->getShapeType() == CONVEX_HULL_SHAPE_PROXYTYPE)
      count += static_cast<const btConvexHullShape&>(*child).getNumPoints();
  }
  return count;
}

int PhysicsModel::primitive_part_count(int model) const {
  require_input(model >= 0 && static_cast<std::size_t>(model) < impl_->shapes.size(),
                "primitive_part_count: model = " + std::to_string(model) + ": expected an index below " +
                    std::to_string(impl_->shapes.size()));
  int count = 0;
  for (const auto& child : impl_->shapes[static_cast<std::size_t>(model)].children)
    count += child->getShapeType() != CONVEX_HULL_SHAPE_PROXYTYPE ? 1 : 0;
  return count;
}

std::shared_ptr<const PhysicsModel> compile_physics(const Scene& scene, std::vector<ObjectModel> models_per_spec) {
  return std::make_shared<const PhysicsModel>(std::move(models_per_spec), scene.drop);
}

}  // namespace binpick::sim
