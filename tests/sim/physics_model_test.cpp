#include "binpick/sim/physics_model.hpp"

#include "binpick/core/error.hpp"
#include "binpick/sim/world.hpp"
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace binpick::sim {
namespace {

using sim_test::make_casting_model;
using sim_test::make_scene;

std::string physics_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no InputError";
}

std::vector<ObjectState> drop(const Scene& scene, const std::shared_ptr<const PhysicsModel>& physics, std::uint64_t trial) {
  World w(scene, physics);
  Rng rng = make_rng(5, trial, "drop");
  w.populate(rng);
  return w.ground_truth();
}

void expect_identical(const std::vector<ObjectState>& a, const std::vector<ObjectState>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].in_bin, b[i].in_bin);
    for (int k = 0; k < 16; ++k) ASSERT_EQ(a[i].X_WO.matrix().data()[k], b[i].X_WO.matrix().data()[k]) << "object " << i;
  }
}

TEST(PhysicsModel, SharedShapesGiveTheSamePileAsOwnShapes) {
  const Scene scene = make_scene(12);
  const auto physics = compile_physics(scene, {make_casting_model()});
  World own(scene, {make_casting_model()});
  Rng rng = make_rng(5, 0, "drop");
  own.populate(rng);
  expect_identical(drop(scene, physics, 0), own.ground_truth());
  EXPECT_EQ(physics->hull_vertex_count(0), own.hull_vertex_count(0));
  EXPECT_EQ(physics->primitive_part_count(0), 2);
  EXPECT_EQ(physics->models().size(), 1u);
}

TEST(PhysicsModel, WorldsOnTwoThreadsShareOneModelAndKeepTheirOwnSleepingTime) {
  // Two scenes whose sleeping times differ (drop.settle_window), each dropped on its own thread
  // over the same shapes, must give what each gives alone: nothing of one World reaches the other.
  Scene quick = make_scene(12);
  Scene slow = quick;
  slow.drop.settle_window = 0.5;
  const auto physics = compile_physics(quick, {make_casting_model()});
  const auto alone_quick = drop(quick, physics, 1);
  const auto alone_slow = drop(slow, physics, 2);
  for (int round = 0; round < 2; ++round) {
    std::vector<ObjectState> quick_result, slow_result;
    std::thread other([&] { slow_result = drop(slow, physics, 2); });
    quick_result = drop(quick, physics, 1);
    other.join();
    expect_identical(quick_result, alone_quick);
    expect_identical(slow_result, alone_slow);
  }
}

TEST(PhysicsModel, WorldRejectsAModelCompiledForOtherDropParameters) {
  Scene scene = make_scene(1);
  const auto physics = compile_physics(scene, {make_casting_model()});
  scene.drop.margin = 0.002;
  EXPECT_EQ(physics_error_of([&] { World w(scene, physics); }),
            "scene 'sim-test': the physics model was compiled with drop.margin = 0.001000 and drop.decompose = true: expected "
            "the scene's values");
  EXPECT_EQ(physics_error_of([&] { World w(scene, std::shared_ptr<const PhysicsModel>{}); }),
            "scene 'sim-test': no physics model: expected one compiled from the scene's models");
}

TEST(PhysicsModel, ModelWithoutMassIsRejectedWhenCompiled) {
  ObjectModel m = make_casting_model();
  m.mass = 0.0;
  EXPECT_EQ(physics_error_of([&] { (void)compile_physics(make_scene(1), {m}); }),
            "model 'test_casting': mass = 0.000000: expected > 0 kg");
}

}  // namespace
}  // namespace binpick::sim
