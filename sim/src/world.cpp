#include "binpick/sim/world.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/mesh.hpp"
#include "bullet_conversions.hpp"
#include "world_impl.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>

namespace binpick::sim {

using sim_detail::to_bt;
using sim_detail::to_eigen;

const char* to_string(PickOutcome::Kind kind) {
  switch (kind) {
    case PickOutcome::kSuccess:
      return "success";
    case PickOutcome::kCollision:
      return "collision";
    case PickOutcome::kGraspMiss:
      return "grasp-miss";
    case PickOutcome::kSlipped:
      return "slipped";
    case PickOutcome::kEntangled:
      return "entangled";
    case PickOutcome::kCarriedCollision:
      return "carried-collision";
    case PickOutcome::kBelowRim:
      return "below-rim";
    case PickOutcome::kNotExecuted:
      return "not-executed";
  }
  return "unknown";
}

namespace {

constexpr btScalar kLinearDamping = 0.05f;
constexpr btScalar kAngularDamping = 0.1f;
/// The check of bodies frozen in a settle: steps thawed (33 ms at 240 Hz; a body falling freely is
/// at 0.3 m/s by then) and the speed at its extremity (m/s) above which it was not at rest.
constexpr int kConfirmSteps = 8;
constexpr double kConfirmSpeed = 0.05;

std::string scene_label(const Scene& scene) {
  return scene.source.empty() ? std::string("scene '") + scene.name + "'" : scene.source.string();
}

void require_positive(double value, const Scene& scene, const std::string& key) {
  require_input(std::isfinite(value) && value > 0.0,
                scene_label(scene) + ": key '" + key + "' = " + std::to_string(value) + ": expected a finite value > 0");
}

void validate_scene(const Scene& scene, std::size_t model_count) {
  const std::string where = scene_label(scene);
  require_input(model_count == scene.objects.size(), where + ": " + std::to_string(model_count) + " models for " +
                                                         std::to_string(scene.objects.size()) +
                                                         " object specs: expected one model per spec");
  require_input(!scene.objects.empty(), where + ": key 'objects' is empty: expected at least one object spec");
  require_positive(scene.bin.inner_size.x(), scene, "bin.inner_size[0]");
  require_positive(scene.bin.inner_size.y(), scene, "bin.inner_size[1]");
  require_positive(scene.bin.inner_size.z(), scene, "bin.inner_size[2]");
  require_positive(scene.bin.wall_thickness, scene, "bin.wall_thickness");
  const DropParams& d = scene.drop;
  require_positive(d.time_step, scene, "drop.time_step");
  require_positive(d.max_time, scene, "drop.max_time");
  require_positive(d.settle_linear, scene, "drop.settle_linear");
  require_positive(d.settle_angular, scene, "drop.settle_angular");
  require_positive(d.settle_window, scene, "drop.settle_window");
  require_input(std::isfinite(d.drop_height) && d.drop_height >= 0.0,
                where + ": key 'drop.drop_height' = " + std::to_string(d.drop_height) + ": expected a finite value >= 0");
  require_input(d.wave_size >= 1, where + ": key 'drop.wave_size' = " + std::to_string(d.wave_size) + ": expected >= 1");
  require_input(std::isfinite(d.margin) && d.margin >= 0.0 && d.margin < 0.02,
                where + ": key 'drop.margin' = " + std::to_string(d.margin) + ": expected 0 <= margin < 0.02 m");
  require_input(std::isfinite(d.friction) && d.friction >= 0.0,
                where + ": key 'drop.friction' = " + std::to_string(d.friction) + ": expected >= 0");
  require_input(std::isfinite(d.restitution) && d.restitution >= 0.0 && d.restitution <= 1.0,
                where + ": key 'drop.restitution' = " + std::to_string(d.restitution) + ": expected within [0, 1]");
  if (d.layout == LayoutKind::kExplicit) {
    for (std::size_t i = 0; i < d.placed.size(); ++i) {
      const std::string key = where + ": key 'drop.placed[" + std::to_string(i) + "]";
      require_input(d.placed[i].spec >= 0 && static_cast<std::size_t>(d.placed[i].spec) < scene.objects.size(),
                    key + ".spec' = " + std::to_string(d.placed[i].spec) + ": expected an index into objects (0.." +
                        std::to_string(scene.objects.size() - 1) + ")");
      require_input(is_valid_pose(d.placed[i].X_WO),
                    key + ".pose' = " + binpick::to_string(d.placed[i].X_WO) + ": expected a finite rigid pose");
    }
  } else {
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      require_input(scene.objects[i].count >= 1, where + ": key 'objects[" + std::to_string(i) +
                                                     "].count' = " + std::to_string(scene.objects[i].count) + ": expected >= 1");
    }
  }
}

}  // namespace

