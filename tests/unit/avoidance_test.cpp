// Unit tests of the avoidance field (report sections 4.3-4.6): the activation and blending
// shapes at their thresholds, the avoid-mode hysteresis, the vortex's rotation direction, and each
// heuristic switched on alone against the raw field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "avoidance/step.hpp"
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
  VortexField field(c);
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
  VortexField field(c);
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
  VortexField field(c);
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
  VortexField field(c);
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
  FollowOffset left_offset;
  left_offset.left_m = 1.0;
  FollowOffset right_offset;
  right_offset.left_m = -1.0;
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
  VortexField field(c);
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
  VortexField field(c);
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
  VortexField field(c);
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
  VortexField field(c);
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
  VortexField unbounded(raw);
  VortexField stabilised(all);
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
  VortexField first(c);
  VortexField second(c);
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
  VortexField field(c);
  Input in;
  in.vehicle.position_m = {0.0, 0.0, 1.5};
  in.hits_m = {math::Vec2(0.4, 0.0)};
  const AvoidanceSample near = field.step(in, 0.01);
  EXPECT_NEAR(near.repulsive.x(), -c.repulsive_gain * classical_strength(0.4, c), 1e-12);
  EXPECT_GT(near.repulsive.norm(), 5.0 * c.repulsive_gain);  // far beyond the shaped bound
  c.shaping = true;
  VortexField shaped(c);
  EXPECT_LE(shaped.step(in, 0.01).repulsive.norm(), c.repulsive_gain + 1e-12);
}

}  // namespace
}  // namespace uav::avoidance

// =============================================================================================
// Extensions of report section 6.2: moving obstacles and the adaptive influence of doorways.

namespace uav::avoidance {
namespace {

// The field as it was before the extensions (a verbatim copy of the step and of the functions it
// calls), the reference for "both switches off changes nothing, bit for bit".
namespace legacy {

double cube(double x) { return x * x * x; }

double activation(double clearance_m, const AvoidanceConfig& config) {
  const double influence = config.influence_m;
  const double min_distance = config.min_distance_m;
  const double shaped = std::max(clearance_m, min_distance);
  if (influence <= min_distance) return shaped < influence ? 1.0 : 0.0;
  return std::clamp((influence - shaped) / (influence - min_distance), 0.0, 1.0);
}

double classical_strength(double range_m, const AvoidanceConfig& config) {
  const double d0 = config.influence_m + config.drone_radius_m;
  if (range_m >= d0) return 0.0;
  return (1.0 / range_m - 1.0 / d0) / (range_m * range_m);
}

double blending_weight(double closest_clearance_m, const AvoidanceConfig& config) {
  const double entry = closest_clearance_m + config.d_soft;
  if (config.d_off <= config.d_on) return entry < config.d_off ? 1.0 : 0.0;
  return cube(std::clamp((config.d_off - entry) / (config.d_off - config.d_on), 0.0, 1.0));
}

int rotation_direction(const Vec2& to_obstacle, const Vec2& to_target) {
  const double cross = to_obstacle.x() * to_target.y() - to_obstacle.y() * to_target.x();
  return cross < 0.0 ? -1 : 1;
}

Vec2 virtual_target(const TargetSample& target, const ControllerConfig& follow) {
  const double c = std::cos(target.yaw_rad);
  const double s = std::sin(target.yaw_rad);
  const double d = follow.follow_distance_m;
  const double l = follow.lateral_offset_m;
  return {target.position_m.x() - d * c - l * s, target.position_m.y() - d * s + l * c};
}

struct Contribution {
  Vec2 direction = Vec2::Zero();
  double clearance = 0.0;
  double strength = 0.0;
  Vec2 repulsive = Vec2::Zero();
  Vec2 vortex = Vec2::Zero();
};

class Field {
 public:
  Field(const AvoidanceConfig& config, const ControllerConfig& follow)
      : config_(config), follow_(follow) {}

  void reset() {
    avoid_mode_ = false;
    repulsive_ = Vec2::Zero();
    vortex_ = Vec2::Zero();
  }

