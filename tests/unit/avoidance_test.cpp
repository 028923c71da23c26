// Unit tests of the avoidance field (report sections 4.3-4.6): the activation and blending
// shapes at their thresholds, the avoid-mode hysteresis, the vortex's rotation direction, and each
// heuristic switched on alone against the raw field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "avoidance/vortex_field.hpp"
#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::avoidance {
namespace {

using math::Vec2;
using math::Vec3;

constexpr double kTight = 1e-12;
constexpr double kReportDt = kReportStep_s;  // [s] one report step: alpha applies as it is
constexpr double kControlDt = 0.01;          // [s] 100 Hz, the default run rate

double deg(double degrees) { return degrees * math::kPi / 180.0; }

// The raw field of scenario 2: every heuristic off.
AvoidanceConfig raw_field() {
  AvoidanceConfig c;
  c.smoothing = false;
  c.saturation = false;
  c.damping = false;
  c.blending = false;
  c.hysteresis = false;
  return c;
}

// A point whose surface clearance from a vehicle at `vehicle` is `clearance_m`, in the world
// direction `angle_rad`.
Vec2 hit_at(double clearance_m, double angle_rad, const AvoidanceConfig& c,
            const Vec2& vehicle = Vec2::Zero()) {
  return vehicle +
         (c.drone_radius_m + clearance_m) * Vec2(std::cos(angle_rad), std::sin(angle_rad));
}

// A vehicle at the origin following a target whose virtual target (default follow distance
// 1.2 m, no lateral offset) is at (10, 0): the way forward is +x.
Input input_with(const std::vector<Vec2>& hits, const Vec2& velocity = Vec2::Zero()) {
  Input in;
  in.vehicle.position_m = Vec3(0.0, 0.0, 1.5);
  in.vehicle.velocity_mps = Vec3(velocity.x(), velocity.y(), 0.0);
  in.has_target = true;
  in.target.position_m = Vec3(11.2, 0.0, 0.0);
  in.target.yaw_rad = 0.0;
  in.hits_m = hits;
  return in;
}

AvoidanceSample one_step(const AvoidanceConfig& c, const Input& in, double dt = kControlDt) {
  VortexField field(c, ControllerConfig{});
  return field.step(in, dt);
}

// ---------------------------------------------------------------------------------------------
// sigma(d), section 4.3

TEST(Activation, IsZeroAtAndBeyondTheInfluenceRadiusAndContinuousThere) {
  // GIVEN d0 = 1.5 m, d_min = 0.25 m (defaults)
  const AvoidanceConfig c;
  // WHEN the clearance reaches d0 THEN the field vanishes, and just inside it is only as large as
  // the distance crossed (no jump when an obstacle enters the influence region)
  EXPECT_EQ(activation(1.5, c), 0.0);
  EXPECT_EQ(activation(1.5 + 1e-6, c), 0.0);
  EXPECT_EQ(activation(3.0, c), 0.0);
  EXPECT_NEAR(activation(1.5 - 1e-6, c), 1e-6 / 1.25, kTight);
}

TEST(Activation, IsOneAtAndBelowTheShapingLowerBoundAndContinuousThere) {
  // GIVEN d_min = 0.25 m: the shaped distance max(d, d_min) stops the growth at contact
  const AvoidanceConfig c;
  EXPECT_EQ(activation(0.25, c), 1.0);
  EXPECT_EQ(activation(0.1, c), 1.0);
  EXPECT_EQ(activation(0.0, c), 1.0);
  EXPECT_EQ(activation(-0.2, c), 1.0);
  EXPECT_NEAR(activation(0.25 + 1e-6, c), 1.0 - 1e-6 / 1.25, kTight);
}

TEST(Activation, StaysWithinTheUnitIntervalAndIsLinearBetweenItsBounds) {
  const AvoidanceConfig c;
  double previous = 2.0;
  for (double d = -1.0; d <= 3.0; d += 0.01) {
    const double s = activation(d, c);
    ASSERT_GE(s, 0.0) << d;
    ASSERT_LE(s, 1.0) << d;
    ASSERT_LE(s, previous) << "sigma must not grow with clearance, d = " << d;
    previous = s;
  }
  EXPECT_NEAR(activation(0.875, c), 0.5, kTight);    // midway between d_min and d0
  EXPECT_NEAR(activation(0.5625, c), 0.75, kTight);  // a quarter of the way in from d_min
}

TEST(Activation, TheFieldGrowsWithItsCube) {
  // GIVEN the raw field and one obstacle straight ahead
  const AvoidanceConfig c = raw_field();
  // WHEN it is midway (sigma = 0.5) or a quarter of the band from d_min (sigma = 0.75)
  const auto mid = one_step(c, input_with({hit_at(0.875, 0.0, c)}));
  const auto near = one_step(c, input_with({hit_at(0.5625, 0.0, c)}));
  // THEN the repulsion is k_rep sigma^3: gentle far away, steep close in
  EXPECT_NEAR(mid.repulsive.norm(), 0.8 * 0.125, kTight);
  EXPECT_NEAR(near.repulsive.norm(), 0.8 * 0.421875, kTight);
  EXPECT_NEAR(mid.vortex.norm(), 0.4 * 0.125, kTight);
}

TEST(Clearance, IsMeasuredFromTheVehicleSurface) {
  // GIVEN a hit 1.0 m from the centre of a vehicle of radius 0.35 m
  const AvoidanceConfig c = raw_field();
  const auto out = one_step(c, input_with({Vec2(0.0, 1.0)}));
  // THEN the clearance, and the field, are those of 0.65 m
  EXPECT_TRUE(out.obstacle_found);
  EXPECT_NEAR(out.closest_distance_m, 0.65, kTight);
  EXPECT_NEAR(out.repulsive.norm(), 0.8 * std::pow(activation(0.65, c), 3), kTight);
  // AND a hit inside the radius is contact, not a negative clearance
  const auto inside = one_step(c, input_with({Vec2(0.2, 0.0)}));
  EXPECT_EQ(inside.closest_distance_m, 0.0);
  EXPECT_NEAR(inside.repulsive.norm(), 0.8, kTight);
}

TEST(Clearance, NothingSensedGivesNoObstacleAndNoForce) {
  const AvoidanceSample out = one_step(AvoidanceConfig{}, input_with({}));
  EXPECT_FALSE(out.obstacle_found);
  EXPECT_EQ(out.closest_distance_m, -1.0);
  EXPECT_FALSE(out.avoid_mode);
  EXPECT_EQ(out.force, Vec2::Zero());
  EXPECT_EQ(out.blend_weight, 0.0);
}

// ---------------------------------------------------------------------------------------------
// w, section 4.5

TEST(BlendingWeight, IsZeroFromTheSoftEntryBandOutAndContinuousThere) {
  // GIVEN d_on = 0.6, d_off = 1.2, d_soft = 0.4: w_raw = (1.2 - (d + 0.4)) / 0.6
  const AvoidanceConfig c;
  EXPECT_NEAR(blending_weight(0.8, c), 0.0, kTight);  // d_off - d_soft
  EXPECT_EQ(blending_weight(0.81, c), 0.0);
  EXPECT_EQ(blending_weight(1.0, c), 0.0);
  EXPECT_EQ(blending_weight(5.0, c), 0.0);
  EXPECT_NEAR(blending_weight(0.8 - 1e-3, c), std::pow(1e-3 / 0.6, 3), kTight);
}

TEST(BlendingWeight, IsOneFromDOnMinusTheSoftBandInAndContinuousThere) {
  const AvoidanceConfig c;
  EXPECT_NEAR(blending_weight(0.2, c), 1.0, kTight);  // d_on - d_soft
  EXPECT_EQ(blending_weight(0.19, c), 1.0);
  EXPECT_EQ(blending_weight(0.0, c), 1.0);
  EXPECT_NEAR(blending_weight(0.2 + 1e-3, c), std::pow(1.0 - 1e-3 / 0.6, 3), kTight);
}

TEST(BlendingWeight, IsTheCubeOfTheClampedRamp) {
  const AvoidanceConfig c;
  EXPECT_NEAR(blending_weight(0.5, c), 0.125, kTight);  // ramp 0.5
  EXPECT_NEAR(blending_weight(0.35, c), std::pow(0.75, 3), kTight);
  for (double d = -1.0; d <= 3.0; d += 0.01) {
    const double w = blending_weight(d, c);
    ASSERT_GE(w, 0.0) << d;
    ASSERT_LE(w, 1.0) << d;
  }
}

TEST(BlendingWeight, ReachesTheControllerOnlyWhenBlendingIsOnAndAvoiding) {
  // GIVEN an obstacle at 0.5 m, inside d_on, so the avoid mode is on
  const AvoidanceConfig all;
  AvoidanceConfig no_blending = all;
  no_blending.blending = false;
  const Input in = input_with({hit_at(0.5, 0.0, all)});
  // THEN with blending the tracking is attenuated by w, without it (scenario 2) never
  const auto blended = one_step(all, in);
  ASSERT_TRUE(blended.avoid_mode);
  EXPECT_NEAR(blended.blend_weight, 0.125, kTight);
  EXPECT_EQ(one_step(no_blending, in).blend_weight, 0.0);
  // AND at 0.7 m, approached from outside d_on, the avoid mode is still off: no attenuation
  // although w(0.7) > 0
  ASSERT_GT(blending_weight(0.7, all), 0.0);
  const auto outside = one_step(all, input_with({hit_at(0.7, 0.0, all)}));
  EXPECT_FALSE(outside.avoid_mode);
  EXPECT_EQ(outside.blend_weight, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Avoid mode, section 4.6

TEST(Hysteresis, EntersBelowDOnHoldsInTheBandAndLeavesAboveDOff) {
  // GIVEN hysteresis with d_on = 0.6 m, d_off = 1.2 m
  const AvoidanceConfig c;
  VortexField field(c, ControllerConfig{});
  const auto at = [&](double clearance) {
    return field.step(input_with({hit_at(clearance, 0.0, c)}), kControlDt).avoid_mode;
  };
  // WHEN an obstacle approaches THEN avoidance starts only below d_on
  EXPECT_FALSE(at(1.0));
  EXPECT_FALSE(at(0.7));
  EXPECT_FALSE(at(0.61));
  EXPECT_TRUE(at(0.59));
  // WHEN it recedes THEN avoidance holds through the whole band, up to d_off
  EXPECT_TRUE(at(0.9));
  EXPECT_TRUE(at(1.19));
  EXPECT_FALSE(at(1.21));
  // AND once off it stays off in the band until d_on is crossed again
  EXPECT_FALSE(at(0.9));
  EXPECT_FALSE(at(0.61));
  EXPECT_TRUE(at(0.55));
  // AND losing sight of everything ends it
  EXPECT_FALSE(field.step(input_with({}), kControlDt).avoid_mode);
}

TEST(Hysteresis, ChatteringAroundOneThresholdDoesNotToggleTheMode) {
  // GIVEN a clearance oscillating by +-5 cm around d_on once the mode is on
  const AvoidanceConfig c;
  VortexField field(c, ControllerConfig{});
  ASSERT_TRUE(field.step(input_with({hit_at(0.5, 0.0, c)}), kControlDt).avoid_mode);
  for (int k = 0; k < 50; ++k) {
    const double clearance = 0.6 + (k % 2 == 0 ? 0.05 : -0.05);
    EXPECT_TRUE(field.step(input_with({hit_at(clearance, 0.0, c)}), kControlDt).avoid_mode) << k;
  }
}

TEST(Hysteresis, WithoutItTheModeFollowsTheInfluenceRadius) {
  // GIVEN no hysteresis (scenario 2): the raw field acts wherever it is non-zero
  AvoidanceConfig c;
  c.hysteresis = false;
  VortexField field(c, ControllerConfig{});
  const auto at = [&](double clearance) {
    return field.step(input_with({hit_at(clearance, 0.0, c)}), kControlDt);
  };
  const auto beyond = at(1.6);
  EXPECT_TRUE(beyond.obstacle_found);
  EXPECT_FALSE(beyond.avoid_mode);
  EXPECT_TRUE(at(1.4).avoid_mode);  // inside d0 but well outside d_on
  EXPECT_TRUE(at(0.5).avoid_mode);
  EXPECT_TRUE(at(1.49).avoid_mode);  // back out, inside d0: no memory
  EXPECT_FALSE(at(1.51).avoid_mode);
  EXPECT_TRUE(at(1.0).avoid_mode);  // and straight back in
  EXPECT_FALSE(field.step(input_with({}), kControlDt).avoid_mode);
}

TEST(Hysteresis, NoForceWhileTheModeIsOff) {
  // GIVEN an obstacle at 1.0 m, inside d0 but approached from outside d_on
  AvoidanceConfig c;
  c.smoothing = false;
  const Input in = input_with({hit_at(1.0, 0.0, c)});
  // THEN with hysteresis the field is withheld, while the raw field pushes already
  const auto held = one_step(c, in);
  EXPECT_FALSE(held.avoid_mode);
  EXPECT_EQ(held.force, Vec2::Zero());
  EXPECT_EQ(held.repulsive, Vec2::Zero());
  EXPECT_EQ(held.vortex, Vec2::Zero());
  EXPECT_GT(one_step(raw_field(), in).force.norm(), 0.01);
}

// ---------------------------------------------------------------------------------------------
// Direction of the field, sections 4.3, 4.4

TEST(Repulsion, PointsStraightAwayFromTheObstacleInEveryDirection) {
  const AvoidanceConfig c = raw_field();
  for (double a = -180.0; a < 180.0; a += 22.5) {
    const Vec2 u(std::cos(deg(a)), std::sin(deg(a)));
    const auto out = one_step(c, input_with({hit_at(0.5, deg(a), c)}));
    ASSERT_GT(out.repulsive.norm(), 0.0) << a;
    EXPECT_NEAR(out.repulsive.normalized().dot(u), -1.0, 1e-12) << a;
    EXPECT_NEAR(out.vortex.dot(u), 0.0, 1e-12) << "vortex must be tangential, angle " << a;
  }
}

TEST(Vortex, ObstaclesOnOppositeSidesOfThePathAreBypassedOnOppositeSides) {
  // GIVEN the way to the virtual target is +x, and an obstacle 20 degrees to its left or right
  const AvoidanceConfig c = raw_field();
  const auto left = one_step(c, input_with({hit_at(0.5, deg(20.0), c)}));
  const auto right = one_step(c, input_with({hit_at(0.5, deg(-20.0), c)}));
  // THEN an obstacle ahead-left is passed on its right (vortex toward -y), one ahead-right on its
  // left (+y): the short way round, away from the side the obstacle is on
  EXPECT_LT(left.vortex.y(), -0.1);
  EXPECT_GT(right.vortex.y(), 0.1);
  EXPECT_NEAR(left.vortex.y(), -right.vortex.y(), kTight);
  // AND both keep a component toward the target: the vehicle goes around, not back
  EXPECT_GT(left.vortex.x(), 0.0);
  EXPECT_GT(right.vortex.x(), 0.0);
}

TEST(Vortex, TheVirtualTargetNotTheTargetDecidesTheSide) {
  // GIVEN an obstacle dead ahead (+x) and a target walking +y at (5, 0.6): the target is to the
  // left of the obstacle line, but 1.2 m behind it, the virtual target (5, -0.6) is to the right
  const AvoidanceConfig c = raw_field();
  Input in = input_with({hit_at(0.5, 0.0, c)});
  in.target.position_m = Vec3(5.0, 0.6, 0.0);
  in.target.yaw_rad = math::kPi / 2.0;
  // THEN the vortex turns toward the virtual target's side
  EXPECT_LT(one_step(c, in).vortex.y(), -0.1);
  // AND moving the target so that its virtual target, (5, 0.6), is left of the line flips it
  in.target.position_m = Vec3(5.0, 1.8, 0.0);
  EXPECT_GT(one_step(c, in).vortex.y(), 0.1);
}

TEST(Vortex, LateralOffsetMovesTheVirtualTarget) {
  // GIVEN a target straight ahead walking +x and an obstacle dead ahead
  const AvoidanceConfig c = raw_field();
  ControllerConfig left_offset;
  left_offset.lateral_offset_m = 1.0;
  ControllerConfig right_offset;
  right_offset.lateral_offset_m = -1.0;
  const Input in = input_with({hit_at(0.5, 0.0, c)});
  VortexField to_left(c, left_offset);
  VortexField to_right(c, right_offset);
  // THEN the side follows the offset of the virtual target
  EXPECT_GT(to_left.step(in, kControlDt).vortex.y(), 0.1);
  EXPECT_LT(to_right.step(in, kControlDt).vortex.y(), -0.1);
  EXPECT_NEAR(virtual_target(in.target, left_offset).y(), 1.0, kTight);
  EXPECT_NEAR(virtual_target(in.target, left_offset).x(), 10.0, kTight);
}

TEST(Vortex, WithoutATargetTheVelocityDecidesTheSide) {
  // GIVEN no target and an obstacle dead ahead
  const AvoidanceConfig c = raw_field();
  Input in = input_with({hit_at(0.5, 0.0, c)});
  in.has_target = false;
  // THEN moving ahead-left the vehicle passes left, moving ahead-right it passes right
  in.vehicle.velocity_mps = Vec3(1.0, 0.3, 0.0);
  EXPECT_GT(one_step(c, in).vortex.y(), 0.1);
  in.vehicle.velocity_mps = Vec3(1.0, -0.3, 0.0);
  EXPECT_LT(one_step(c, in).vortex.y(), -0.1);
  // AND at rest the report's default for a zero cross product: counter-clockwise
  in.vehicle.velocity_mps = Vec3::Zero();
  EXPECT_GT(one_step(c, in).vortex.y(), 0.1);
}

TEST(Vortex, RotationDirectionIsTheSignOfTheCrossProduct) {
  EXPECT_EQ(rotation_direction(Vec2(1.0, 0.0), Vec2(0.0, 1.0)), 1);
  EXPECT_EQ(rotation_direction(Vec2(1.0, 0.0), Vec2(0.0, -1.0)), -1);
  EXPECT_EQ(rotation_direction(Vec2(1.0, 0.0), Vec2(2.0, 0.0)), 1);  // colinear: +1
  EXPECT_EQ(rotation_direction(Vec2(1.0, 0.0), Vec2::Zero()), 1);
}

// ---------------------------------------------------------------------------------------------
// Heuristics, section 4.6

TEST(Smoothing, StepResponseIsOneMinusOneMinusAlphaToTheNAtTheReportStep) {
  // GIVEN smoothing alone with alpha = 0.4, ticking at the report's 50 ms step
  AvoidanceConfig c = raw_field();
  c.smoothing = true;
  c.smoothing_factor = 0.4;
  const Input in = input_with({hit_at(0.5, deg(30.0), c)});
  const AvoidanceSample raw = one_step(raw_field(), in);
  ASSERT_GT(raw.force.norm(), 0.1);
  VortexField field(c, ControllerConfig{});
  // WHEN an obstacle appears and stays THEN after n ticks each part is 1 - 0.6^n of the raw one
  for (int n = 1; n <= 12; ++n) {
    const auto out = field.step(in, kReportDt);
    const double fraction = 1.0 - std::pow(0.6, n);
    EXPECT_NEAR((out.repulsive - fraction * raw.repulsive).norm(), 0.0, 1e-12) << n;
    EXPECT_NEAR((out.vortex - fraction * raw.vortex).norm(), 0.0, 1e-12) << n;
    EXPECT_NEAR((out.force - fraction * raw.force).norm(), 0.0, 1e-12) << n;
  }
}

TEST(Smoothing, KeepsTheReportsTimeConstantAtAnyRate) {
  // GIVEN the same filter ticking at 100 Hz, five ticks per report step
  AvoidanceConfig c = raw_field();
  c.smoothing = true;
  c.smoothing_factor = 0.2;
  const Input in = input_with({hit_at(0.5, 0.0, c)});
  const AvoidanceSample raw = one_step(raw_field(), in);
  VortexField field(c, ControllerConfig{});
  AvoidanceSample out;
  for (int n = 1; n <= 6; ++n) {
    for (int k = 0; k < 5; ++k) out = field.step(in, kControlDt);
    // THEN after each 50 ms the response is where the report's filter is after n steps
    EXPECT_NEAR((out.force - (1.0 - std::pow(0.8, n)) * raw.force).norm(), 0.0, 1e-12) << n;
  }
}

TEST(Smoothing, OffPassesTheRawFieldAndOnDecaysAfterTheObstacleIsGone) {
  AvoidanceConfig c = raw_field();
  const Input seen = input_with({hit_at(0.5, 0.0, c)});
  const AvoidanceSample raw = one_step(c, seen);
  // GIVEN smoothing off THEN the first tick already carries the whole field
  EXPECT_NEAR((one_step(c, seen, kReportDt).force - raw.force).norm(), 0.0, kTight);
  // GIVEN smoothing on and a settled filter WHEN the obstacle vanishes
  c.smoothing = true;
  c.smoothing_factor = 0.5;
  VortexField field(c, ControllerConfig{});
  for (int k = 0; k < 100; ++k) field.step(seen, kReportDt);
  const auto first = field.step(input_with({}), kReportDt);
  const auto second = field.step(input_with({}), kReportDt);
  // THEN the avoid mode ends at once but the force fades out, halving each step
  EXPECT_FALSE(first.avoid_mode);
  EXPECT_NEAR((first.force - 0.5 * raw.force).norm(), 0.0, 1e-12);
  EXPECT_NEAR((second.force - 0.25 * raw.force).norm(), 0.0, 1e-12);
}

TEST(Saturation, ClampsEachComponentOfTheTotalSeparately) {
  // GIVEN a strong repulsion at contact, 10 degrees off the x axis: raw (-2.95, -0.52)
  AvoidanceConfig c = raw_field();
  c.repulsive_gain = 3.0;
  c.vortex_gain = 0.0;
  c.max_force = 1.0;
  const Input in = input_with({hit_at(0.1, deg(10.0), c)});
  const auto raw = one_step(c, in);
  ASSERT_NEAR(raw.force.x(), -3.0 * std::cos(deg(10.0)), kTight);
  c.saturation = true;
  const auto clamped = one_step(c, in);
  // THEN x is clamped to -max_force while y, inside the limit, is untouched (a box, not a disc)
  EXPECT_EQ(clamped.force.x(), -1.0);
  EXPECT_NEAR(clamped.force.y(), -3.0 * std::sin(deg(10.0)), kTight);
  // AND the repulsive part itself is reported as it is
  EXPECT_NEAR((clamped.repulsive - raw.repulsive).norm(), 0.0, kTight);
  // AND both components beyond the limit are both clamped
  const auto diagonal = one_step(c, input_with({hit_at(0.1, deg(135.0), c)}));
  EXPECT_EQ(diagonal.force, Vec2(1.0, -1.0));
}

TEST(Damping, AnApproachingVehicleIsPushedBackHarderThanOneAtRest) {
  // GIVEN damping alone with gain 0.7 and an obstacle dead ahead at 0.5 m (sigma^3 = 0.512)
  AvoidanceConfig c = raw_field();
  c.damping = true;
  c.damping_gain = 0.7;
  const Vec2 hit = hit_at(0.5, 0.0, c);
  const double strength = std::pow(0.8, 3);
  const auto rest = one_step(c, input_with({hit}));
  const auto approaching = one_step(c, input_with({hit}, Vec2(0.8, 0.0)));
  // THEN at rest it is the bare repulsion, approaching at 0.8 m/s 0.7 * 0.8 more of it
  EXPECT_NEAR(rest.force.x(), -0.8 * strength, kTight);
  EXPECT_NEAR(approaching.force.x(), -(0.8 + 0.7 * 0.8) * strength, kTight);
  EXPECT_NEAR(approaching.force.y(), rest.force.y(), kTight);
  EXPECT_LT(approaching.force.x(), rest.force.x());
}

TEST(Damping, MovingAwayOrAlongTheObstacleAddsNothing) {
  AvoidanceConfig c = raw_field();
  c.damping = true;
  const Vec2 hit = hit_at(0.5, 0.0, c);
  const auto rest = one_step(c, input_with({hit}));
  const auto away = one_step(c, input_with({hit}, Vec2(-0.8, 0.0)));
  const auto along = one_step(c, input_with({hit}, Vec2(0.0, 1.0)));
  EXPECT_NEAR((away.force - rest.force).norm(), 0.0, kTight);
  EXPECT_NEAR((along.force - rest.force).norm(), 0.0, kTight);
  // AND with damping off an approach changes nothing either
  const auto undamped = one_step(raw_field(), input_with({hit}, Vec2(0.8, 0.0)));
  EXPECT_NEAR((undamped.force - rest.force).norm(), 0.0, kTight);
}

TEST(Damping, VanishesAtTheInfluenceRadius) {
  // GIVEN an approach at 1 m/s toward an obstacle just at d0: no field, so no damping either
  AvoidanceConfig c = raw_field();
  c.damping = true;
  const auto out = one_step(c, input_with({hit_at(1.5 - 1e-9, 0.0, c)}, Vec2(1.0, 0.0)));
  EXPECT_NEAR(out.force.norm(), 0.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Raw force from several hits

TEST(Combine, ClosestTakesTheNearestHitWhateverItsOrder) {
  const AvoidanceConfig c = raw_field();
  const Vec2 far = hit_at(0.9, deg(40.0), c);
  const Vec2 near = hit_at(0.5, deg(-30.0), c);
  const auto only_near = one_step(c, input_with({near}));
  const auto a = one_step(c, input_with({far, near}));
  const auto b = one_step(c, input_with({near, far}));
  EXPECT_NEAR(a.closest_distance_m, 0.5, kTight);
  EXPECT_NEAR((a.force - only_near.force).norm(), 0.0, kTight);
  EXPECT_NEAR((b.force - only_near.force).norm(), 0.0, kTight);
}

TEST(Combine, SumAddsEveryHit) {
  // GIVEN two hits symmetric about the path, 30 degrees left and right, at 0.5 m
  AvoidanceConfig c = raw_field();
  const Vec2 left = hit_at(0.5, deg(30.0), c);
  const Vec2 right = hit_at(0.5, deg(-30.0), c);
  const auto closest = one_step(c, input_with({left, right}));
  const auto only_left = one_step(c, input_with({left}));
  c.combine = AvoidanceConfig::Combine::kSum;
  const auto sum = one_step(c, input_with({left, right}));
  // THEN closest keeps the first of the tied hits and pushes sideways
  EXPECT_NEAR((closest.force - only_left.force).norm(), 0.0, kTight);
  EXPECT_GT(std::abs(closest.force.y()), 0.1);
  // AND sum cancels the sideways parts: twice the backward repulsion, twice the forward vortex
  const double strength = std::pow(0.8, 3);
  EXPECT_NEAR(sum.repulsive.x(), -2.0 * 0.8 * strength * std::cos(deg(30.0)), kTight);
  EXPECT_NEAR(sum.repulsive.y(), 0.0, kTight);
  EXPECT_NEAR(sum.vortex.x(), 2.0 * 0.4 * strength * std::sin(deg(30.0)), kTight);
  EXPECT_NEAR(sum.vortex.y(), 0.0, kTight);
  // AND the same point seen twice counts twice
  const auto twice = one_step(c, input_with({left, left}));
  EXPECT_NEAR((twice.force - 2.0 * only_left.force).norm(), 0.0, kTight);
}

// ---------------------------------------------------------------------------------------------
// Switches and determinism

TEST(Enabled, FalseGivesNoAvoidanceButStillReportsTheClearance) {
  AvoidanceConfig c;
  c.enabled = false;
  VortexField field(c, ControllerConfig{});
  for (int k = 0; k < 5; ++k) {
    const auto out = field.step(input_with({hit_at(0.1, 0.0, c)}, Vec2(1.0, 0.0)), kControlDt);
    EXPECT_EQ(out.force, Vec2::Zero());
    EXPECT_EQ(out.repulsive, Vec2::Zero());
    EXPECT_EQ(out.vortex, Vec2::Zero());
    EXPECT_EQ(out.blend_weight, 0.0);
    EXPECT_FALSE(out.avoid_mode);
    EXPECT_TRUE(out.obstacle_found);
    EXPECT_NEAR(out.closest_distance_m, 0.1, kTight);
  }
}

TEST(AllHeuristics, BoundTheForceWhereTheRawFieldDoesNot) {
  // GIVEN scenario 2 and 3 gains, an approach at 1 m/s summed over three hits at contact
  AvoidanceConfig raw = raw_field();
  raw.combine = AvoidanceConfig::Combine::kSum;
  raw.damping = true;  // make the raw sum larger still
  raw.repulsive_gain = 0.7;
  raw.vortex_gain = 0.7;
  AvoidanceConfig all = raw;
  all.smoothing = true;
  all.saturation = true;
  all.blending = true;
  all.hysteresis = true;
  const Input in =
      input_with({hit_at(0.1, deg(-10.0), raw), hit_at(0.1, 0.0, raw), hit_at(0.1, deg(10.0), raw)},
                 Vec2(1.0, 0.0));
  VortexField unbounded(raw, ControllerConfig{});
  VortexField stabilised(all, ControllerConfig{});
  for (int k = 0; k < 20; ++k) {
    const auto r = unbounded.step(in, kControlDt);
    const auto s = stabilised.step(in, kControlDt);
    EXPECT_GT(r.force.cwiseAbs().maxCoeff(), 1.5) << k;
    EXPECT_LE(s.force.cwiseAbs().maxCoeff(), 1.0) << k;
    EXPECT_EQ(r.blend_weight, 0.0);
    EXPECT_EQ(s.blend_weight, 1.0);
  }
}

// A scripted pass: the vehicle flies along x past a row of hits that come and go.
std::vector<AvoidanceSample> scripted_run(VortexField& field) {
  std::vector<AvoidanceSample> out;
  for (int k = 0; k < 400; ++k) {
    const double t = k * kControlDt;
    const Vec2 q(0.8 * t, 0.3 * std::sin(t));
    Input in = input_with({});
    in.vehicle.tick = k;
    in.vehicle.time_s = t;
    in.vehicle.position_m = Vec3(q.x(), q.y(), 1.5);
    in.vehicle.velocity_mps = Vec3(0.8, 0.3 * std::cos(t), 0.0);
    in.target.position_m = Vec3(q.x() + 1.2, 0.0, 0.0);
    for (int i = 0; i < 8; ++i) {
      const Vec2 pole(1.0 + 0.7 * i, (i % 2 == 0 ? 0.8 : -0.9));
      if ((pole - q).norm() < 1.8 && (k + i) % 7 != 0) in.hits_m.push_back(pole);
    }
    out.push_back(field.step(in, kControlDt));
  }
  return out;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool identical(const AvoidanceSample& a, const AvoidanceSample& b) {
  return a.tick == b.tick && same_bits(a.time_s, b.time_s) && same_bits(a.force.x(), b.force.x()) &&
         same_bits(a.force.y(), b.force.y()) && same_bits(a.repulsive.x(), b.repulsive.x()) &&
         same_bits(a.repulsive.y(), b.repulsive.y()) && same_bits(a.vortex.x(), b.vortex.x()) &&
         same_bits(a.vortex.y(), b.vortex.y()) && same_bits(a.blend_weight, b.blend_weight) &&
         a.avoid_mode == b.avoid_mode && a.obstacle_found == b.obstacle_found &&
         same_bits(a.closest_distance_m, b.closest_distance_m);
}

TEST(Determinism, SameInputsGiveTheSameOutputsBitForBitAndResetStartsOver) {
  const AvoidanceConfig c;
  VortexField first(c, ControllerConfig{});
  VortexField second(c, ControllerConfig{});
  const auto a = scripted_run(first);
  const auto b = scripted_run(second);
  first.reset();
  const auto again = scripted_run(first);
  ASSERT_EQ(a.size(), b.size());
  int avoiding = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(identical(a[k], b[k])) << k;
    EXPECT_TRUE(identical(a[k], again[k])) << k;
    avoiding += a[k].avoid_mode ? 1 : 0;
  }
  // The run must exercise the field, or this test would compare zeros.
  EXPECT_GT(avoiding, 20);
  EXPECT_EQ(a.back().tick, 399);
}

}  // namespace
}  // namespace uav::avoidance

namespace uav::avoidance {
namespace {

TEST(ClassicalField, WithoutShapingTheForceIsSectionFourOneAndUnbounded) {
  // GIVEN shaping off (scenario 2) WHEN an obstacle is at centre distance d THEN the repulsion
  // is k_rep (1/d - 1/d0) / d^2 (report section 4.1): zero at d0 and growing without bound
  // as d -> 0, where the shaped field stays at most k_rep.
  AvoidanceConfig c;
  c.shaping = false;
  c.smoothing = false;
  c.saturation = false;
  c.damping = false;
  c.hysteresis = false;
  c.blending = false;
  const double d0 = c.influence_m + c.drone_radius_m;
  EXPECT_DOUBLE_EQ(classical_strength(d0, c), 0.0);
  EXPECT_NEAR(classical_strength(0.5, c), (1.0 / 0.5 - 1.0 / d0) / 0.25, 1e-12);
  VortexField field(c, ControllerConfig{});
  Input in;
  in.vehicle.position_m = {0.0, 0.0, 1.5};
  in.hits_m = {math::Vec2(0.4, 0.0)};
  const AvoidanceSample near = field.step(in, 0.01);
  EXPECT_NEAR(near.repulsive.x(), -c.repulsive_gain * classical_strength(0.4, c), 1e-12);
  EXPECT_GT(near.repulsive.norm(), 5.0 * c.repulsive_gain);  // far beyond the shaped bound
  c.shaping = true;
  VortexField shaped(c, ControllerConfig{});
  EXPECT_LE(shaped.step(in, 0.01).repulsive.norm(), c.repulsive_gain + 1e-12);
}

}  // namespace
}  // namespace uav::avoidance