void DynamicsWorld::updateActivationState(btScalar time_step) {
  // Bullet's own rule (btDiscreteDynamicsWorld::updateActivationState and btRigidBody::wantsSleeping)
  // with this world's deactivation_time in place of the global.
  for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
    btRigidBody* body = m_nonStaticRigidBodies[i];
    if (body == nullptr) continue;
    body->updateDeactivation(time_step);
    const int state = body->getActivationState();
    const bool wants_sleeping =
        state != DISABLE_DEACTIVATION && deactivation_time != btScalar(0) &&
        (state == ISLAND_SLEEPING || state == WANTS_DEACTIVATION || body->getDeactivationTime() > deactivation_time);
    if (!wants_sleeping) {
      if (state != DISABLE_DEACTIVATION) body->setActivationState(ACTIVE_TAG);
      continue;
    }
    if (body->isStaticOrKinematicObject()) {
      body->setActivationState(ISLAND_SLEEPING);
      continue;
    }
    if (body->getActivationState() == ACTIVE_TAG) body->setActivationState(WANTS_DEACTIVATION);
    if (body->getActivationState() == ISLAND_SLEEPING) {
      body->setAngularVelocity(btVector3(0, 0, 0));
      body->setLinearVelocity(btVector3(0, 0, 0));
    }
  }
}

World::Impl::Impl(const Scene& scene_in, std::shared_ptr<const PhysicsModel> physics_in)
    : scene(scene_in), physics(std::move(physics_in)), models(physics->models()), shapes(physics->impl().shapes) {
  validate_scene(scene, models.size());
  require_input(physics->margin() == scene.drop.margin && physics->decompose() == scene.drop.decompose,
                scene_label(scene) + ": the physics model was compiled with drop.margin = " + std::to_string(physics->margin()) +
                    " and drop.decompose = " + (physics->decompose() ? "true" : "false") + ": expected the scene's values");

  world.setGravity(btVector3(0, 0, static_cast<btScalar>(-9.81)));
  // Islands below the settle thresholds for the settle window sleep (no collision work, zero
  // velocity); the time is the world's own (DynamicsWorld), not Bullet's process-wide one.
  world.deactivation_time = static_cast<btScalar>(scene.drop.settle_window);
  btContactSolverInfo& info = world.getSolverInfo();
  // Fixed iteration count and no order randomisation: the solve is a pure function of the state.
  info.m_solverMode &= ~SOLVER_RANDMIZE_ORDER;
  // 20 iterations: with 10 a pile of 50 never converges (millimetre interpenetrations whose
  // correction keeps the pile rocking past any settle window).
  info.m_numIterations = 20;
  // Split impulse keeps deep-penetration recovery out of the velocities. (A threshold of 0, i.e.
  // split impulse for every contact, makes resting boxes rock in a limit cycle: kept at Bullet's.)
  info.m_splitImpulse = 1;
  // Half a millimetre of contact slop: penetration below it is not pushed out, so resting
  // contacts stop feeding correction velocity into the pile (the jitter that kept large piles
  // from settling); bounded and reported by contact_stats().
  info.m_linearSlop = static_cast<btScalar>(0.0005);
  // Two friction directions per contact: one direction lets resting bodies slide sideways slowly.
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  // Contact and friction rows interleaved: friction sees this iteration's normal impulses, which
  // settles heaps sooner than solving all friction after all contacts.
  info.m_solverMode |= SOLVER_INTERLEAVE_CONTACT_AND_FRICTION_CONSTRAINTS;

  const auto add_static = [&](std::unique_ptr<btCollisionShape> shape, const Pose& X_WS) {
    auto object = std::make_unique<btCollisionObject>();
    object->setCollisionShape(shape.get());
    object->setWorldTransform(to_bt(X_WS));
    object->setFriction(static_cast<btScalar>(scene.drop.friction));
    object->setRestitution(static_cast<btScalar>(scene.drop.restitution));
    object->setUserIndex(static_cast<int>(bin_objects.size()));
    object->setUserIndex2(kKindBin);
    // Asleep like a static rigid body: pairs of the bin and frozen (asleep) bodies are skipped.
    object->setActivationState(ISLAND_SLEEPING);
    world.addCollisionObject(object.get(), kGroupBin, kGroupObject | kGroupGripper);
    bin_shapes.push_back(std::move(shape));
    bin_objects.push_back(std::move(object));
  };
  if (!scene.bin.mesh.empty()) {
    // Mesh bin: one static BVH triangle mesh (concave, which only static bodies may be).
    const TriangleMesh mesh = load_mesh(scene.bin.mesh, scene.bin.mesh_scale);
    require_input(!mesh.triangles.empty(),
                  scene_label(scene) + ": key 'bin.mesh' = " + scene.bin.mesh.string() + ": expected a mesh with triangles");
    require_input(is_valid_pose(scene.bin.X_WB), scene_label(scene) + ": key 'bin.pose' = " + binpick::to_string(scene.bin.X_WB) +
                                                     ": expected a finite rigid pose");
    bin_triangles = std::make_unique<btTriangleMesh>();
    for (const auto& tri : mesh.triangles) {
      bin_triangles->addTriangle(to_bt(mesh.vertices[static_cast<std::size_t>(tri.x())]),
                                 to_bt(mesh.vertices[static_cast<std::size_t>(tri.y())]),
                                 to_bt(mesh.vertices[static_cast<std::size_t>(tri.z())]), true);
    }
    auto shape = std::make_unique<btBvhTriangleMeshShape>(bin_triangles.get(), true, true);
    shape->setMargin(static_cast<btScalar>(scene.drop.margin));
    add_static(std::move(shape), scene.bin.X_WB);
    return;
  }
  // Static box bin: inner faces exactly where BinParams puts them; the floor is thicker than the
  // wall below z = 0 (invisible) so fast drops cannot tunnel through it.
  const Eigen::Vector3d in = scene.bin.inner_size;
  const double t = scene.bin.wall_thickness;
  const double floor_t = std::max(t, 0.05);
  const auto add_box = [&](const Eigen::Vector3d& half, const Eigen::Vector3d& center) {
    auto box = std::make_unique<btBoxShape>(to_bt(half));
    box->setMargin(static_cast<btScalar>(std::min(scene.drop.margin, 0.5 * half.minCoeff())));
    Pose X = Pose::Identity();
    X.translation() = center;
    add_static(std::move(box), X);
  };
  const double wall_half_h = 0.5 * (in.z() + floor_t);
  const double wall_cz = 0.5 * (in.z() - floor_t);
  add_box({0.5 * in.x() + t, 0.5 * in.y() + t, 0.5 * floor_t}, {0, 0, -0.5 * floor_t});
  add_box({0.5 * t, 0.5 * in.y() + t, wall_half_h}, {-0.5 * (in.x() + t), 0, wall_cz});
  add_box({0.5 * t, 0.5 * in.y() + t, wall_half_h}, {0.5 * (in.x() + t), 0, wall_cz});
  add_box({0.5 * in.x(), 0.5 * t, wall_half_h}, {0, -0.5 * (in.y() + t), wall_cz});
  add_box({0.5 * in.x(), 0.5 * t, wall_half_h}, {0, 0.5 * (in.y() + t), wall_cz});
}