  AvoidanceSample step(const Input& in, double dt_s) {
    AvoidanceSample out;
    out.tick = in.vehicle.tick;
    out.time_s = in.vehicle.time_s;
    const Vec2 position = in.vehicle.position_m.head<2>();
    const Vec2 velocity = in.vehicle.velocity_mps.head<2>();
    Vec2 to_target = Vec2::Zero();
    if (in.has_target) {
      to_target = virtual_target(in.target, follow_) - position;
    } else if (velocity.norm() > kMinDirectionSpeed_mps) {
      to_target = velocity;
    }
    bool found = false;
    Contribution closest;
    Vec2 raw_repulsive = Vec2::Zero();
    Vec2 raw_vortex = Vec2::Zero();
    for (const Vec2& hit : in.hits_m) {
      const Vec2 offset = hit - position;
      const double range = offset.norm();
      if (!(range > kMinHitRange_m)) continue;
      Contribution c;
      c.direction = offset / range;
      c.clearance = std::max(range - config_.drone_radius_m, 0.0);
      c.strength = config_.shaping ? cube(activation(c.clearance, config_))
                                   : classical_strength(range, config_);
      c.repulsive = -config_.repulsive_gain * c.strength * c.direction;
      const Vec2 tangent(-c.direction.y(), c.direction.x());
      c.vortex =
          config_.vortex_gain * c.strength * rotation_direction(c.direction, to_target) * tangent;
      if (!found || c.clearance < closest.clearance) closest = c;
      found = true;
      raw_repulsive += c.repulsive;
      raw_vortex += c.vortex;
    }
    if (config_.combine == AvoidanceConfig::Combine::kClosest) {
      raw_repulsive = found ? closest.repulsive : Vec2::Zero();
      raw_vortex = found ? closest.vortex : Vec2::Zero();
    }
    out.obstacle_found = found;
    out.closest_distance_m = found ? closest.clearance : -1.0;
    if (!config_.enabled) {
      reset();
      return out;
    }
    if (!config_.hysteresis) {
      avoid_mode_ = found && closest.clearance < config_.influence_m;
    } else if (avoid_mode_) {
      if (!found || closest.clearance > config_.d_off) avoid_mode_ = false;
    } else {
      if (found && closest.clearance < config_.d_on) avoid_mode_ = true;
    }
    out.avoid_mode = avoid_mode_;
    if (!avoid_mode_) {
      raw_repulsive = Vec2::Zero();
      raw_vortex = Vec2::Zero();
    }
    if (config_.smoothing) {
      const double alpha = std::clamp(config_.smoothing_factor, 0.0, 1.0);
      const double a = dt_s > 0.0 ? 1.0 - std::pow(1.0 - alpha, dt_s / kReportStep_s) : 0.0;
      repulsive_ = (1.0 - a) * repulsive_ + a * raw_repulsive;
      vortex_ = (1.0 - a) * vortex_ + a * raw_vortex;
    } else {
      repulsive_ = raw_repulsive;
      vortex_ = raw_vortex;
    }
    out.repulsive = repulsive_;
    out.vortex = vortex_;
    if (config_.damping && avoid_mode_) {
      const double approach_mps = std::max(0.0, velocity.dot(closest.direction));
      out.repulsive -= config_.damping_gain * (approach_mps / kDampingSpeed_mps) *
                       closest.strength * closest.direction;
    }
    out.force = out.repulsive + out.vortex;
    if (config_.saturation) {
      const double limit = config_.max_force;
      out.force = out.force.cwiseMax(-limit).cwiseMin(limit);
    }
    out.blend_weight =
        config_.blending && avoid_mode_ ? blending_weight(closest.clearance, config_) : 0.0;
    return out;
  }

 private:
  AvoidanceConfig config_;
  ControllerConfig follow_;
  bool avoid_mode_ = false;
  Vec2 repulsive_ = Vec2::Zero();
  Vec2 vortex_ = Vec2::Zero();
};

}  // namespace legacy

// A random but reproducible tick: the vehicle somewhere near the origin, with or without a target,
// 0 to 10 hits from contact to beyond d0, and as many obstacle velocities (some fast, some slow,
// some missing), so that every branch of the extensions would have something to act on.
Input random_input(std::mt19937& rng, std::int64_t tick) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> clearance(-0.2, 2.0);
  std::uniform_int_distribution<int> count(0, 10);
  Input in;
  in.vehicle.tick = tick;
  in.vehicle.time_s = 0.01 * static_cast<double>(tick);
  in.vehicle.position_m = Vec3(unit(rng), unit(rng), 1.5);
  in.vehicle.velocity_mps = Vec3(1.5 * unit(rng), 1.5 * unit(rng), 0.0);
  in.has_target = unit(rng) > -0.6;
  in.target.position_m = Vec3(5.0 * unit(rng), 5.0 * unit(rng), 0.0);
  in.target.yaw_rad = math::kPi * unit(rng);
  const Vec2 q = in.vehicle.position_m.head<2>();
  const int n = count(rng);
  for (int i = 0; i < n; ++i) {
    const double a = math::kPi * unit(rng);
    in.hits_m.push_back(q + (0.35 + clearance(rng)) * Vec2(std::cos(a), std::sin(a)));
    if (unit(rng) > -0.8) in.hit_velocities_mps.push_back(2.0 * Vec2(unit(rng), unit(rng)));
  }
  return in;
}

std::vector<AvoidanceConfig> configs_to_compare() {
  std::vector<AvoidanceConfig> configs;
  configs.push_back(AvoidanceConfig{});  // scenario 3: every heuristic on, closest
  AvoidanceConfig sum;
  sum.combine = AvoidanceConfig::Combine::kSum;
  configs.push_back(sum);
  configs.push_back(raw_field());
  AvoidanceConfig classical = raw_field();  // scenario 2
  classical.shaping = false;
  configs.push_back(classical);
  AvoidanceConfig no_hysteresis;
  no_hysteresis.hysteresis = false;
  configs.push_back(no_hysteresis);
  return configs;
}

TEST(Extensions, SwitchedOffEveryOutputIsBitForBitThePreExtensionField) {
  // GIVEN both extensions off (the default) and a random sequence of inputs that carry obstacle
  // velocities, some fast
  for (const AvoidanceConfig& c : configs_to_compare()) {
    ASSERT_FALSE(c.moving_obstacles);
    ASSERT_FALSE(c.adaptive_influence);
    VortexField given(c);
    VortexField bare_field(c);
    legacy::Field reference(c, ControllerConfig{});
    std::mt19937 rng(20240607);
    int avoiding = 0;
    for (int k = 0; k < 3000; ++k) {
      const Input in = random_input(rng, k);
      Input bare = in;
      bare.hit_velocities_mps.clear();
      const double dt = k % 3 == 0 ? kReportDt : kControlDt;
      const AvoidanceSample a = given.step(in, dt);
      const AvoidanceSample b = bare_field.step(bare, dt);
      const AvoidanceSample r = reference.step(bare, dt);
      // THEN the outputs are those of the same field without velocities, and those of the field
      // before the extensions, bit for bit
      ASSERT_TRUE(identical(a, b)) << k;
      ASSERT_TRUE(identical(a, r)) << k;
      avoiding += a.avoid_mode ? 1 : 0;
    }
    EXPECT_GT(avoiding, 300);  // the sequence exercises the field
  }
}

TEST(Extensions, OnButWithNothingToActOnTheyChangeNothing) {
  // GIVEN both extensions on, obstacles that do not move (velocities zero or missing) and hits
  // on one wall only, approached and left along the scripted pass
  AvoidanceConfig on;
  on.moving_obstacles = true;
  on.adaptive_influence = true;
  VortexField extended(on);
  legacy::Field reference(AvoidanceConfig{}, ControllerConfig{});
  int avoiding = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = k * kControlDt;
    const Vec2 q(0.8 * t, 0.2 * std::sin(t));
    Input in = input_with({});
    in.vehicle.tick = k;
    in.vehicle.position_m = Vec3(q.x(), q.y(), 1.5);
    in.vehicle.velocity_mps = Vec3(0.8, 0.2 * std::cos(t), 0.0);
    in.target.position_m = Vec3(q.x() + 2.4, 0.0, 0.0);
    for (int i = 0; i < 12; ++i) {
      const Vec2 post(0.5 * i, 0.75);  // a wall on the left, seen as a row of points
      if ((post - q).norm() < 1.6) {
        in.hits_m.push_back(post);
        if (i % 2 == 0) in.hit_velocities_mps.push_back(Vec2::Zero());
      }
    }
    const AvoidanceSample a = extended.step(in, kControlDt);
    // THEN the output is the pre-extension field's, bit for bit
    ASSERT_TRUE(identical(a, reference.step(in, kControlDt))) << k;
    avoiding += a.avoid_mode ? 1 : 0;
  }
  EXPECT_GT(avoiding, 50);
}

