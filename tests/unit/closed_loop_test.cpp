// The follow controller flying the rigid body (no DDS, lockstep at 100 Hz): a controller that
// takes over a tumbling or falling vehicle levels it first, then holds altitude; the land stage
// ends on the ground with the motors idle; a vehicle started on the ground takes off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "controller/follow_controller.hpp"
#include "dynamics/rigid_body.hpp"
#include "uav/math.hpp"
#include "uav/scenario.hpp"

namespace uav {
namespace {

using controller::FollowController;
using controller::Input;
using controller::Output;
using controller::Stage;
using dynamics::RigidBody;

constexpr double kDt = 0.01;

double tilt_of(const VehicleSample& v) {
  return std::acos(std::clamp(std::cos(v.euler_rad.x()) * std::cos(v.euler_rad.y()), -1.0, 1.0));
}

struct Loop {
  explicit Loop(const VehicleConfig& vehicle, ControllerConfig config = {})
      : body(vehicle), controller(config, vehicle) {}
  // One tick: the controller reads the state, the body integrates under its thrusts.
  Output tick(const Input& base) {
    Input in = base;
    in.vehicle = body.state();
    in.vehicle.tick = k;
    const Output out = controller.step(in, kDt);
    body.set_motor_thrusts(out.thrust_n);
    body.step(kDt);
    ++k;
    return out;
  }
  RigidBody body;
  FollowController controller;
  std::int64_t k = 0;
};

TEST(ClosedLoopTest, ATumblingFallingVehicleIsLevelledFirstThenHeld) {
  // GIVEN a vehicle at 3 m, rolled 1.4 rad and pitched -0.5 rad, falling at 2 m/s and turning,
  // taken over by a controller without a target (it holds where it is)
  VehicleConfig vehicle;
  vehicle.initial_position_m = {0.0, 0.0, 3.0};
  Loop loop(vehicle);
  VehicleSample start = loop.body.state();
  start.euler_rad = math::Vec3(1.4, -0.5, 0.3);
  start.velocity_mps = math::Vec3(0.5, 0.0, -2.0);
  start.body_rates_radps = math::Vec3(2.0, -1.0, 0.5);
  loop.body.set_state(start);
  // WHEN it flies 4 s
  int recovering_ticks = 0;
  double level_at = -1.0, level_z = 0.0, lowest = 1e9;
  bool altitude_law_while_tilted = false;
  for (int i = 0; i < 400; ++i) {
    const VehicleSample v = loop.body.state();
    const Output out = loop.tick(Input{});
    const bool recovering = std::string(out.reason) == "recovering attitude";
    recovering_ticks += recovering ? 1 : 0;
    if (!recovering && level_at < 0.0) {
      level_at = v.time_s;
      level_z = v.position_m.z();  // where the altitude law takes over: it holds this
    }
    // attitude first: while tilted beyond the limit the collective only carries the weight share
    // the tilt allows, it never climbs with the altitude law
    if (recovering && out.collective_thrust_n > vehicle.mass_kg * math::kGravity + 1e-9) {
      altitude_law_while_tilted = true;
    }
    lowest = std::min(lowest, v.position_m.z());
  }
  const VehicleSample end = loop.body.state();
  // THEN it is level within a quarter of a second, never touches the ground (it loses about
  // 1 m braking the fall), and at the end holds the altitude where it was levelled, still and level
  std::printf("levelled after %.2f s (%d recovery ticks); lowest %.3f m (lost %.3f m); end z %.3f\n",
              level_at, recovering_ticks, lowest, 3.0 - lowest, end.position_m.z());
  EXPECT_GT(recovering_ticks, 0);
  EXPECT_LT(level_at, 0.25);
  EXPECT_FALSE(altitude_law_while_tilted);
  EXPECT_GT(lowest, 1.5);
  EXPECT_LT(tilt_of(end), 0.02);
  EXPECT_LT(end.velocity_mps.norm(), 0.05);
  EXPECT_NEAR(end.position_m.z(), level_z, 0.05);
}

TEST(ClosedLoopTest, TheLandStageEndsOnTheGroundWithTheMotorsIdle) {
  // GIVEN a vehicle at 1.5 m whose target was lost long ago (target timeout, predict and hold
  // all past): the failsafe lands
  VehicleConfig vehicle;
  vehicle.initial_position_m = {0.0, 0.0, 1.5};
  ControllerConfig config;
  config.hold_s = 0.5;
  config.predict_s = 0.2;
  Loop loop(vehicle, config);
  Input in;
  in.has_target = true;
  in.target.time_s = -100.0;
  // WHEN it flies 10 s
  Output out;
  Stage last = Stage::kWait;
  for (int i = 0; i < 1000; ++i) {
    out = loop.tick(in);
    last = out.stage;
  }
  const VehicleSample end = loop.body.state();
  // THEN it is down on its feet, still, with zero thrust on every rotor
  EXPECT_EQ(last, Stage::kLand);
  EXPECT_STREQ(out.reason, "landed");
  EXPECT_NEAR(end.position_m.z(), vehicle.gear_height_m, 2e-3);
  EXPECT_LT(end.velocity_mps.norm(), 1e-3);
  for (double t : out.thrust_n) EXPECT_EQ(t, 0.0);
}

TEST(ClosedLoopTest, AVehicleOnTheGroundTakesOffToHold) {
  // GIVEN a vehicle standing on its feet and a controller without a target yet (wait: hold at
  // least kMinHoldAltitude)
  VehicleConfig vehicle;
  vehicle.initial_position_m = {0.0, 0.0, vehicle.gear_height_m};
  Loop loop(vehicle);
  // WHEN it flies 5 s
  for (int i = 0; i < 500; ++i) loop.tick(Input{});
  // THEN it hovers at the hold altitude
  const VehicleSample end = loop.body.state();
  EXPECT_NEAR(end.position_m.z(), controller::kMinHoldAltitude, 0.02);
  EXPECT_LT(end.velocity_mps.norm(), 0.05);
}

}  // namespace
}  // namespace uav