World::Impl::~Impl() {
  for (auto& b : bodies) {
    if (b.rigid) world.removeRigidBody(b.rigid.get());
  }
  for (auto& o : bin_objects) world.removeCollisionObject(o.get());
}

void World::Impl::step() {
  at_rest = false;
  // maxSubSteps = 0: exactly one step of time_step, no interpolation, no accumulator.
  world.stepSimulation(static_cast<btScalar>(scene.drop.time_step), 0, static_cast<btScalar>(scene.drop.time_step));
  time += scene.drop.time_step;
}

void World::Impl::spawn(int id, const Pose& X_WO_in) {
  Body& b = bodies[static_cast<std::size_t>(id)];
  const ModelShape& shape = shapes[static_cast<std::size_t>(b.model)];
  btRigidBody::btRigidBodyConstructionInfo ci(static_cast<btScalar>(shape.mass), nullptr, shape.compound.get(),
                                              shape.local_inertia);
  ci.m_startWorldTransform = to_bt(X_WO_in * shape.X_OB);
  ci.m_friction = static_cast<btScalar>(scene.drop.friction);
  ci.m_restitution = static_cast<btScalar>(scene.drop.restitution);
  // Light damping stands in for the energy a real pile loses in its many micro-contacts.
  ci.m_linearDamping = kLinearDamping;
  ci.m_angularDamping = kAngularDamping;
  ci.m_linearSleepingThreshold = static_cast<btScalar>(scene.drop.settle_linear);
  ci.m_angularSleepingThreshold = static_cast<btScalar>(scene.drop.settle_angular);
  b.rigid = std::make_unique<btRigidBody>(ci);
  b.rigid->setUserIndex(id);
  b.rigid->setUserIndex2(kKindObject);
  // Continuous collision for fast drops: a swept sphere inside the body.
  b.rigid->setCcdMotionThreshold(static_cast<btScalar>(0.5 * shape.bounding_radius));
  b.rigid->setCcdSweptSphereRadius(static_cast<btScalar>(0.2 * shape.bounding_radius));
  world.addRigidBody(b.rigid.get(), kGroupObject, kGroupObject | kGroupBin | kGroupGripper);
  b.last_X_WO = X_WO(b);
  at_rest = false;
}