// ---------------------------------------------------------------------------------------------
// Moving obstacles

AvoidanceConfig moving_field() {
  AvoidanceConfig c = raw_field();
  c.moving_obstacles = true;
  return c;
}

Input with_velocities(Input in, const std::vector<Vec2>& velocities) {
  in.hit_velocities_mps = velocities;
  return in;
}

TEST(MovingObstacle, ACrossingObstacleIsPassedBehind) {
  // GIVEN the way forward is +x and a walker 20 degrees ahead-left, crossing to the right (-y)
  AvoidanceConfig c = moving_field();
  const Vec2 walker = hit_at(0.5, deg(20.0), c);
  const Vec2 crossing_right(0.0, -1.0);
  const Input seen = input_with({walker});
  const AvoidanceSample moving = one_step(c, with_velocities(seen, {crossing_right}));
  const AvoidanceSample still = one_step(c, with_velocities(seen, {Vec2::Zero()}));
  // THEN the target-side rule would pass it on its right (-y, test Vortex above), into its path;
  // moving, the vortex turns the vehicle to its left (+y), behind it, against its motion
  EXPECT_LT(still.vortex.y(), -0.1);
  EXPECT_GT(moving.vortex.y(), 0.1);
  EXPECT_LT(moving.vortex.dot(crossing_right), 0.0);
  // AND without look-ahead the strength is the same, only rho flips
  c.moving_lookahead_s = 0.0;
  const AvoidanceSample flipped = one_step(c, with_velocities(seen, {crossing_right}));
  EXPECT_NEAR((flipped.vortex + still.vortex).norm(), 0.0, kTight);
  EXPECT_NEAR((flipped.repulsive - still.repulsive).norm(), 0.0, kTight);
  // AND the mirror image: a walker ahead-right crossing to the left is passed on its right
  const Input right = input_with({hit_at(0.5, deg(-20.0), c)});
  EXPECT_GT(one_step(c, right).vortex.y(), 0.1);
  EXPECT_LT(one_step(c, with_velocities(right, {Vec2(0.0, 1.0)})).vortex.y(), -0.1);
  EXPECT_EQ(behind_rotation_direction(Vec2(1.0, 0.0), Vec2(0.0, -1.0)), 1);
  EXPECT_EQ(behind_rotation_direction(Vec2(1.0, 0.0), Vec2(0.0, 1.0)), -1);
}

TEST(MovingObstacle, TheSameGeometryStaticOrWithTheSwitchOffKeepsTheTargetSideRule) {
  AvoidanceConfig c = moving_field();
  const Input seen = input_with({hit_at(0.5, deg(20.0), c)});
  const AvoidanceSample reference = one_step(raw_field(), seen);
  ASSERT_LT(reference.vortex.y(), -0.1);
  // static (zero velocity, or none given): today's field exactly
  EXPECT_TRUE(identical(one_step(c, with_velocities(seen, {Vec2::Zero()})), reference));
  EXPECT_TRUE(identical(one_step(c, seen), reference));
  // moving, but moving_obstacles off: today's field exactly
  EXPECT_TRUE(
      identical(one_step(raw_field(), with_velocities(seen, {Vec2(0.0, -1.0)})), reference));
}

TEST(MovingObstacle, AWalkerComingStraightAtTheVehicleKeepsTheTargetSideRule) {
  // GIVEN a walker 20 degrees ahead-left coming straight at the vehicle: no crossing speed
  const AvoidanceConfig c = moving_field();
  const Input seen = input_with({hit_at(0.5, deg(20.0), c)});
  const Vec2 at_vehicle = -Vec2(std::cos(deg(20.0)), std::sin(deg(20.0)));
  const AvoidanceSample head_on = one_step(c, with_velocities(seen, {at_vehicle}));
  // THEN it is passed on the target's side, like a static one (with the look-ahead's strength)
  EXPECT_LT(head_on.vortex.y(), -0.1);
  EXPECT_GT(head_on.repulsive.norm(), one_step(raw_field(), seen).repulsive.norm());
}

