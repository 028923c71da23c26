// The world role's library (services/world): the walkers of each tick, by the scenario's mover and
// by the shadow mover of the swap test, and the static world it publishes.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "uav/walkers.hpp"
#include "uav/world.hpp"
#include "world/step.hpp"
#include "world_fixtures.hpp"

namespace uav::world {
namespace {

// Two walkers: one back and forth along x from t = 1 s, one standing.
WorldConfig two_walkers() {
  WorldConfig w;
  Walker a;
  a.radius_m = 0.3;
  a.height_m = 1.8;
  a.speed_mps = 1.0;
  a.start_s = 1.0;
  a.mode = Walker::Mode::kBackAndForth;
  a.waypoints_m = {{0.0, 0.0}, {4.0, 0.0}};
  Walker b;
  b.radius_m = 0.4;
  b.height_m = 2.0;
  b.speed_mps = 0.0;
  b.waypoints_m = {{2.0, 3.0}};
  w.walkers = {a, b};
  return w;
}

TickInfo tick(std::int64_t k, double dt = 0.01) {
  return TickInfo{k, static_cast<double>(k) * dt, dt, 0};
}

VehicleSample vehicle_at(const math::Vec3& p, const math::Vec3& v) {
  VehicleSample s;
  s.position_m = p;
  s.velocity_mps = v;
  return s;
}

TEST(WorldRole, TheScenarioMoverGivesEachWalkerWhereItsPathHasItAtTheTick) {
  // GIVEN the scenario's mover over two walkers
  const WorldConfig w = two_walkers();
  Step step(std::make_unique<ScenarioMover>(w));
  const std::vector<WalkerPath> paths = walker_paths(w);
  for (const std::int64_t k : {0, 50, 100, 250, 600}) {
    // WHEN the world steps tick k
    const WalkersSample out = step.step({}, tick(k)).walkers;
    // THEN the sample is tagged with the tick and holds each walker, in the scenario's order, at
    // exactly the place and velocity of its path at the tick's time (the numbers every consumer
    // computed from the scenario before the walkers were on the wire), with its size
    EXPECT_EQ(out.tick, k);
    EXPECT_DOUBLE_EQ(out.time_s, static_cast<double>(k) * 0.01);
    ASSERT_EQ(out.walkers.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      const WalkerState st = paths[i].at(out.time_s);
      EXPECT_EQ(out.walkers[i].position_m, st.position_m) << "walker " << i << " tick " << k;
      EXPECT_EQ(out.walkers[i].velocity_mps, st.velocity_mps);
      EXPECT_EQ(out.walkers[i].radius_m, w.walkers[i].radius_m);
      EXPECT_EQ(out.walkers[i].height_m, w.walkers[i].height_m);
    }
  }
  // AND at 2.5 s the first walker, started at 1 s at 1 m/s, is 1.5 m along x, walking +x
  const WalkersSample at = step.step({}, tick(250)).walkers;
  EXPECT_NEAR(at.walkers[0].position_m.x(), 1.5, 1e-12);
  EXPECT_NEAR(at.walkers[0].velocity_mps.x(), 1.0, 1e-12);
}

TEST(WorldRole, AWorldWithoutWalkersStillAnswersTheTick) {
  // GIVEN a world without walkers WHEN the world steps THEN it writes an empty list tagged with
  // the tick: the consumers wait for world/walkers of every tick, so the answer must come
  Step step(std::make_unique<ScenarioMover>(WorldConfig{}));
  const WalkersSample out = step.step({}, tick(7)).walkers;
  EXPECT_EQ(out.tick, 7);
  EXPECT_TRUE(out.walkers.empty());
  EXPECT_FALSE(step.needs_vehicles());
}

TEST(WorldRole, TheShadowWalkerAppearsOnTheVehicleFromItsStart) {
  // GIVEN the shadow mover over the two walkers, from 3 s on
  const WorldConfig w = two_walkers();
  Step step(std::make_unique<ShadowMover>(w, 3.0));
  EXPECT_TRUE(step.needs_vehicles());
  StepInputs in;
  in.vehicles = {vehicle_at({5.0, -1.0, 1.5}, {0.5, 0.2, 0.1}),
                 vehicle_at({9.0, 9.0, 1.0}, {0.0, 0.0, 0.0})};
  // WHEN it steps before 3 s THEN it has the scenario's walkers only
  EXPECT_EQ(step.step(in, tick(299)).walkers.walkers.size(), 2u);
  // WHEN it steps at 3 s THEN one walker more, last (index 2, what a crash event names), stands
  // where the first vehicle is, moving with its horizontal velocity, reaching 1 m above its
  // centre: the vehicle's sphere is inside it
  const std::vector<WalkerSample> ws = step.step(in, tick(300)).walkers.walkers;
  ASSERT_EQ(ws.size(), 3u);
  EXPECT_EQ(ws[2].position_m, math::Vec2(5.0, -1.0));
  EXPECT_EQ(ws[2].velocity_mps, math::Vec2(0.5, 0.2));
  EXPECT_DOUBLE_EQ(ws[2].radius_m, 0.6);
  EXPECT_DOUBLE_EQ(ws[2].height_m, 2.5);
  const auto n = nearest_walker(ws, in.vehicles[0].position_m);
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(n->walker, 2u);
  EXPECT_LT(n->distance_m, 0.0);
  // AND the scenario's walkers are where the scenario mover has them
  const std::vector<WalkerSample> plain =
      ScenarioMover(w).walkers({}, static_cast<double>(300) * 0.01);
  EXPECT_EQ(ws[0].position_m, plain[0].position_m);
  EXPECT_EQ(ws[1].position_m, plain[1].position_m);
  // AND without a vehicle sample (none yet) there is no shadow
  EXPECT_EQ(step.step({}, tick(400)).walkers.walkers.size(), 2u);
}

TEST(WorldRole, TheShadowStartsOnATickAfterSettling) {
  // GIVEN a 20 s run at 100 Hz settling for 5 s THEN the shadow starts at 10 s, on tick 1000
  Scenario s;
  s.run.duration_s = 20.0;
  s.run.rate_hz = 100.0;
  s.run.settle_s = 5.0;
  EXPECT_DOUBLE_EQ(shadow_start_s(s), static_cast<double>(1000) * s.run.dt());
  // AND a run that settles past half its length starts it after settling, on a tick
  s.run.settle_s = 12.345;
  EXPECT_DOUBLE_EQ(shadow_start_s(s), static_cast<double>(1235) * s.run.dt());
}

TEST(WorldRole, TheShadowNeedsRoomOnTheWire) {
  // GIVEN a world of 64 walkers, as many as world/walkers carries THEN no shadow can be added
  WorldConfig w;
  w.walkers.assign(64, Walker{});
  EXPECT_THROW(ShadowMover(w, 0.0), std::invalid_argument);
  EXPECT_THROW(Step(nullptr), std::invalid_argument);
}

TEST(WorldRole, TheStaticWorldIsTheScenariosObstaclesAndSurvivesTheWire) {
  // GIVEN a scenario with one box, 1 m wide around (3, 0, 0.5)
  Scenario s;
  s.world.resolution_m = 0.1;
  s.world.obstacles = {test::box({3.0, 0.0, 0.5}, {1.0, 1.0, 1.0})};
  // WHEN the world builds its map and it goes through the OctoMap stream of world/octomap
  const std::unique_ptr<octomap::OcTree> built = map(s);
  const std::unique_ptr<octomap::OcTree> wired = from_bytes(to_bytes(*built));
  // THEN the box is occupied and the space beside it is not, on both sides of the wire, and a
  // ray cast from the origin along x enters it at the same distance (2.5 m, its face)
  for (const auto* m : {built.get(), wired.get()}) {
    const octomap::OcTreeNode* in = m->search(3.0, 0.0, 0.5);
    ASSERT_NE(in, nullptr);
    EXPECT_TRUE(m->isNodeOccupied(in));
    const octomap::OcTreeNode* out = m->search(1.0, 0.0, 0.5);
    EXPECT_TRUE(out == nullptr || !m->isNodeOccupied(out));
  }
  const auto a = first_occupied(*built, {0.0, 0.0, 0.5}, {1.0, 0.0, 0.0}, 0.0, 5.0);
  const auto b = first_occupied(*wired, {0.0, 0.0, 0.5}, {1.0, 0.0, 0.0}, 0.0, 5.0);
  ASSERT_TRUE(a.has_value());
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR(*a, 2.5, 0.1);
  EXPECT_EQ(*a, *b);
  EXPECT_EQ(Clearance(*built).clearance({1.0, 0.0, 0.5}, 0.3),
            Clearance(*wired).clearance({1.0, 0.0, 0.5}, 0.3));
}

TEST(WorldRole, TheWalkersOfATickGiveTheNumbersOfTheirPaths) {
  // GIVEN the walkers at 2.5 s as the world publishes them and as paths at that time
  const WorldConfig w = two_walkers();
  const std::vector<WalkerPath> paths = walker_paths(w);
  const std::vector<WalkerSample> ws = walkers_at(paths, 2.5);
  // THEN a ray and a clearance query give the same bits from either: what a consumer computes
  // from world/walkers is what it computed from the scenario
  const math::Vec3 origin(1.5, -2.0, 1.0), up_y(0.0, 1.0, 0.0);
  const auto from_samples = cast_walkers(ws, origin, up_y, 0.1, 5.0);
  const auto from_paths = cast_walkers(paths, 2.5, origin, up_y, 0.1, 5.0);
  ASSERT_TRUE(from_samples.has_value());
  ASSERT_TRUE(from_paths.has_value());
  EXPECT_EQ(from_samples->walker, 0u);
  EXPECT_EQ(from_samples->range_m, from_paths->range_m);
  EXPECT_NEAR(from_samples->range_m, 2.0 - 0.3, 1e-12);
  EXPECT_EQ(from_samples->state.velocity_mps, from_paths->state.velocity_mps);
  const math::Vec3 p(2.0, 2.0, 1.0);
  EXPECT_EQ(*walker_clearance(ws, p), *walker_clearance(paths, 2.5, p));
  EXPECT_EQ(nearest_walker(ws, p)->walker, 1u);
}

}  // namespace
}  // namespace uav::world