int World::Impl::add(int model, const Pose& X_WO_in) {
  require_input(model >= 0 && static_cast<std::size_t>(model) < models.size(),
                "add_object: model = " + std::to_string(model) + ": expected an index below " + std::to_string(models.size()));
  require_input(is_valid_pose(X_WO_in), "add_object: pose " + binpick::to_string(X_WO_in) + ": expected a finite rigid pose");
  const int id = static_cast<int>(bodies.size());
  bodies.push_back(Body{id, model, nullptr, X_WO_in});
  spawn(id, X_WO_in);
  return id;
}

void World::Impl::remove(int id) {
  require_input(id >= 0 && static_cast<std::size_t>(id) < bodies.size(),
                "remove: object id " + std::to_string(id) + ": expected an id below " + std::to_string(bodies.size()));
  Body& b = bodies[static_cast<std::size_t>(id)];
  if (!b.rigid) return;
  b.last_X_WO = X_WO(b);
  if (at_rest) {
    // What it touched (within 2 mm, as the support graph) may move once it is gone; the rest of
    // the settled pile only if those bodies reach it (the settle thaws them then).
    for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
      const btPersistentManifold& manifold = *dispatcher.getManifoldByIndexInternal(m);
      const btCollisionObject* other = manifold.getBody0() == b.rigid.get()   ? manifold.getBody1()
                                       : manifold.getBody1() == b.rigid.get() ? manifold.getBody0()
                                                                              : nullptr;
      if (other == nullptr || other->getUserIndex2() != kKindObject) continue;
      for (int c = 0; c < manifold.getNumContacts(); ++c) {
        if (manifold.getContactPoint(c).getDistance() < 0.002f) {
          disturbed.push_back(other->getUserIndex());
          break;
        }
      }
    }
  }
  thaw(b);
  world.removeRigidBody(b.rigid.get());
  b.rigid.reset();
  // The pile changed under the frozen bodies too.
  thaw_all();
  // Bodies resting on the removed one may be asleep; Bullet would leave them floating.
  activate_all();
}

Pose World::Impl::X_WO(const Body& b) const {
  if (!b.rigid) return b.last_X_WO;
  return to_eigen(b.rigid->getWorldTransform()) * shapes[static_cast<std::size_t>(b.model)].X_BO;
}

bool World::Impl::outside_bin(const btRigidBody& rigid) const {
  const btVector3 p = rigid.getWorldTransform().getOrigin();
  const Eigen::Vector3d in = scene.bin.inner_size;
  const double t = scene.bin.wall_thickness;
  return std::abs(p.x()) > 0.5 * in.x() + t || std::abs(p.y()) > 0.5 * in.y() + t || p.z() < -0.02;
}

void World::Impl::remove_escaped(std::vector<int>& left_bin) {
  for (auto& b : bodies) {
    if (b.rigid && outside_bin(*b.rigid)) {
      spdlog::warn("sim: object {} left the bin at {}; removed", b.id, binpick::to_string(X_WO(b)));
      left_bin.push_back(b.id);
      remove(b.id);
    }
  }
}

void World::Impl::activate_all() {
  for (auto& b : bodies) {
    if (b.rigid) b.rigid->activate(true);
  }
}

void World::Impl::freeze(Body& b) {
  if (b.frozen || !b.rigid) return;
  b.frozen = true;
  btRigidBody& r = *b.rigid;
  r.setLinearVelocity(btVector3(0, 0, 0));
  r.setAngularVelocity(btVector3(0, 0, 0));
  r.clearForces();
  // Zero mass makes it static for the solver (a fixed partner) and the island manager (it joins
  // no island, so the quiet pile is no longer one island with the bodies still moving on it).
  r.setMassProps(0, btVector3(0, 0, 0));
  r.updateInertiaTensor();
  r.forceActivationState(ISLAND_SLEEPING);
}

void World::Impl::thaw(Body& b) {
  if (!b.frozen || !b.rigid) return;
  b.frozen = false;
  const ModelShape& shape = shapes[static_cast<std::size_t>(b.model)];
  btRigidBody& r = *b.rigid;
  r.setMassProps(static_cast<btScalar>(shape.mass), shape.local_inertia);
  r.updateInertiaTensor();
  r.setLinearVelocity(btVector3(0, 0, 0));
  r.setAngularVelocity(btVector3(0, 0, 0));
  r.forceActivationState(ACTIVE_TAG);
  r.setDeactivationTime(0);
}

void World::Impl::thaw_all() {
  for (auto& b : bodies) thaw(b);
}