TEST(MovingObstacle, AnApproachingObstacleBeyondD0AlreadyActivatesTheField) {
  // GIVEN an obstacle dead ahead at 1.7 m clearance, beyond d0 = 1.5 m, walking at the vehicle
  // at 1 m/s while the vehicle flies at it at 0.5 m/s: the gap closes at a = 1.5 m/s
  const AvoidanceConfig c = moving_field();
  const Input seen = input_with({hit_at(1.7, 0.0, c)}, Vec2(0.5, 0.0));
  const AvoidanceSample approaching = one_step(c, with_velocities(seen, {Vec2(-1.0, 0.0)}));
  const AvoidanceSample still = one_step(c, with_velocities(seen, {Vec2::Zero()}));
  // THEN it is felt 1.5 * 0.6 = 0.9 m nearer, at d' = 0.8 m (sigma = 0.56), the static one not
  EXPECT_EQ(still.force, Vec2::Zero());
  EXPECT_NEAR(approach_speed(Vec2(1.0, 0.0), Vec2(-1.0, 0.0), Vec2(0.5, 0.0)), 1.5, kTight);
  EXPECT_NEAR(approaching.repulsive.x(), -0.8 * std::pow(activation(0.8, c), 3), 1e-12);
  EXPECT_GT(approaching.force.norm(), 0.1);
  // AND the clearance reported is still the real one
  EXPECT_NEAR(approaching.closest_distance_m, 1.7, 1e-12);
  EXPECT_NEAR(still.closest_distance_m, 1.7, 1e-12);
}

TEST(MovingObstacle, TheLookAheadStartsTheAvoidModeAndTheBlendingEarlier) {
  // GIVEN every heuristic on, an obstacle at 0.9 m (beyond d_on = 0.6 m) closing at 1 m/s
  AvoidanceConfig c;
  c.moving_obstacles = true;
  const Input seen = input_with({hit_at(0.9, 0.0, c)});
  const AvoidanceSample approaching = one_step(c, with_velocities(seen, {Vec2(-1.0, 0.0)}));
  const AvoidanceSample still = one_step(c, seen);
  // THEN with d' = 0.3 m the avoid mode is on and w is that of 0.3 m; static it stays off
  EXPECT_TRUE(approaching.avoid_mode);
  EXPECT_NEAR(approaching.blend_weight, blending_weight(0.3, c), 1e-12);
  EXPECT_GT(approaching.blend_weight, 0.5);
  EXPECT_FALSE(still.avoid_mode);
  EXPECT_EQ(still.blend_weight, 0.0);
  EXPECT_NEAR(approaching.closest_distance_m, 0.9, 1e-12);
}

TEST(MovingObstacle, TheLookAheadPicksTheClosestHit) {
  // GIVEN a static post at 0.6 m to the right and a walker at 0.9 m ahead-left closing at 1 m/s
  const AvoidanceConfig c = moving_field();
  const Vec2 post = hit_at(0.6, deg(-60.0), c);
  const Vec2 walker = hit_at(0.9, deg(30.0), c);
  const Vec2 towards = -Vec2(std::cos(deg(30.0)), std::sin(deg(30.0)));
  const AvoidanceSample out =
      one_step(c, with_velocities(input_with({post, walker}), {Vec2::Zero(), towards}));
  // THEN the walker, felt at 0.3 m, is the one the field answers (repulsion away from it) while
  // the real closest clearance is the post's
  EXPECT_NEAR(out.repulsive.x(), -0.8 * std::pow(activation(0.3, c), 3) * std::cos(deg(30.0)),
              1e-12);
  EXPECT_LT(out.repulsive.y(), 0.0);
  EXPECT_NEAR(out.closest_distance_m, 0.6, 1e-12);
}

TEST(MovingObstacle, ARecedingOrPassingObstacleGetsNoLookAhead) {
  // GIVEN the raw field and the vehicle flying at 0.5 m/s toward an obstacle ahead at 0.7 m
  const AvoidanceConfig c = moving_field();
  const Input seen = input_with({hit_at(0.7, 0.0, c)}, Vec2(0.5, 0.0));
  const AvoidanceSample still = one_step(c, seen);
  // WHEN it walks away faster than the vehicle follows THEN the field is the static one exactly
  EXPECT_EQ(approach_speed(Vec2(1.0, 0.0), Vec2(1.0, 0.0), Vec2(0.5, 0.0)), 0.0);
  EXPECT_TRUE(identical(one_step(c, with_velocities(seen, {Vec2(1.0, 0.0)})), still));
  // AND walking away slower than the vehicle closes the gap: the look-ahead counts the relative
  // speed, 0.5 - 0.3 = 0.2 m/s, 0.12 m
  const AvoidanceSample slower = one_step(c, with_velocities(seen, {Vec2(0.3, 0.0)}));
  EXPECT_NEAR(slower.repulsive.x(), -0.8 * std::pow(activation(0.7 - 0.12, c), 3), 1e-12);
  // AND with the avoid mode's hysteresis the receding one does not trigger it earlier either
  AvoidanceConfig all;
  all.moving_obstacles = true;
  const Input far = input_with({hit_at(0.9, 0.0, all)});
  EXPECT_FALSE(one_step(all, with_velocities(far, {Vec2(1.0, 0.0)})).avoid_mode);
}

TEST(MovingObstacle, BelowTheMinimumSpeedItIsStaticBitForBit) {
  // GIVEN obstacle velocities just below moving_min_speed_mps (0.2 m/s) on the scripted pass
  AvoidanceConfig c;
  c.moving_obstacles = true;
  VortexField slow(c);
  legacy::Field reference(AvoidanceConfig{}, ControllerConfig{});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-math::kPi, math::kPi);
  int avoiding = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = k * kControlDt;
    const Vec2 q(0.8 * t, 0.3 * std::sin(t));
    Input in = input_with({});
    in.vehicle.tick = k;
    in.vehicle.position_m = Vec3(q.x(), q.y(), 1.5);
    in.vehicle.velocity_mps = Vec3(0.8, 0.3 * std::cos(t), 0.0);
    in.target.position_m = Vec3(q.x() + 1.2, 0.0, 0.0);
    for (int i = 0; i < 8; ++i) {
      const Vec2 pole(1.0 + 0.7 * i, (i % 2 == 0 ? 0.8 : -0.9));
      if ((pole - q).norm() < 1.8) {
        in.hits_m.push_back(pole);
        const double a = angle(rng);
        in.hit_velocities_mps.push_back(0.199 * Vec2(std::cos(a), std::sin(a)));
      }
    }
    const AvoidanceSample out = slow.step(in, kControlDt);
    // THEN the field is the static one, bit for bit
    ASSERT_TRUE(identical(out, reference.step(in, kControlDt))) << k;
    avoiding += out.avoid_mode ? 1 : 0;
  }
  EXPECT_GT(avoiding, 20);
  // AND just above the threshold the same walker counts as moving
  const Input crossing = input_with({hit_at(0.5, deg(20.0), c)});
  EXPECT_LT(one_step(moving_field(), with_velocities(crossing, {Vec2(0.0, -0.199)})).vortex.y(),
            0.0);
  EXPECT_GT(one_step(moving_field(), with_velocities(crossing, {Vec2(0.0, -0.25)})).vortex.y(),
            0.0);
}

TEST(MovingObstacle, NonFiniteOrMissingVelocitiesAreStatic) {
  const AvoidanceConfig c = moving_field();
  const Input seen = input_with({hit_at(0.5, deg(20.0), c), hit_at(0.8, deg(-50.0), c)});
  const AvoidanceSample reference = one_step(raw_field(), seen);
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(
      identical(one_step(c, with_velocities(seen, {Vec2(inf, 0.0), Vec2(nan, 1.0)})), reference));
  EXPECT_TRUE(identical(one_step(c, with_velocities(seen, {Vec2::Zero()})), reference));
}

// ---------------------------------------------------------------------------------------------
// Doorways

constexpr double kDoorHalfWidth_m = 0.65;  // a 1.3 m door: 0.3 m clearance each side, centred
constexpr double kBeamRange_m = 1.6;

// What the 8 horizontal beams (45 degrees apart, world-aligned, range 1.6 m from the centre) see
// of two walls y = +-half_width between x_from and x_to.
std::vector<Vec2> door_hits(const Vec2& q, double half_width = kDoorHalfWidth_m,
                            double x_from = -1.0, double x_to = 4.0) {
  std::vector<Vec2> hits;
  for (int b = 0; b < 8; ++b) {
    const Vec2 d(std::cos(b * math::kPi / 4.0), std::sin(b * math::kPi / 4.0));
    if (std::abs(d.y()) < 1e-9) continue;  // along the walls
    const double t = ((d.y() > 0.0 ? half_width : -half_width) - q.y()) / d.y();
    const Vec2 p = q + t * d;
    if (t > 0.0 && t <= kBeamRange_m && p.x() > x_from && p.x() < x_to) hits.push_back(p);
  }
  return hits;
}

// The vehicle at `q` in the door, following a target 2.4 m ahead on the door's centre line.
Input in_door(const Vec2& q, const Vec2& velocity = Vec2::Zero()) {
  Input in = input_with(door_hits(q), velocity);
  in.vehicle.position_m = Vec3(q.x(), q.y(), 1.5);
  in.target.position_m = Vec3(q.x() + 2.4, 0.0, 0.0);
  return in;
}

AvoidanceConfig adaptive_field() {
  AvoidanceConfig c = raw_field();
  c.adaptive_influence = true;
  return c;
}

TEST(Doorway, TheInfluenceShrinksToTheCentredClearancePlusTheMargin) {
  const AvoidanceConfig c;  // margin 0.15, d_min 0.25, d0 1.5
  EXPECT_NEAR(doorway_influence(0.3, c), 0.45, kTight);
  EXPECT_NEAR(doorway_influence(0.0, c), 0.251, kTight);  // never below d_min + 1 mm
  EXPECT_EQ(doorway_influence(2.0, c), 1.5);              // never beyond d0
  // the pair test: opposite beyond 150 degrees, and beside the way forward (+x)
  const Vec2 left(0.0, 1.0);
  EXPECT_TRUE(doorway_pair(left, Vec2(0.0, -1.0), Vec2(1.0, 0.0)));
  EXPECT_TRUE(doorway_pair(left, Vec2(std::sin(deg(25.0)), -std::cos(deg(25.0))), Vec2(1, 0)));
  EXPECT_FALSE(doorway_pair(left, Vec2(std::sin(deg(35.0)), -std::cos(deg(35.0))), Vec2(1, 0)));
  EXPECT_FALSE(doorway_pair(Vec2(1.0, 0.0), Vec2(-1.0, 0.0), Vec2(1.0, 0.0)));  // ahead, behind
  EXPECT_TRUE(doorway_pair(Vec2(1.0, 0.0), Vec2(-1.0, 0.0), Vec2::Zero()));     // no way known
}