namespace {

/// +1 when body 0 of the manifold rests on body 1, -1 for the reverse, 0 when neither (no point
/// within `touch` of touching, or a contact normal steeper than ~70° from vertical: leaning).
int support_direction(const btPersistentManifold& manifold, btScalar touch = 0.0005f) {
  btVector3 normal(0, 0, 0);
  for (int c = 0; c < manifold.getNumContacts(); ++c) {
    const btManifoldPoint& p = manifold.getContactPoint(c);
    if (p.getDistance() < touch) normal += p.m_normalWorldOnB;  // points from body 1 towards body 0
  }
  if (normal.length2() == 0) return 0;
  normal.normalize();
  return normal.z() > 0.3f ? 1 : normal.z() < -0.3f ? -1 : 0;
}

}  // namespace

std::vector<int> World::Impl::freeze_quiet(const std::vector<int>& movers) {
  // Candidates: quiet bodies. A body resting on one that stays dynamic is no candidate (thaw_disturbed
  // would thaw it at once), which can remove the bodies resting on it in turn: repeat to the end.
  std::vector<char> candidate(bodies.size(), 0);
  for (const auto& b : bodies)
    candidate[static_cast<std::size_t>(b.id)] = b.rigid && !b.frozen && !std::binary_search(movers.begin(), movers.end(), b.id);
  const std::vector<std::pair<int, int>> rests = resting_pairs();  // (upper, lower)
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [upper, lower] : rests) {
      const auto u = static_cast<std::size_t>(upper), l = static_cast<std::size_t>(lower);
      if (candidate[u] && !candidate[l] && !bodies[l].frozen) {
        candidate[u] = 0;
        changed = true;
      }
    }
  }
  std::vector<int> frozen_now;
  for (auto& b : bodies) {
    if (candidate[static_cast<std::size_t>(b.id)]) {
      freeze(b);
      frozen_now.push_back(b.id);
    }
  }
  return frozen_now;
}

void World::Impl::thaw_disturbed() {
  const double g_dt = 9.81 * scene.drop.time_step;
  std::vector<int> wake;
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *dispatcher.getManifoldByIndexInternal(m);
    const btCollisionObject* a = manifold.getBody0();
    const btCollisionObject* b = manifold.getBody1();
    if (a->getUserIndex2() != kKindObject || b->getUserIndex2() != kKindObject || manifold.getNumContacts() == 0) continue;
    const Body& ba = bodies[static_cast<std::size_t>(a->getUserIndex())];
    const Body& bb = bodies[static_cast<std::size_t>(b->getUserIndex())];
    if (ba.frozen == bb.frozen) continue;
    const Body& frozen = ba.frozen ? ba : bb;
    const Body& active = ba.frozen ? bb : ba;
    // Supported by a body that moves: it would follow it.
    const int dir = support_direction(manifold);
    bool disturbed = ba.frozen ? dir > 0 : dir < 0;
    // Pushed harder than the mover's own weight (an impact, not a body resting or creeping on it).
    double impulse = 0.0;
    for (int c = 0; c < manifold.getNumContacts(); ++c) impulse += manifold.getContactPoint(c).getAppliedImpulse();
    disturbed = disturbed || impulse > 2.0 * shapes[static_cast<std::size_t>(active.model)].mass * g_dt;
    if (disturbed) wake.push_back(frozen.id);
  }
  for (int id : wake) thaw(bodies[static_cast<std::size_t>(id)]);
}

void World::Impl::thaw_threatened(const btCollisionObject* carried) {
  // Faster than this at its extremity a body falls (after 13 mm of free fall) or tumbles; a body
  // creeping or rocking on the pile does not thaw its neighbours (measured: at 0.1 m/s piles of
  // 50 and 100 castings took ~10-60 % more steps, thawed bodies disturbing the next ones).
  constexpr double kImpactSpeed = 0.5;
  const auto fast = [&](const Body& b) {
    const btRigidBody& r = *b.rigid;
    return r.getLinearVelocity().length() +
               r.getAngularVelocity().length() * shapes[static_cast<std::size_t>(b.model)].bounding_radius >
           kImpactSpeed;
  };
  btOverlappingPairCache* cache = broadphase.getOverlappingPairCache();
  std::vector<int> wake;
  // The broadphase pairs: boxes fattened by the contact threshold and this step's predicted motion.
  for (int p = 0; p < cache->getNumOverlappingPairs(); ++p) {
    const btBroadphasePair& pair = cache->getOverlappingPairArray()[p];
    const auto* a = static_cast<const btCollisionObject*>(pair.m_pProxy0->m_clientObject);
    const auto* b = static_cast<const btCollisionObject*>(pair.m_pProxy1->m_clientObject);
    if (a->getUserIndex2() != kKindObject || b->getUserIndex2() != kKindObject) continue;
    const Body& ba = bodies[static_cast<std::size_t>(a->getUserIndex())];
    const Body& bb = bodies[static_cast<std::size_t>(b->getUserIndex())];
    if (!ba.rigid || !bb.rigid || ba.frozen == bb.frozen) continue;
    const Body& mover = ba.frozen ? bb : ba;
    if (mover.rigid.get() != carried && fast(mover)) wake.push_back(ba.frozen ? ba.id : bb.id);
  }
  for (int id : wake) thaw(bodies[static_cast<std::size_t>(id)]);
}

std::vector<int> World::Impl::dependents(std::vector<int> seeds) const {
  std::vector<char> dependent(bodies.size(), 0);
  for (int id : seeds) dependent[static_cast<std::size_t>(id)] = bodies[static_cast<std::size_t>(id)].rigid ? 1 : 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
      const btPersistentManifold& manifold = *dispatcher.getManifoldByIndexInternal(m);
      const btCollisionObject* a = manifold.getBody0();
      const btCollisionObject* b = manifold.getBody1();
      if (a->getUserIndex2() != kKindObject || b->getUserIndex2() != kKindObject) continue;
      const auto ia = static_cast<std::size_t>(a->getUserIndex()), ib = static_cast<std::size_t>(b->getUserIndex());
      if (dependent[ia] == dependent[ib]) continue;
      const int dir = support_direction(manifold, 0.002f);
      if (dir == 0) {
        // Touching side by side (leaning, wedged) or not within 2 mm: only a touch counts.
        bool touch = false;
        for (int c = 0; c < manifold.getNumContacts() && !touch; ++c) touch = manifold.getContactPoint(c).getDistance() < 0.002f;
        if (!touch) continue;
      } else if ((dir > 0) == (dependent[ia] != 0)) {
        continue;  // the moving one rests on the other: lighter, the other stays put
      }
      dependent[ia] = dependent[ib] = 1;
      changed = true;
    }
  }
  std::vector<int> out;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (dependent[i]) out.push_back(static_cast<int>(i));
  }
  return out;
}

std::vector<std::pair<int, int>> World::Impl::resting_pairs() const {
  std::vector<std::pair<int, int>> rests;
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *dispatcher.getManifoldByIndexInternal(m);
    const btCollisionObject* a = manifold.getBody0();
    const btCollisionObject* b = manifold.getBody1();
    if (a->getUserIndex2() != kKindObject || b->getUserIndex2() != kKindObject) continue;
    const int dir = support_direction(manifold);
    if (dir > 0) rests.emplace_back(a->getUserIndex(), b->getUserIndex());
    if (dir < 0) rests.emplace_back(b->getUserIndex(), a->getUserIndex());
  }
  return rests;
}

bool World::Impl::all_inactive() const {
  return std::all_of(bodies.begin(), bodies.end(), [](const Body& b) { return !b.rigid || b.frozen || !b.rigid->isActive(); });
}