TEST(Doorway, CentredBetweenTwoWallsThereIsNoVortexAndNoNetLateralForce) {
  // GIVEN a vehicle centred in a 1.3 m door: the side beams see both walls at 0.3 m
  const Input in = in_door(Vec2(1.0, 0.0));
  ASSERT_EQ(in.hits_m.size(), 6u);
  const AvoidanceSample without = one_step(raw_field(), in);
  for (const bool sum : {false, true}) {
    AvoidanceConfig c = adaptive_field();
    if (sum) c.combine = AvoidanceConfig::Combine::kSum;
    const AvoidanceSample out = one_step(c, in);
    // THEN the vortex is left out and the two walls' pushes cancel
    EXPECT_EQ(out.vortex, Vec2::Zero()) << sum;
    EXPECT_NEAR(out.force.norm(), 0.0, 1e-12) << sum;
    EXPECT_NEAR(out.closest_distance_m, 0.3, 1e-12);
  }
  // AND without the adaptive influence the closest wall alone pushes toward the other one, with
  // the vortex on top
  EXPECT_NEAR(std::abs(without.repulsive.y()), 0.8 * std::pow(activation(0.3, raw_field()), 3),
              1e-12);
  EXPECT_GT(without.vortex.norm(), 0.3);
}

TEST(Doorway, FiveCentimetresOffCentreTheWallsPushBackWithTheShrunkInfluence) {
  // GIVEN the vehicle 5 cm left of the centre: the left wall at 0.25 m (sigma 1 with d0' = 0.45)
  // and the right one at 0.35 m (sigma 0.5)
  const AvoidanceConfig c = adaptive_field();
  const AvoidanceSample left = one_step(c, in_door(Vec2(1.0, 0.05)));
  const AvoidanceSample right = one_step(c, in_door(Vec2(1.0, -0.05)));
  // THEN the net push is toward the centre: k_rep (1 - 0.5^3) = 0.7 (d0' = 0.45 exactly)
  EXPECT_NEAR(left.force.y(), -0.8 * (1.0 - 0.125), 1e-12);
  EXPECT_NEAR(right.force.y(), 0.8 * (1.0 - 0.125), 1e-12);
  EXPECT_NEAR(left.force.x(), 0.0, 1e-12);
  EXPECT_EQ(left.vortex, Vec2::Zero());
  // AND it grows monotonically with the offset, on both sides, up to 15 cm (the far wall's
  // sigma reaches zero at d0')
  double previous = 0.0;
  for (int mm = 5; mm <= 150; mm += 5) {
    const double e = mm * 1e-3;
    const double push = -one_step(c, in_door(Vec2(1.0, e))).force.y();
    const double mirror = one_step(c, in_door(Vec2(1.0, -e))).force.y();
    EXPECT_GT(push, previous) << mm;
    EXPECT_NEAR(push, mirror, 1e-12) << mm;
    previous = push;
  }
}

TEST(Doorway, TheDoorwayDampingIsCriticalForTheWallsCentring) {
  // GIVEN the 1.3 m door: K = 2 k_rep 3 sigma^2 / (d0' - d_min) = 2 0.8 3 0.5625 / 0.2 = 13.5
  const AvoidanceConfig c = adaptive_field();
  EXPECT_NEAR(doorway_stiffness(0.3, c), 13.5, 1e-12);
  EXPECT_NEAR(doorway_damping(0.3, c, 3.0), 2.0 * std::sqrt(13.5 / 3.0), 1e-12);
  EXPECT_EQ(doorway_damping(0.3, c, 0.0), 0.0);
  // K is the slope of the net push at the centre
  const double e = 1e-4;
  const double slope = -one_step(c, in_door(Vec2(1.0, e))).force.y() / e;
  EXPECT_NEAR(slope, 13.5, 1e-3);
  // WHEN centred and drifting sideways at 0.1 m/s THEN the doorway damping opposes the drift
  const AvoidanceSample drifting = one_step(c, in_door(Vec2(1.0, 0.0), Vec2(0.8, 0.1)));
  EXPECT_NEAR(drifting.force.y(), -0.1 * doorway_damping(0.3, c, 3.0), 1e-12);
  EXPECT_NEAR(drifting.force.x(), 0.0, 1e-12);
  // AND flying straight through it adds nothing
  EXPECT_NEAR(one_step(c, in_door(Vec2(1.0, 0.0), Vec2(0.8, 0.0))).force.norm(), 0.0, 1e-12);
}