SettleReport World::Impl::settle() {
  SettleReport report;
  const bool resume = at_rest;
  at_rest = false;
  activate_all();
  if (resume) {
    // The pile was settled and only lost bodies: what did not depend on them is at rest as the
    // window test would find it, so it starts frozen (thawed as usual if something reaches it).
    freeze_quiet(dependents(disturbed));
  }
  disturbed.clear();
  const DropParams& d = scene.drop;
  const int max_steps = static_cast<int>(std::ceil(d.max_time / d.time_step));
  const int window_steps = std::max(1, static_cast<int>(std::ceil(d.settle_window / d.time_step)));
  const double window = window_steps * d.time_step;
  // The window slides: poses are kept every `stride` steps and each checkpoint compares the
  // present with the pose one window ago, so the pile counts as settled one window after its last
  // motion, not up to two windows (back-to-back windows wait for the next window boundary).
  int slices = 1;
  for (int s : {6, 5, 4, 3, 2}) {
    if (window_steps % s == 0) {
      slices = s;
      break;
    }
  }
  const int stride = window_steps / slices;
  // Motion over a window, not instantaneous velocity: resting contacts in Bullet keep a small
  // limit-cycle jiggle (velocity above the thresholds, no net motion) that must count as settled.
  const auto poses = [&] {
    std::vector<btTransform> out(bodies.size(), btTransform::getIdentity());
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      if (bodies[i].rigid) out[i] = bodies[i].rigid->getWorldTransform();
    }
    return out;
  };
  const auto moved = [&](std::size_t i, const std::vector<btTransform>& start) {
    const btTransform& now = bodies[i].rigid->getWorldTransform();
    const double dp = (now.getOrigin() - start[i].getOrigin()).length();
    btQuaternion q;
    (start[i].getBasis().transpose() * now.getBasis()).getRotation(q);
    const double angle = q.getAngle();
    return dp > d.settle_linear * window || std::min(angle, 2 * M_PI - angle) > d.settle_angular * window;
  };
  // history.front() is the pose one window before history.back() once it holds slices + 1 checkpoints.
  std::deque<std::vector<btTransform>> history{poses()};
  int since_checkpoint = 0;
  std::vector<int> movers;  ///< ids that moved over the window at the last check
  bool checked = false;
  // Freezing holds a quiet body where it is, and one frozen while it only began to tip or slide
  // (slower than the thresholds over a window) would stay there unsupported (a drop of 20 castings,
  // seed 3: thawed after the settle, five bodies then moved 3-20 mm). Before the pile counts as
  // settled, the bodies frozen in this settle are thawed for a few steps; one that then speeds up
  // was held by the freezing alone, and the settle goes on. A body is checked so once per settle:
  // one rocking in place is fast at times without going anywhere (a casting on its cylinder, trial
  // 14 of the gate: checked again and again, it held the settle to max_time).
  std::vector<char> frozen_here(bodies.size(), 0), let_go(bodies.size(), 0);
  const auto confirmed = [&] {
    std::vector<int> probe;
    for (auto& b : bodies)
      if (b.rigid && b.frozen && frozen_here[static_cast<std::size_t>(b.id)]) probe.push_back(b.id);
    if (probe.empty()) return true;
    for (int id : probe) thaw(bodies[static_cast<std::size_t>(id)]);
    for (int k = 0; k < kConfirmSteps && report.steps < max_steps; ++k) {
      step();
      ++report.steps;
    }
    std::fill(frozen_here.begin(), frozen_here.end(), 0);
    bool quiet = true;
    for (const auto& b : bodies) {
      // Bodies that only rest on the thawed ones move too; one found fast before is not held back again.
      if (!b.rigid || let_go[static_cast<std::size_t>(b.id)]) continue;
      const btRigidBody& r = *b.rigid;
      const double speed = r.getLinearVelocity().length() +
                           r.getAngularVelocity().length() * shapes[static_cast<std::size_t>(b.model)].bounding_radius;
      if (speed > kConfirmSpeed) {
        let_go[static_cast<std::size_t>(b.id)] = 1;
        quiet = false;
      }
    }
    return quiet;
  };
  const auto restart_window = [&] {
    history.assign(1, poses());
    since_checkpoint = 0;
    checked = false;
  };
  while (report.steps < max_steps) {
    // Every body frozen or asleep: no step can move one, so the window test would pass as soon as
    // the window slides past the last motion, on these very poses.
    if (all_inactive()) {
      if (!confirmed()) {
        restart_window();
        continue;
      }
      report.settled = true;
      break;
    }
    thaw_threatened();
    step();
    ++report.steps;
    ++since_checkpoint;
    thaw_disturbed();
    std::size_t before = report.left_bin.size();
    remove_escaped(report.left_bin);
    if (report.left_bin.size() != before) {
      history.assign(1, poses());
      since_checkpoint = 0;
      checked = false;
      continue;
    }
    if (since_checkpoint < stride) continue;
    since_checkpoint = 0;
    history.push_back(poses());
    if (history.size() <= static_cast<std::size_t>(slices)) continue;
    const std::vector<btTransform>& window_start = history.front();
    movers.clear();
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      if (bodies[i].rigid && moved(i, window_start)) movers.push_back(bodies[i].id);
    }
    checked = true;
    if (spdlog::should_log(spdlog::level::trace)) {
      // Where a slow settle spends its windows: how many bodies still move, how deep contacts are.
      const std::size_t moving = movers.size();
      double depth = 0.0;
      for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
        const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
        for (int c = 0; c < manifold->getNumContacts(); ++c)
          depth = std::max(depth, -static_cast<double>(manifold->getContactPoint(c).getDistance()));
      }
      spdlog::trace("sim: settle t = {:.3f} s: {} bodies moved over the last window, deepest contact {:.2f} mm", time, moving,
                    1000.0 * depth);
    }
    if (movers.empty()) {
      if (!confirmed()) {
        restart_window();
        continue;
      }
      report.settled = true;
      break;
    }
    // Per-body sleep: Bullet sleeps whole islands, and a pile is one island as long as any body
    // on it still rocks, so every pair of the quiet pile was computed for the whole tail of the
    // settle (most of its time); frozen bodies split the island and drop those pairs.
    for (int id : freeze_quiet(movers)) frozen_here[static_cast<std::size_t>(id)] = !let_go[static_cast<std::size_t>(id)];
    history.pop_front();
  }
  thaw_all();
  if (!report.settled) {
    // The movers of the last window check; without one (max_time shorter than a window, or a
    // removal just before the end) the bodies above the thresholds now.
    if (checked) report.still_moving = movers;
    for (std::size_t i = 0; i < bodies.size() && !checked; ++i) {
      const btRigidBody* r = bodies[i].rigid.get();
      if (r && (r->getLinearVelocity().length() >= d.settle_linear || r->getAngularVelocity().length() >= d.settle_angular))
        report.still_moving.push_back(bodies[i].id);
    }
    spdlog::warn("sim: {} bodies still moving after {} s", report.still_moving.size(), d.max_time);
  }
  for (auto& b : bodies) {
    if (b.rigid) b.rigid->setDamping(kLinearDamping, kAngularDamping);
  }
  report.settle_time = report.steps * d.time_step;
  std::sort(report.left_bin.begin(), report.left_bin.end());
  for (auto& b : bodies) b.last_X_WO = X_WO(b);
  at_rest = report.settled;
  return report;
}