TEST(Doorway, OneWallACornerOrAnObstacleAheadOfAWallAreNotADoorway) {
  const AvoidanceConfig on = adaptive_field();
  const AvoidanceConfig off = raw_field();
  // a single wall on the left at 0.3 m: the beams see it at 45, 90 and 135 degrees
  const Input one_wall = input_with({Vec2(-0.65, 0.65), Vec2(0.0, 0.65), Vec2(0.65, 0.65)});
  EXPECT_TRUE(identical(one_step(on, one_wall), one_step(off, one_wall)));
  // a corner: a wall on the left and one ahead, 135 degrees at most between the hits
  const Input corner =
      input_with({Vec2(0.0, 0.65), Vec2(0.65, 0.65), Vec2(0.8, 0.0), Vec2(0.8, -0.8)});
  EXPECT_TRUE(identical(one_step(on, corner), one_step(off, corner)));
  // an obstacle ahead and a wall behind: opposite, but along the way forward, so the vortex
  // still takes the vehicle round the obstacle
  const Input ahead_behind = input_with({hit_at(0.4, 0.0, on), hit_at(0.5, math::kPi, on)});
  const AvoidanceSample kept = one_step(on, ahead_behind);
  EXPECT_TRUE(identical(kept, one_step(off, ahead_behind)));
  EXPECT_GT(kept.vortex.norm(), 0.1);
  // walls too far apart to matter (c + margin >= d0): not a doorway, the vortex stays
  AvoidanceConfig narrow = on;
  narrow.influence_m = 0.4;
  const Input wide = in_door(Vec2(1.0, 0.05));
  AvoidanceConfig narrow_off = narrow;
  narrow_off.adaptive_influence = false;
  EXPECT_TRUE(identical(one_step(narrow, wide), one_step(narrow_off, wide)));
}

TEST(Doorway, AMovingObstacleIsNotAWall) {
  // GIVEN both extensions on and hits left and right, the left one a walker crossing ahead
  AvoidanceConfig c = adaptive_field();
  c.moving_obstacles = true;
  const Input in = in_door(Vec2(1.0, 0.05));
  std::vector<Vec2> velocities(in.hits_m.size(), Vec2::Zero());
  for (std::size_t i = 0; i < in.hits_m.size(); ++i) {
    if (in.hits_m[i].y() > 0.0) velocities[i] = Vec2(1.0, 0.0);
  }
  const AvoidanceSample out = one_step(c, with_velocities(in, velocities));
  // THEN there is no doorway: the vortex is there
  EXPECT_GT(out.vortex.norm(), 0.1);
  EXPECT_EQ(one_step(c, in).vortex, Vec2::Zero());  // all static: a doorway
}

// Closed loop: a point mass flies along a 1.3 m door 3 m deep, x'' = avoidance_accel_gain F,
// seeing the walls through the 8 beams. Returns the lateral velocity's sign changes (counted
// between excursions beyond `deadband` m/s), the farthest it gets past the centre to the other
// side, the largest |y| over the last metre, the smallest clearance and the exit speed.
struct DoorPass {
  int sign_changes = 0;
  int raw_sign_changes = 0;
  double overshoot_m = 0.0;
  double last_metre_m = 0.0;
  double min_clearance_m = 1e9;
  double exit_speed_mps = 0.0;
};

DoorPass fly_door(const AvoidanceConfig& c, double y0, double deadband = 0.01) {
  const ControllerConfig follow;  // avoidance_accel_gain 3 m/s^2 per unit force
  VortexField field(c, follow_offset(follow), follow.avoidance_accel_gain);
  Vec2 q(0.0, y0);
  Vec2 v(0.8, 0.0);
  DoorPass pass;
  double last = 0.0;
  double last_raw = 0.0;
  for (int k = 0; q.x() < 3.0 && k < 2000; ++k) {
    Input in = in_door(q, v);
    in.vehicle.tick = k;
    const AvoidanceSample out = field.step(in, kControlDt);
    v += follow.avoidance_accel_gain * out.force * kControlDt;
    q += v * kControlDt;
    if (std::abs(v.y()) > deadband) {
      if (last != 0.0 && (v.y() > 0.0) != (last > 0.0)) ++pass.sign_changes;
      last = v.y();
    }
    if (v.y() != 0.0) {
      if (last_raw != 0.0 && (v.y() > 0.0) != (last_raw > 0.0)) ++pass.raw_sign_changes;
      last_raw = v.y();
    }
    pass.overshoot_m = std::max(pass.overshoot_m, y0 > 0.0 ? -q.y() : q.y());
    if (q.x() > 2.0) pass.last_metre_m = std::max(pass.last_metre_m, std::abs(q.y()));
    pass.min_clearance_m =
        std::min(pass.min_clearance_m, kDoorHalfWidth_m - 0.35 - std::abs(q.y()));
  }
  pass.exit_speed_mps = v.norm();
  return pass;
}

TEST(Doorway, APointMassPassesTheDoorWithoutOscillating) {
  // GIVEN scenario 3's field (every heuristic on) with the adaptive influence, a point mass
  // entering the door 10 cm off centre at 0.8 m/s
  AvoidanceConfig c;
  c.adaptive_influence = true;
  const DoorPass on = fly_door(c, 0.1);
  // THEN it settles on the centre line: one overshoot of at most 2 cm, back, and then it stays
  // (at most two sign changes of the lateral velocity beyond 1 cm/s), never nearer a wall than
  // where it started, at the speed it came in
  EXPECT_LE(on.sign_changes, 2);
  EXPECT_LT(on.overshoot_m, 0.02);
  EXPECT_LT(on.last_metre_m, 0.005);
  EXPECT_GE(on.min_clearance_m, 0.2 - 1e-9);
  EXPECT_NEAR(on.exit_speed_mps, 0.8, 0.01);
  // AND from the other side, or farther off, the same
  const DoorPass mirrored = fly_door(c, -0.1);
  EXPECT_EQ(mirrored.sign_changes, on.sign_changes);
  EXPECT_NEAR(mirrored.overshoot_m, on.overshoot_m, 1e-9);
  const DoorPass farther = fly_door(c, 0.15);
  EXPECT_LE(farther.sign_changes, 2);
  EXPECT_LT(farther.overshoot_m, 0.03);
  // AND without it the closest wall alone bats the vehicle across the door: it swings well past
  // the centre, toward the other wall
  AvoidanceConfig off;
  const DoorPass without = fly_door(off, 0.1);
  EXPECT_GT(without.overshoot_m, 0.1);
}