double World::Impl::pile_top() const {
  double top = 0.0;
  for (const auto& b : bodies) {
    if (!b.rigid) continue;
    btVector3 lo, hi;
    b.rigid->getAabb(lo, hi);
    top = std::max(top, static_cast<double>(hi.z()));
  }
  return top;
}

World::World(const Scene& scene, std::vector<ObjectModel> models_per_spec)
    : World(scene, compile_physics(scene, std::move(models_per_spec))) {}
World::World(const Scene& scene, std::shared_ptr<const PhysicsModel> physics) {
  require_input(physics != nullptr, scene_label(scene) + ": no physics model: expected one compiled from the scene's models");
  impl_ = std::make_unique<Impl>(scene, std::move(physics));
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

SettleReport World::populate(Rng& rng) {
  require_input(!impl_->populated, scene_label(impl_->scene) + ": populate called twice: expected a fresh World per trial");
  impl_->populated = true;
  switch (impl_->scene.drop.layout) {
    case LayoutKind::kHeap:
      return impl_->populate_heap(rng);
    case LayoutKind::kPaperSim:
      return impl_->populate_paper_sim(rng);
    case LayoutKind::kExplicit:
      return impl_->populate_explicit();
  }
  return {};
}

SettleReport World::settle() { return impl_->settle(); }

int World::add_object(int model, const Pose& X_WO) { return impl_->add(model, X_WO); }

std::vector<ObjectState> World::ground_truth() const {
  std::vector<ObjectState> out;
  for (const auto& b : impl_->bodies) out.push_back({b.id, b.model, impl_->X_WO(b), b.rigid != nullptr});
  return out;
}

std::vector<std::pair<int, int>> World::support_graph() const {
  std::vector<std::pair<int, int>> pairs;
  btDispatcher& dispatcher = impl_->dispatcher;
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
    const auto* a = manifold->getBody0();
    const auto* b = manifold->getBody1();
    if (a->getUserIndex2() != kKindObject || b->getUserIndex2() != kKindObject) continue;
    // Within 2 mm: the log's support graph counts near contacts too.
    const int dir = support_direction(*manifold, 0.002f);
    if (dir > 0) pairs.emplace_back(a->getUserIndex(), b->getUserIndex());
    if (dir < 0) pairs.emplace_back(b->getUserIndex(), a->getUserIndex());
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

ContactStats World::contact_stats() const {
  ContactStats stats;
  stats.broadphase_pairs = impl_->broadphase.getOverlappingPairCache()->getNumOverlappingPairs();
  btDispatcher& dispatcher = impl_->dispatcher;
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
    if (manifold->getNumContacts() == 0) continue;
    const int kind0 = manifold->getBody0()->getUserIndex2();
    const int kind1 = manifold->getBody1()->getUserIndex2();
    const bool objects = kind0 == kKindObject && kind1 == kKindObject;
    const bool bin = (kind0 == kKindBin && kind1 == kKindObject) || (kind0 == kKindObject && kind1 == kKindBin);
    if (!objects && !bin) continue;
    (objects ? stats.object_pairs : stats.bin_pairs) += 1;
    for (int c = 0; c < manifold->getNumContacts(); ++c) {
      ++stats.contact_points;
      // Distances are between the margin-inflated shapes, i.e. the true surfaces.
      const double depth = -static_cast<double>(manifold->getContactPoint(c).getDistance());
      double& worst = objects ? stats.max_penetration : stats.max_bin_penetration;
      worst = std::max(worst, depth);
    }
  }
  for (const auto& b : impl_->bodies) {
    if (b.rigid && b.rigid->isActive()) ++stats.awake_bodies;
  }
  return stats;
}

int World::hull_vertex_count(int model) const { return impl_->physics->hull_vertex_count(model); }

int World::primitive_part_count(int model) const { return impl_->physics->primitive_part_count(model); }

std::vector<int> World::in_bin() const {
  std::vector<int> ids;
  for (const auto& b : impl_->bodies) {
    if (b.rigid) ids.push_back(b.id);
  }
  return ids;
}

void World::remove(int id) { impl_->remove(id); }
const Scene& World::scene() const { return impl_->scene; }
const std::vector<ObjectModel>& World::models() const { return impl_->models; }
double World::time() const { return impl_->time; }

}  // namespace binpick::sim