// --- avoidance::Step: the role's tick around the field, as the node and uav_floor call it ---

// A run of the default scenario with these roles (besides dynamics and the controller).
Scenario run_with(std::initializer_list<const char*> roles) {
  Scenario s;
  s.avoidance.moving_obstacles = true;
  for (const char* r : roles) s.services.executables[r] = std::string("uav_") + r;
  return s;
}

VehicleSample at(double x, double y, std::int64_t tick) {
  VehicleSample v;
  v.tick = tick;
  v.time_s = 0.01 * static_cast<double>(tick);
  v.position_m = Vec3(x, y, 1.5);
  return v;
}

// The beams of `from`'s tick with the N beam (body +x) hitting at `range_m`, moving at `velocity`.
ProximitySample north_hit(const VehicleSample& from, double range_m, Vec2 velocity = Vec2::Zero()) {
  ProximitySample p;
  p.tick = from.tick;
  p.time_s = from.time_s;
  p.range_max_m = 1.6;
  BeamSample& b = p.beams[kNorth];
  b.hit = true;
  b.status = BeamStatus::kValid;
  b.range_m = range_m;
  b.origin_m = from.position_m;
  b.direction = Vec3::UnitX();
  b.hit_point_m = from.position_m + range_m * Vec3::UnitX();
  b.hit_velocity_mps = velocity;
  return p;
}

TargetSample person_at(double x, double y) {
  TargetSample t;
  t.position_m = Vec3(x, y, 0.0);
  return t;
}

TEST(AvoidanceStep, OnAnEstimateTheBeamsArePointsFromTheEstimatedPose) {
  // GIVEN the truth at the origin with an obstacle 0.8 m ahead on its N beam, and an estimate
  // 0.3 m behind and 0.2 m to the left of it, of the same tick
  const VehicleSample truth = at(0.0, 0.0, 5);
  const VehicleSample estimate = at(-0.3, 0.2, 5);
  const ProximitySample beams = north_hit(truth, 0.8);
  const TickInfo t{5, 0.05, kControlDt, 0};
  // WHEN a run with an estimator flies on the estimate, and one without flies on the truth
  Step estimated(run_with({"sensors", "estimator"}), 0);
  Step on_truth(run_with({"sensors"}), 0);
  const AvoidanceSample a = estimated.step({estimate, person_at(5.0, 0.0), beams}, t);
  const AvoidanceSample b = on_truth.step({truth, person_at(5.3, -0.2), beams}, t);
  // THEN both see the obstacle 0.8 m ahead of themselves (the range along the beam's body
  // direction from the pose the vehicle believes in, as a real vehicle knows its sensors): the
  // same command, to rounding of the rebuilt point
  ASSERT_TRUE(a.obstacle_found);
  EXPECT_NEAR(a.closest_distance_m, b.closest_distance_m, kTight);
  EXPECT_NEAR(a.force.x(), b.force.x(), kTight);
  EXPECT_NEAR(a.force.y(), b.force.y(), kTight);
  // AND the truth's hit point taken as it is would put it elsewhere relative to the estimate
  Step naive(run_with({"sensors"}), 0);
  const AvoidanceSample c = naive.step({estimate, person_at(5.0, 0.0), beams}, t);
  EXPECT_GT(std::abs(c.closest_distance_m - a.closest_distance_m), 0.05);
}

TEST(AvoidanceStep, TheWalkersVelocitiesReachTheField) {
  // GIVEN moving obstacles on and a hit 0.9 m ahead, to the side of the way to the person
  const VehicleSample v = at(0.0, 0.0, 3);
  const TickInfo t{3, 0.03, kControlDt, 0};
  Step still(run_with({"sensors"}), 0), moving(run_with({"sensors"}), 0);
  // WHEN the thing hit stands still, or crosses at 1 m/s
  const AvoidanceSample a = still.step({v, person_at(5.0, 0.3), north_hit(v, 0.9)}, t);
  const AvoidanceSample b =
      moving.step({v, person_at(5.0, 0.3), north_hit(v, 0.9, Vec2(0.0, 1.0))}, t);
  // THEN the crossing one changes the command (the vortex passes behind it): its velocity was
  // handed to the field with its hit
  ASSERT_TRUE(a.obstacle_found && b.obstacle_found);
  EXPECT_GT((a.force - b.force).norm(), 1e-6);
}

TEST(AvoidanceStep, StaleOrMissingBeamsMakeTheCommandBlind) {
  const VehicleSample v = at(0.0, 0.0, 100);
  const TickInfo t{100, 1.0, kControlDt, 0};
  // GIVEN a run with sensors: no beams (tick 0, or none came), beams older than
  // controller.sensing_timeout_s, and the beams of the previous tick
  Step s(run_with({"sensors"}), 0);
  EXPECT_FALSE(s.step({v, std::nullopt, std::nullopt}, t).sensing_ok);
  EXPECT_FALSE(s.step({v, std::nullopt, north_hit(at(0.0, 0.0, 70), 1.0)}, t).sensing_ok);
  EXPECT_TRUE(s.step({v, std::nullopt, north_hit(at(0.0, 0.0, 99), 1.0)}, t).sensing_ok);
  // AND a run without sensors is never blind for want of beams
  Step none(run_with({}), 0);
  EXPECT_TRUE(none.step({v, std::nullopt, std::nullopt}, t).sensing_ok);
}

}  // namespace
}  // namespace uav::avoidance
