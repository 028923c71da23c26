// Unit tests of the quadrotor rigid-body dynamics (uav::dynamics::RigidBody): kinematic
// conventions (ZYX Euler, W(eta), body rates), equilibrium and free fall, the conservation laws of
// a torque-free body, the rotor geometry's signs, clamping of commands, determinism, and the fast
// integrator against the reference one over a recorded flight.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dynamics/parallel.hpp"
#include "dynamics/rigid_body.hpp"
#include "dynamics/step.hpp"
#include "uav/math.hpp"
#include "uav/rotors.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::dynamics {
namespace {

using math::kGravity;
using math::Vec3;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Far above the ground, where a test of free flight cannot reach it (the ground has its own tests).
constexpr double kHighM = 1000.0;

VehicleConfig high_vehicle() {
  VehicleConfig c;
  c.initial_position_m = {-2.0, 0.5, kHighM};
  return c;
}

VehicleConfig asymmetric_vehicle() {
  VehicleConfig c = high_vehicle();
  c.inertia_kgm2 = {0.01, 0.02, 0.03};
  return c;
}

double hover_thrust(const VehicleConfig& c) { return c.mass_kg * kGravity / 4.0; }

void run(RigidBody& body, int steps, double dt) {
  for (int k = 0; k < steps; ++k) body.step(dt);
}

double rotational_energy(const VehicleConfig& c, const Vec3& w_body) {
  const Vec3 j(c.inertia_kgm2[0], c.inertia_kgm2[1], c.inertia_kgm2[2]);
  return 0.5 * w_body.dot(j.cwiseProduct(w_body));
}

bool bit_identical(const Vec3& a, const Vec3& b) {
  return std::memcmp(a.data(), b.data(), 3 * sizeof(double)) == 0;
}

bool bit_identical(const VehicleSample& a, const VehicleSample& b) {
  return std::memcmp(&a.time_s, &b.time_s, sizeof(double)) == 0 &&
         bit_identical(a.position_m, b.position_m) &&
         bit_identical(a.velocity_mps, b.velocity_mps) && bit_identical(a.euler_rad, b.euler_rad) &&
         bit_identical(a.body_rates_radps, b.body_rates_radps) &&
         bit_identical(a.euler_rates_radps, b.euler_rates_radps) && a.motors_cut == b.motors_cut;
}

TEST(RigidBodyTest, StartsAtConfiguredPoseAtRest) {
  // GIVEN a vehicle configured at a position with a yaw
  VehicleConfig c;
  c.initial_position_m = {-2.0, 0.5, 0.2};
  c.initial_yaw_rad = 0.8;
  // WHEN the body is created
  const RigidBody body(c);
  const VehicleSample s = body.state();
  // THEN it is there, level, yawed and at rest at t = 0 (exact up to the rounding of the
  // quaternion round trip, a few ulps)
  EXPECT_EQ(s.time_s, 0.0);
  EXPECT_NEAR((s.position_m - Vec3(-2.0, 0.5, 0.2)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((s.euler_rad - Vec3(0.0, 0.0, 0.8)).norm(), 0.0, 1e-14);
  EXPECT_EQ(s.velocity_mps.norm(), 0.0);
  EXPECT_EQ(s.body_rates_radps.norm(), 0.0);
  EXPECT_FALSE(s.motors_cut);
}

TEST(RigidBodyTest, SetStateRoundTripsThroughState) {
  // GIVEN a general attitude (all three Euler angles non-zero, pitch away from +-pi/2) and
  // general rates and velocity
  RigidBody body(asymmetric_vehicle());
  VehicleSample in;
  in.position_m = Vec3(1.0, -2.0, 3.0);
  in.velocity_mps = Vec3(0.3, -0.4, 0.5);
  in.euler_rad = Vec3(0.4, -0.9, 2.5);
  in.body_rates_radps = Vec3(1.0, -0.7, 0.4);
  // WHEN it is set and read back
  body.set_state(in);
  const VehicleSample out = body.state();
  // THEN every quantity comes back: the conversions ZYX -> rotation -> quaternion -> rotation ->
  // ZYX and body -> world -> body rates are exact inverses up to rounding (1e-12 allows for the
  // amplification 1/cos(pitch) ~ 1.6 of the Euler extraction)
  EXPECT_NEAR((out.position_m - in.position_m).norm(), 0.0, 1e-12);
  EXPECT_NEAR((out.velocity_mps - in.velocity_mps).norm(), 0.0, 1e-12);
  EXPECT_NEAR((out.euler_rad - in.euler_rad).norm(), 0.0, 1e-12);
  EXPECT_NEAR((out.body_rates_radps - in.body_rates_radps).norm(), 0.0, 1e-12);
  const Vec3 expected_euler_rates = math::euler_rates_matrix(in.euler_rad) * in.body_rates_radps;
  EXPECT_NEAR((out.euler_rates_radps - expected_euler_rates).norm(), 0.0, 1e-12);
}

TEST(RigidBodyTest, EulerRatesMatchFiniteDifferenceOfEulerAngles) {
  // GIVEN an asymmetric body tumbling with body rates (1.0, -0.7, 0.4) rad/s and no thrust.
  // Gravity acts at the centre of mass, so it accelerates the body but leaves the attitude
  // torque-free. The initial roll atan2(0.012, 0.014) makes the angular momentum horizontal: the
  // body spins mostly about its x axis (the stable minor axis), which then stays near that
  // horizontal direction; over these 10 s the pitch stays below 1.2 rad.
  const VehicleConfig c = asymmetric_vehicle();
  RigidBody body(c);
  VehicleSample init;
  init.position_m = Vec3(0.0, 0.0, kHighM);
  init.euler_rad = Vec3(std::atan2(0.012, 0.014), 0.0, 0.0);
  init.body_rates_radps = Vec3(1.0, -0.7, 0.4);
  body.set_state(init);

  // WHEN the Euler angles published at t - h and t + h are differenced around each sample time
  constexpr double kH = 1e-4;        // half-width of the central difference [s]
  constexpr double kSpacing = 0.05;  // between sample times [s]
  constexpr int kSamples = 200;      // 10 s of tumbling
  constexpr double kMaxPitch = 1.2;  // [rad]
  int checked = 0;
  double worst = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    body.step(kSpacing - 2.0 * kH);
    const VehicleSample before = body.state();
    body.step(kH);
    const VehicleSample now = body.state();
    body.step(kH);
    const VehicleSample after = body.state();
    // Samples near the ZYX singularity are skipped: W(eta) has 1/cos(pitch) terms, so near
    // |pitch| = pi/2 the rates and their third derivatives grow without bound and the roll/yaw
    // extraction becomes ill-conditioned; neither the convention nor the test means anything
    // there.
    if (std::abs(before.euler_rad.y()) > kMaxPitch || std::abs(after.euler_rad.y()) > kMaxPitch) {
      continue;
    }
    Vec3 difference = after.euler_rad - before.euler_rad;
    for (int i = 0; i < 3; ++i) difference[i] = math::wrap_angle(difference[i]);  // roll/yaw wrap
    const Vec3 finite_rate = difference / (2.0 * kH);
    worst = std::max(worst, (finite_rate - now.euler_rates_radps).norm());
    ++checked;
  }
  // THEN W(eta) * body rates is the derivative of the published angles. The central difference
  // has a truncation error h^2/6 |eta'''| ~ 2e-9 |eta'''|, with |eta'''| of order ten rad/s^3 for
  // |pitch| < 1.2 at these rates; rounding adds eps/h ~ 1e-12; integration error between two
  // steps of 1e-4 s is far below that. 1e-6 rad/s leaves a wide margin, while a wrong convention
  // (world instead of body rates, W^-1 instead of W, XYZ instead of ZYX) errs by ~0.1-1 rad/s.
  EXPECT_LT(worst, 1e-6);
  // and most samples were actually compared (the motion is not mostly near the singularity)
  EXPECT_GE(checked, kSamples * 8 / 10);
}

TEST(RigidBodyTest, HoverThrustHoldsPosition) {
  // GIVEN a level body at rest with each rotor giving m g / 4
  const VehicleConfig c;
  RigidBody body(c);
  const Vec3 start = body.state().position_m;
  const double t = hover_thrust(c);
  body.set_motor_thrusts({t, t, t, t});
  // WHEN 10 s are integrated in 1000 steps of 0.01 s
  run(body, 1000, 0.01);
  const VehicleSample s = body.state();
  // THEN thrust balances weight and the equal thrusts give no net torque (the CCW and CW reaction
  // torques cancel, the moment arms are symmetric), so only rounding (~1e-16 m/s^2) remains:
  // the position is held far better than 1 mm and the attitude stays level
  EXPECT_LT((s.position_m - start).norm(), 1e-3);
  EXPECT_LT(s.euler_rad.norm(), 1e-9);
  EXPECT_LT(s.body_rates_radps.norm(), 1e-9);
  // and each step lands exactly on the requested time: only the rounding of summing 0.01 a
  // thousand times remains (at most ~1e-12 s)
  EXPECT_NEAR(s.time_s, 10.0, 1e-11);
}

TEST(RigidBodyTest, FreeFallFollowsParabola) {
  // GIVEN a body at rest with zero thrust
  VehicleConfig c;
  c.initial_position_m = {1.0, 2.0, 50.0};
  RigidBody body(c);
  // WHEN it falls for 2 s (200 steps of 0.01 s)
  run(body, 200, 0.01);
  const VehicleSample s = body.state();
  const double t = 2.0;
  // THEN z(t) = z0 - g t^2 / 2 and v = -g t: a constant acceleration is integrated exactly by a
  // 4th-order Runge-Kutta method, so only rounding remains (1e-9 m against a 19.62 m drop)
  EXPECT_NEAR(s.position_m.z(), 50.0 - 0.5 * kGravity * t * t, 1e-9);
  EXPECT_NEAR(s.velocity_mps.z(), -kGravity * t, 1e-9);
  // and nothing moves horizontally or rotates (gravity acts at the centre of mass)
  EXPECT_NEAR(s.position_m.x(), 1.0, 1e-12);
  EXPECT_NEAR(s.position_m.y(), 2.0, 1e-12);
  EXPECT_LT(s.body_rates_radps.norm(), 1e-12);
}

TEST(RigidBodyTest, TorqueFreeBodyConservesAngularMomentumAndEnergy) {
  // GIVEN an asymmetric body (0.01, 0.02, 0.03 kg m^2) spinning about a general axis, with a
  // large component on the intermediate axis so that it tumbles strongly, and no thrust
  const VehicleConfig c = asymmetric_vehicle();
  RigidBody body(c);
  VehicleSample init;
  init.position_m = Vec3(0.0, 0.0, kHighM);
  init.euler_rad = Vec3(0.3, -0.2, 1.0);
  init.body_rates_radps = Vec3(0.5, 2.0, -0.8);
  body.set_state(init);
  const Vec3 h0 = body.angular_momentum_world();
  const double e0 = rotational_energy(c, init.body_rates_radps);
  // WHEN 5 s are integrated in steps of 0.01 s
  double worst_h = 0.0, worst_e = 0.0, largest_rate_change = 0.0;
  for (int k = 0; k < 500; ++k) {
    body.step(0.01);
    const VehicleSample s = body.state();
    const Vec3 h = body.angular_momentum_world();
    worst_h = std::max(worst_h, (h - h0).norm() / h0.norm());
    worst_e = std::max(worst_e, std::abs(rotational_energy(c, s.body_rates_radps) - e0) / e0);
    largest_rate_change =
        std::max(largest_rate_change, (s.body_rates_radps - init.body_rates_radps).norm());
    // The published state agrees with the engine's momentum: H = R J w_body. This ties
    // body_rates_radps to the body frame (in the world frame the product would be wrong).
    const Vec3 j(c.inertia_kgm2[0], c.inertia_kgm2[1], c.inertia_kgm2[2]);
    const Vec3 h_from_state =
        math::rotation_from_euler(s.euler_rad) * j.cwiseProduct(s.body_rates_radps);
    ASSERT_LT((h_from_state - h).norm() / h0.norm(), 1e-12) << "at t = " << s.time_s;
  }
  // THEN with no external torque about the centre of mass the world-frame angular momentum and
  // the rotational kinetic energy are constant; the integrator's relative accuracy is 1e-8 per
  // step, so 500 steps stay well under 1e-6
  EXPECT_LT(worst_h, 1e-6);
  EXPECT_LT(worst_e, 1e-6);
  // and the body really tumbled (the body rates change by order 1 rad/s), so the conservation is
  // not the trivial one of a steady spin about a principal axis
  EXPECT_GT(largest_rate_change, 0.5);
}

TEST(RigidBodyTest, DifferentialYawThrustGivesYawAcceleration) {
  // GIVEN a hovering body whose CW rotors (2, 3) give d more and CCW rotors (0, 1) d less than
  // m g / 4: the total stays m g and the roll/pitch moments cancel pairwise, while the reaction
  // torques add to tau_z = 4 d k_tau/k_f
  const VehicleConfig c;
  RigidBody body(c);
  const double d = 0.5;
  const double t0 = hover_thrust(c);
  body.set_motor_thrusts({t0 - d, t0 - d, t0 + d, t0 + d});
  const double tau_z = 4.0 * d * c.torque_per_thrust_m();
  const double jzz = c.inertia_kgm2[2];
  // WHEN 1 s is integrated from rest
  run(body, 100, 0.01);
  const VehicleSample s = body.state();
  // THEN psi(t) = tau t^2 / (2 Jzz): with the rate along a principal axis the gyroscopic term
  // w x J w vanishes and Euler's equation is psi'' = tau / Jzz exactly; the quaternion
  // kinematics are integrated to ~1e-8, so 1e-7 rad against 0.71 rad
  EXPECT_NEAR(s.euler_rad.z(), tau_z / (2.0 * jzz), 1e-7);
  EXPECT_NEAR(s.body_rates_radps.z(), tau_z / jzz, 1e-7);
  // and the body neither tilts nor climbs
  EXPECT_LT(std::abs(s.euler_rad.x()) + std::abs(s.euler_rad.y()), 1e-9);
  EXPECT_NEAR(s.position_m.z(), c.initial_position_m[2], 1e-9);
}

TEST(RigidBodyTest, ExternalTorqueGivesYawAcceleration) {
  // GIVEN a body at rest with a test torque about body z (gravity stays, so it also falls)
  const VehicleConfig c = high_vehicle();
  RigidBody body(c);
  const double tau_z = 0.03;
  body.set_external_wrench_for_test(Vec3::Zero(), Vec3(0.0, 0.0, tau_z));
  // WHEN 1 s is integrated
  run(body, 100, 0.01);
  const VehicleSample s = body.state();
  // THEN psi(1) = tau / (2 Jzz), for the same reason as with the rotors
  EXPECT_NEAR(s.euler_rad.z(), tau_z / (2.0 * c.inertia_kgm2[2]), 1e-7);
  EXPECT_NEAR(s.position_m.z(), c.initial_position_m[2] - 0.5 * kGravity, 1e-9);
}

TEST(RigidBodyTest, ExternalForceIsAppliedInTheWorldFrame) {
  // GIVEN a yawed body with a world-frame test force that cancels gravity and pushes along +x
  VehicleConfig c;
  c.initial_yaw_rad = 1.0;
  RigidBody body(c);
  body.set_external_wrench_for_test(Vec3(2.0, 0.0, c.mass_kg * kGravity), Vec3::Zero());
  // WHEN 1 s is integrated
  run(body, 100, 0.01);
  const VehicleSample s = body.state();
  // THEN a = F / m along world x whatever the heading (a body-frame force would go off at 1 rad)
  EXPECT_NEAR(s.position_m.x(), c.initial_position_m[0] + 0.5 * 2.0 / c.mass_kg, 1e-9);
  EXPECT_NEAR(s.position_m.y(), c.initial_position_m[1], 1e-9);
  EXPECT_NEAR(s.position_m.z(), c.initial_position_m[2], 1e-9);
}

// Thrusts with the left rotors (+y: 1 and 2) offset by +d and the right ones (0 and 3) by -d.
MotorThrusts left_right(double hover, double d) {
  return {hover - d, hover + d, hover + d, hover - d};
}

TEST(RigidBodyTest, MoreThrustOnTheLeftRollsPositive) {
  // GIVEN a hovering body with more thrust on the left rotors than on the right
  const VehicleConfig c;
  const RotorGeometry g = RotorGeometry::x_configuration(c.arm_length_m);
  const double d = 0.2;
  const double hover = hover_thrust(c);
  const MotorThrusts thrust = left_right(hover, d);
  double tau_x = 0.0;  // sum y_i T_i
  for (int i = 0; i < 4; ++i) tau_x += g.position_m[i].y() * thrust[i];
  ASSERT_GT(tau_x, 0.0);
  RigidBody left(c);
  left.set_motor_thrusts(thrust);
  RigidBody right(c);
  right.set_motor_thrusts(left_right(hover, -d));
  // WHEN 0.1 s is integrated (short, so the tilt stays small)
  run(left, 10, 0.01);
  run(right, 10, 0.01);
  // THEN the left side rises: positive roll rate and roll, with p = tau_x t / Jxx (the rate is
  // along a principal axis, so no gyroscopic coupling); mirrored thrust rolls the other way
  const VehicleSample l = left.state();
  const VehicleSample r = right.state();
  EXPECT_GT(l.body_rates_radps.x(), 0.0);
  EXPECT_GT(l.euler_rad.x(), 0.0);
  EXPECT_NEAR(l.body_rates_radps.x(), tau_x * 0.1 / c.inertia_kgm2[0], 1e-9);
  EXPECT_LT(r.body_rates_radps.x(), 0.0);
  EXPECT_LT(r.euler_rad.x(), 0.0);
  // and the left/right split causes neither pitch nor yaw (one CCW and one CW rotor per side,
  // one front and one rear)
  EXPECT_LT(std::abs(l.body_rates_radps.y()) + std::abs(l.body_rates_radps.z()), 1e-12);
}

TEST(RigidBodyTest, MoreThrustAtTheFrontPitchesNoseUp) {
  // GIVEN more thrust on the front rotors (0 and 2, +x) than on the rear ones
  const VehicleConfig c;
  const double d = 0.2;
  const double hover = hover_thrust(c);
  RigidBody body(c);
  body.set_motor_thrusts({hover + d, hover - d, hover + d, hover - d});
  // WHEN 0.1 s is integrated
  run(body, 10, 0.01);
  const VehicleSample s = body.state();
  // THEN the nose rises, which in FLU is a negative pitch (tau_y = -sum x_i T_i < 0)
  EXPECT_LT(s.body_rates_radps.y(), 0.0);
  EXPECT_LT(s.euler_rad.y(), 0.0);
  EXPECT_LT(std::abs(s.body_rates_radps.x()) + std::abs(s.body_rates_radps.z()), 1e-12);
}

TEST(RigidBodyTest, IdenticalInputsGiveBitIdenticalStates) {
  // GIVEN two bodies from the same configuration and initial state
  const VehicleConfig c = asymmetric_vehicle();
  RigidBody a(c);
  RigidBody b(c);
  VehicleSample init;
  init.position_m = Vec3(0.0, 0.0, 5.0);
  init.body_rates_radps = Vec3(0.3, -0.2, 0.1);
  a.set_state(init);
  b.set_state(init);
  // WHEN both get the same time-varying thrusts for 500 steps
  const double hover = hover_thrust(c);
  for (int k = 0; k < 500; ++k) {
    const double phase = 0.05 * k;
    const MotorThrusts thrust = {hover + 0.3 * std::sin(phase), hover - 0.2 * std::cos(phase),
                                 hover + 0.1 * std::sin(2.0 * phase), hover};
    a.set_motor_thrusts(thrust);
    b.set_motor_thrusts(thrust);
    a.step(0.01);
    b.step(0.01);
  }
  // THEN their states are bit-identical: the integrator and the force evaluation use no
  // threads, clocks or random numbers, and every step depends only on the state and inputs
  EXPECT_TRUE(bit_identical(a.state(), b.state()));
  EXPECT_TRUE(bit_identical(a.angular_momentum_world(), b.angular_momentum_world()));
  // and the inputs did something (the comparison is not between two resting bodies)
  EXPECT_GT(a.state().body_rates_radps.norm(), 0.5);
}

TEST(RigidBodyTest, NonFiniteThrustIsTreatedAsZero) {
  // GIVEN one body commanded NaN, +Inf and -Inf on three rotors and another commanded 0 on them
  const VehicleConfig c;
  const double hover = hover_thrust(c);
  RigidBody broken(c);
  broken.set_motor_thrusts({kNaN, hover, kInf, -kInf});
  RigidBody reference(c);
  reference.set_motor_thrusts({0.0, hover, 0.0, 0.0});
  // WHEN both are stepped for 1 s
  run(broken, 100, 0.01);
  run(reference, 100, 0.01);
  const VehicleSample s = broken.state();
  // THEN no NaN or Inf reaches the state
  EXPECT_TRUE(s.position_m.allFinite());
  EXPECT_TRUE(s.velocity_mps.allFinite());
  EXPECT_TRUE(s.euler_rad.allFinite());
  EXPECT_TRUE(s.body_rates_radps.allFinite());
  // and the non-finite commands acted exactly like zero thrust
  EXPECT_TRUE(bit_identical(s, reference.state()));
}

TEST(RigidBodyTest, ThrustIsClampedToTheRotorLimits) {
  // GIVEN one body commanded 100 N per rotor (above the 6 N limit) and one commanded -5 N
  const VehicleConfig c = high_vehicle();
  RigidBody strong(c);
  strong.set_motor_thrusts({100.0, 100.0, 100.0, 100.0});
  RigidBody negative(c);
  negative.set_motor_thrusts({-5.0, -5.0, -5.0, -5.0});
  // WHEN 1 s is integrated
  run(strong, 100, 0.01);
  run(negative, 100, 0.01);
  // THEN the first climbs with 4 T_max / m - g (a rotor cannot exceed its limit) and the second
  // falls freely (a rotor cannot pull); constant accelerations, so exact up to rounding
  const double climb = 4.0 * c.max_motor_thrust_n / c.mass_kg - kGravity;
  EXPECT_NEAR(strong.state().velocity_mps.z(), climb, 1e-9);
  EXPECT_NEAR(negative.state().velocity_mps.z(), -kGravity, 1e-9);
}

TEST(RigidBodyTest, CutMotorsForcesZeroThrust) {
  // GIVEN a body hovering high above the ground
  VehicleConfig c;
  c.initial_position_m = {0.0, 0.0, 50.0};
  RigidBody body(c);
  const double t = hover_thrust(c);
  body.set_motor_thrusts({t, t, t, t});
  run(body, 50, 0.01);
  const double z0 = body.state().position_m.z();
  // WHEN the motors are cut and thrust is commanded again
  body.cut_motors();
  body.set_motor_thrusts({t, t, t, t});
  run(body, 100, 0.01);
  const VehicleSample s = body.state();
  // THEN the command is ignored and the body falls freely for 1 s (constant acceleration)
  EXPECT_TRUE(s.motors_cut);
  EXPECT_NEAR(s.position_m.z(), z0 - 0.5 * kGravity, 1e-9);
}

TEST(RigidBodyTest, ArmedMotorsDriveTheRotorsAgain) {
  // GIVEN a body whose motors were cut while it hovered high above the ground
  VehicleConfig c;
  c.initial_position_m = {0.0, 0.0, 50.0};
  RigidBody body(c);
  const double t = hover_thrust(c);
  body.cut_motors();
  run(body, 10, 0.01);
  const double falling = body.state().velocity_mps.z();
  // WHEN the motors are armed again and given more than hover thrust
  body.arm_motors();
  body.set_motor_thrusts({2 * t, 2 * t, 2 * t, 2 * t});
  run(body, 100, 0.01);
  // THEN the flag clears and the body accelerates upwards at g (twice its weight, minus it)
  const VehicleSample s = body.state();
  EXPECT_FALSE(s.motors_cut);
  EXPECT_NEAR(s.velocity_mps.z(), falling + kGravity * 1.0, 1e-9);
}

// The ground plane z = 0 (Simbody's smooth sphere/half-space contact on the feet).
VehicleConfig on_the_ground() {
  VehicleConfig c;
  c.initial_position_m = {0.0, 0.0, c.gear_height_m};
  return c;
}

TEST(GroundTest, AVehicleRestsOnItsFeet) {
  // GIVEN a vehicle standing on the ground with its motors idle
  const VehicleConfig c = on_the_ground();
  RigidBody body(c);
  // WHEN 3 s pass
  double lowest = 1.0;
  for (int k = 0; k < 300; ++k) {
    body.step(0.01);
    lowest = std::min(lowest, body.lowest_point_m());
  }
  const VehicleSample s = body.state();
  // THEN it settles on its feet: sunk less than a millimetre, at rest, level, in place
  EXPECT_NEAR(s.position_m.z(), c.gear_height_m, 1e-3);
  EXPECT_GT(lowest, -1e-3);
  EXPECT_LT(s.velocity_mps.norm(), 1e-3);
  EXPECT_LT(s.euler_rad.head<2>().norm(), 1e-6);
  EXPECT_LT(s.position_m.head<2>().norm(), 1e-6);
}

TEST(GroundTest, TakesOffAndLandsAgain) {
  // GIVEN a vehicle on the ground
  const VehicleConfig c = on_the_ground();
  RigidBody body(c);
  run(body, 100, 0.01);
  // WHEN its rotors give 1.2 m g for 1 s, then m g for 1 s, then 0.9 m g until it is down
  const double t = hover_thrust(c);
  body.set_motor_thrusts({1.2 * t, 1.2 * t, 1.2 * t, 1.2 * t});
  run(body, 100, 0.01);
  // THEN it climbs (0.2 g for 1 s: about 1 m)
  EXPECT_NEAR(body.state().position_m.z(), c.gear_height_m + 0.5 * 0.2 * kGravity, 0.05);
  body.set_motor_thrusts({t, t, t, t});
  run(body, 100, 0.01);
  body.set_motor_thrusts({0.9 * t, 0.9 * t, 0.9 * t, 0.9 * t});
  double speed_at_touchdown = 0.0;
  for (int k = 0; k < 400 && body.lowest_point_m() > 0.0; ++k) {
    speed_at_touchdown = body.state().velocity_mps.norm();
    body.step(0.01);
  }
  body.set_motor_thrusts({0, 0, 0, 0});
  run(body, 200, 0.01);
  // and lands (about 2 m/s, 0.1 g over 2 m) to rest on its feet again
  EXPECT_GT(speed_at_touchdown, 1.5);
  const VehicleSample s = body.state();
  EXPECT_NEAR(s.position_m.z(), c.gear_height_m, 1e-3);
  EXPECT_LT(s.velocity_mps.norm(), 1e-3);
}

TEST(GroundTest, AHardFallStopsAtTheGround) {
  // GIVEN a vehicle falling from 10 m with its motors off, tilted and turning
  VehicleConfig c;
  c.initial_position_m = {0.0, 0.0, 10.0};
  RigidBody body(c);
  VehicleSample init = body.state();
  init.euler_rad = Vec3(2.5, 0.3, 0.0);  // nearly upside down
  init.body_rates_radps = Vec3(1.0, -2.0, 0.5);
  body.set_state(init);
  // WHEN it hits the ground (about 14 m/s) and 4 s pass
  double lowest = 1e9;
  double fastest = 0.0;
  for (int k = 0; k < 600; ++k) {
    fastest = std::max(fastest, body.state().velocity_mps.norm());
    body.step(0.01);
    lowest = std::min(lowest, body.lowest_point_m());
  }
  // THEN the ground stops it within a few centimetres (on its hubs or its top), and it lies still
  EXPECT_GT(fastest, 13.0);
  EXPECT_GT(lowest, -0.05);
  const VehicleSample s = body.state();
  EXPECT_GT(s.position_m.z(), 0.0);
  EXPECT_LT(s.velocity_mps.norm(), 0.05);
}

TEST(GroundTest, ContactStepsAreDeterministic) {
  // GIVEN two identical vehicles dropped onto the ground
  VehicleConfig c;
  c.initial_position_m = {0.0, 0.0, 1.0};
  RigidBody a(c), b(c);
  // WHEN both fall and bounce for 2 s
  run(a, 200, 0.01);
  run(b, 200, 0.01);
  // THEN their states are bit-identical
  EXPECT_TRUE(bit_identical(a.state(), b.state()));
}

// Beyond the ideal plant: motor lag, body drag, rotor drag (each off by default).
TEST(PlantTest, TheRotorSpeedsFollowTheirCommandWithTheMotorTimeConstant) {
  // GIVEN a body at rest high up, rotors at rest with a 50 ms lag, commanded 1.5 m g in all
  VehicleConfig c = high_vehicle();
  c.motor_time_constant_s = 0.05;
  RigidBody body(c);
  const double t = 1.5 * hover_thrust(c), tau = c.motor_time_constant_s;
  body.set_motor_thrusts({t, t, t, t});
  // WHEN 1 s is integrated
  run(body, 100, 0.01);
  // THEN the rotor speeds are w_c (1 - e^-t/tau) (RotorPy's lag, on the speed), the thrust
  // T_c (1 - e^-t/tau)^2, and v(1) = (4 T_c / m)(1 - 2 tau (1 - e^-1/tau) + tau/2 (1 - e^-2/tau))
  // - g: the exact lag, integrated by RK4 at h / tau = 0.2, and closer with substeps
  const double w_c = std::sqrt(t / c.thrust_coefficient);
  for (double w : body.rotor_speeds()) EXPECT_NEAR(w, w_c * (1.0 - std::exp(-1.0 / tau)), 1e-9);
  const double impulse =
      1.0 - 2.0 * tau * (1.0 - std::exp(-1.0 / tau)) + 0.5 * tau * (1.0 - std::exp(-2.0 / tau));
  const double expected = 4.0 * t / c.mass_kg * impulse - kGravity * 1.0;
  EXPECT_NEAR(body.state().velocity_mps.z(), expected, 1e-5);
  VehicleConfig fine = c;
  fine.physics_substeps = 10;
  RigidBody finer(fine);
  finer.set_motor_thrusts({t, t, t, t});
  run(finer, 100, 0.01);
  EXPECT_NEAR(finer.state().velocity_mps.z(), expected, 1e-9);
  // AND a step from half to full speed is not the thrust's lag: after one time constant the
  // thrust is k_f (w_c (1 - e^-1 / 2))^2, below the thrust lag's T_c (1 - e^-1 / 2) by
  // T_c (e^-1 / 2)(1 - e^-1 / 2)
  VehicleConfig half = c;
  RigidBody stepped(half);
  stepped.set_motor_thrusts({t, t, t, t});
  stepped.set_rotor_speeds({0.5 * w_c, 0.5 * w_c, 0.5 * w_c, 0.5 * w_c});
  for (int k = 0; k < 5; ++k) stepped.step(0.01);
  const double w = w_c * (1.0 - 0.5 * std::exp(-1.0));
  EXPECT_NEAR(stepped.rotor_speeds()[0], w, 1e-9);
  EXPECT_NEAR(stepped.rotor_wrench_body().force_n.z(), 4.0 * c.thrust_coefficient * w * w, 1e-9);
  EXPECT_THROW(RigidBody(high_vehicle()).set_rotor_speeds({1.0, 1.0, 1.0, 1.0}), std::logic_error);
  EXPECT_THROW(stepped.set_rotor_speeds({kNaN, 1.0, 1.0, 1.0}), std::invalid_argument);
  // AND without the lag the same command gives the instant thrust's climb
  VehicleConfig ideal = high_vehicle();
  RigidBody instant(ideal);
  instant.set_motor_thrusts({t, t, t, t});
  run(instant, 100, 0.01);
  EXPECT_NEAR(instant.state().velocity_mps.z(), 4.0 * t / c.mass_kg - kGravity, 1e-9);
}

TEST(PlantTest, QuadraticDragGivesTheTerminalVelocity) {
  // GIVEN a body falling with quadratic drag 0.1 N/(m/s)^2 along its z axis
  VehicleConfig c = high_vehicle();
  c.drag_quadratic = {0.0, 0.0, 0.1};
  RigidBody body(c);
  // WHEN it falls 20 s
  run(body, 2000, 0.01);
  // THEN it falls at sqrt(m g / k)
  EXPECT_NEAR(body.state().velocity_mps.z(), -std::sqrt(c.mass_kg * kGravity / 0.1), 1e-3);
}

TEST(PlantTest, ParasiticDragActsOnTheAirspeedsNorm) {
  // GIVEN RotorPy's Hummingbird drag c_D = (0.005, 0.005, 0.01), level, flying 3 m/s forward
  // into a 3 m/s crosswind (the airspeed diagonal in the body's x-y plane), rotors still
  VehicleConfig c = high_vehicle();
  c.drag_quadratic = {0.005, 0.005, 0.01};
  RigidBody body(c);
  VehicleSample s = body.state();
  s.velocity_mps = Vec3(3.0, 0.0, 0.0);
  body.set_state(s);
  body.set_wind(Vec3(0.0, 3.0, 0.0));
  // WHEN the wrench is evaluated
  const Vec3 f = body.rotor_wrench_body().force_n;
  // THEN each axis feels -|v| c v = 0.064 N (per axis it would be 0.045 N), and no moment
  const double airspeed = std::sqrt(18.0);
  EXPECT_NEAR(f.x(), -airspeed * 0.005 * 3.0, 1e-15);
  EXPECT_NEAR(f.y(), airspeed * 0.005 * 3.0, 1e-15);
  EXPECT_NEAR(f.z(), 0.0, 1e-15);
  EXPECT_NEAR(body.rotor_wrench_body().moment_nm.norm(), 0.0, 1e-15);
}

TEST(PlantTest, RotorDragAtTheHubsDampsTheBodyRates) {
  // GIVEN a hovering body with RotorPy's rotor drag, rolling at 1 rad/s, at rest otherwise
  VehicleConfig c = high_vehicle();
  c.rotor_drag_kd = 1.19e-4;
  c.rotor_drag_kz = 2.32e-4;
  RigidBody body(c);
  const double t = hover_thrust(c);
  body.set_motor_thrusts({t, t, t, t});
  VehicleSample s = body.state();
  s.body_rates_radps = Vec3(1.0, 0.0, 0.0);
  body.set_state(s);
  // WHEN the wrench is evaluated
  const RigidBody::Wrench w = body.rotor_wrench_body();
  // THEN each hub moves at omega x r_i, and its drag -w k_z (omega x r_i)_z acts with the arm
  // r_i,y: a roll moment -4 w k_z (L / sqrt 2)^2 = -2 w k_z L^2, opposing the rate
  const double speed = std::sqrt(t / c.thrust_coefficient), arm = c.arm_length_m;
  EXPECT_NEAR(w.moment_nm.x(), -2.0 * speed * c.rotor_drag_kz * arm * arm, 1e-12);
  EXPECT_LT(w.moment_nm.x(), 0.0);
  EXPECT_NEAR(w.moment_nm.y(), 0.0, 1e-15);
  // AND the in-plane drag of the hubs cancels between opposite rotors: no net force but the thrust
  EXPECT_NEAR(w.force_n.x(), 0.0, 1e-15);
  EXPECT_NEAR(w.force_n.y(), 0.0, 1e-15);
  EXPECT_NEAR(w.force_n.z(), 4.0 * t, 1e-12);
}

TEST(PlantTest, TranslationalLiftGrowsWithTheAirspeedInTheRotorPlane) {
  // GIVEN hover thrust and RotorPy's k_h, level, flying 3 m/s forward
  VehicleConfig c = high_vehicle();
  c.translational_lift_kh = 3.39e-3;
  RigidBody body(c);
  const double t = hover_thrust(c);
  body.set_motor_thrusts({t, t, t, t});
  VehicleSample s = body.state();
  s.velocity_mps = Vec3(3.0, 0.0, 0.0);
  body.set_state(s);
  // THEN the thrust is 4 (T + k_h v^2): 0.12 N more, with no moment
  const RigidBody::Wrench w = body.rotor_wrench_body();
  EXPECT_NEAR(w.force_n.z() - 4.0 * t, 4.0 * 3.39e-3 * 9.0, 1e-12);
  EXPECT_NEAR(w.moment_nm.norm(), 0.0, 1e-12);
  // AND climbing straight up adds none (the airspeed is along the rotor axis)
  s.velocity_mps = Vec3(0.0, 0.0, 3.0);
  body.set_state(s);
  EXPECT_NEAR(body.rotor_wrench_body().force_n.z(), 4.0 * t, 1e-12);
}

TEST(PlantTest, LinearDragDecaysTheSpeedExponentially) {
  // GIVEN a level body moving at 5 m/s along x, linear drag 0.5 N/(m/s) along body x
  VehicleConfig c = high_vehicle();
  c.drag_linear = {0.5, 0.0, 0.0};
  RigidBody body(c);
  VehicleSample s = body.state();
  s.velocity_mps = Vec3(5.0, 0.0, 0.0);
  body.set_state(s);
  // WHEN 2 s are integrated
  run(body, 200, 0.01);
  // THEN v = 5 e^(-k t / m)
  EXPECT_NEAR(body.state().velocity_mps.x(), 5.0 * std::exp(-0.5 * 2.0 / c.mass_kg), 1e-7);
}

TEST(PlantTest, RotorDragGrowsWithTheRotorSpeeds) {
  // GIVEN a hovering body moving at 2 m/s along x, with RotorPy's rotor drag k_d
  VehicleConfig c = high_vehicle();
  c.rotor_drag_kd = 1.19e-4;
  RigidBody body(c);
  VehicleSample s = body.state();
  s.velocity_mps = Vec3(2.0, 0.0, 0.0);
  body.set_state(s);
  const double t = hover_thrust(c);
  body.set_motor_thrusts({t, t, t, t});
  // WHEN 1 s is integrated
  run(body, 100, 0.01);
  // THEN the drag 4 w k_d v (w = sqrt(T / k_f)) decays the speed exponentially, and the hover
  // holds (k_z is 0)
  const double k = 4.0 * std::sqrt(t / c.thrust_coefficient) * c.rotor_drag_kd;
  EXPECT_NEAR(body.state().velocity_mps.x(), 2.0 * std::exp(-k * 1.0 / c.mass_kg), 1e-7);
  EXPECT_NEAR(body.state().velocity_mps.z(), 0.0, 1e-9);
}

TEST(PlantTest, TheWindDragsABodyAtRestToTheWindsSpeed) {
  // GIVEN a level body at rest, linear drag 0.5 N/(m/s) on x and y, in a 3 m/s wind along y
  VehicleConfig c = high_vehicle();
  c.drag_linear = {0.5, 0.5, 0.0};
  RigidBody body(c);
  body.set_wind(Vec3(0.0, 3.0, 0.0));
  // WHEN 2 s are integrated (gravity free: a test wrench holds the weight)
  body.set_external_wrench_for_test(Vec3(0.0, 0.0, c.mass_kg * kGravity), Vec3::Zero());
  run(body, 200, 0.01);
  // THEN the drag acts on the velocity through the air: v_y = 3 (1 - e^(-k t / m)), v_x = 0
  EXPECT_NEAR(body.state().velocity_mps.y(), 3.0 * (1.0 - std::exp(-0.5 * 2.0 / c.mass_kg)), 1e-7);
  EXPECT_NEAR(body.state().velocity_mps.x(), 0.0, 1e-12);
  // AND without drag the same wind does nothing
  RigidBody bare(high_vehicle());
  bare.set_wind(Vec3(0.0, 3.0, 0.0));
  run(bare, 100, 0.01);
  EXPECT_EQ(bare.state().velocity_mps.y(), 0.0);
  EXPECT_THROW(body.set_wind(Vec3(kNaN, 0.0, 0.0)), std::invalid_argument);
}

TEST(PlantTest, TheGroundEffectLiftsAHoverNearTheGround) {
  // GIVEN hover thrust, level, with the rotor hubs at z = R (one rotor radius above the ground)
  VehicleConfig c = high_vehicle();
  c.ground_effect = true;
  c.rotor_radius_m = 0.1;
  RigidBody body(c);
  VehicleSample s = body.state();
  s.position_m = Vec3(0.0, 0.0, 0.1);
  body.set_state(s);
  const double t = hover_thrust(c);
  body.set_motor_thrusts({t, t, t, t});
  // WHEN one short step is taken (far from the feet' contact: the gear is 5 cm below)
  body.step(0.001);
  // THEN the thrust is m g / (1 - (R / 4 z)^2) = m g 16/15: an upward acceleration of g / 15
  EXPECT_NEAR(body.state().velocity_mps.z(), kGravity / 15.0 * 0.001, 1e-6);
  // AND high up the same command hovers
  VehicleConfig high = high_vehicle();
  high.ground_effect = true;
  high.rotor_radius_m = 0.1;
  RigidBody far(high);
  far.set_motor_thrusts({t, t, t, t});
  far.step(0.001);
  EXPECT_NEAR(far.state().velocity_mps.z(), 0.0, 1e-6);
}

TEST(RigidBodyTest, RejectsInvalidArguments) {
  // GIVEN a body
  const VehicleConfig c;
  RigidBody body(c);
  // THEN a step that is not positive and finite is refused, as is a non-finite state
  EXPECT_THROW(body.step(0.0), std::invalid_argument);
  EXPECT_THROW(body.step(-0.01), std::invalid_argument);
  EXPECT_THROW(body.step(kNaN), std::invalid_argument);
  VehicleSample bad;
  bad.position_m.x() = kNaN;
  EXPECT_THROW(body.set_state(bad), std::invalid_argument);
  // and a configuration no physical body can have is refused
  VehicleConfig impossible;
  impossible.inertia_kgm2 = {0.01, 0.01, 0.05};  // Jzz > Jxx + Jyy
  EXPECT_THROW(RigidBody{impossible}, std::invalid_argument);
  VehicleConfig massless;
  massless.mass_kg = 0.0;
  EXPECT_THROW(RigidBody{massless}, std::invalid_argument);
}

TEST(RigidBodyTest, MovedBodyKeepsIntegrating) {
  // GIVEN a falling body moved into another object halfway
  const VehicleConfig c = high_vehicle();
  RigidBody first(c);
  run(first, 50, 0.01);
  RigidBody moved(std::move(first));
  // WHEN the moved-to object continues
  run(moved, 50, 0.01);
  // THEN the trajectory continues unbroken: 1 s of free fall in total
  EXPECT_NEAR(moved.state().position_m.z(), c.initial_position_m[2] - 0.5 * kGravity, 1e-9);
}

// One row of tests/unit/fixtures/scenario3_replay.csv: a recorded vehicle state and the rotor
// thrusts the controller commanded at that tick.
struct ReplayRow {
  long tick = 0;
  VehicleSample state;
  MotorThrusts thrust_n = {0.0, 0.0, 0.0, 0.0};
};

std::vector<ReplayRow> load_replay(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::vector<ReplayRow> rows;
  std::string line;
  bool header_seen = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen) {  // tick, x, y, z, vx, vy, vz, roll, pitch, yaw, p, q, r, thrust0..3
      header_seen = true;
      continue;
    }
    std::stringstream cells(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(cells, cell, ',')) v.push_back(std::stod(cell));
    if (v.size() != 17) throw std::runtime_error(path + ": a row without 17 columns: " + line);
    ReplayRow r;
    r.tick = static_cast<long>(v[0]);
    r.state.position_m = Vec3(v[1], v[2], v[3]);
    r.state.velocity_mps = Vec3(v[4], v[5], v[6]);
    r.state.euler_rad = Vec3(v[7], v[8], v[9]);
    r.state.body_rates_radps = Vec3(v[10], v[11], v[12]);
    r.thrust_n = {v[13], v[14], v[15], v[16]};
    rows.push_back(r);
  }
  return rows;
}

// The angle of the rotation that takes one attitude to the other: free of the ZYX convention's
// wrap-around and of its 1/cos(pitch) amplification.
double attitude_difference_rad(const Vec3& euler_a, const Vec3& euler_b) {
  const math::Mat3 r =
      math::rotation_from_euler(euler_a).transpose() * math::rotation_from_euler(euler_b);
  // acos of (trace - 1) / 2 loses half the digits near zero; the skew part keeps them.
  const Vec3 skew(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  return std::atan2(0.5 * skew.norm(), 0.5 * (r.trace() - 1.0));
}

TEST(RigidBodyTest, FastIntegratorMatchesReferenceOverARecordedFlight) {
  // GIVEN every 10th tick of a recorded scenario 3 flight (take-off, following the person
  // through the pillars, tilts up to the 0.6 rad limit), and one body of each integrator
  const std::vector<ReplayRow> rows =
      load_replay(std::string(UAV_SOURCE_DIR) + "/tests/unit/fixtures/scenario3_replay.csv");
  ASSERT_GE(rows.size(), 300u);
  VehicleConfig c;  // the vehicle of scenario 3 is the default one
  VehicleConfig reference_config = c;
  reference_config.integrator = VehicleConfig::Integrator::kReference;
  RigidBody fast(c);
  RigidBody reference(reference_config);
  // WHEN each is set to every recorded state with its recorded thrusts and stepped one tick
  constexpr double kDt = 0.01;
  double worst_position_m = 0.0, worst_attitude_rad = 0.0, worst_velocity_mps = 0.0;
  double largest_rate_radps = 0.0;
  long worst_tick = -1;
  for (const ReplayRow& r : rows) {
    fast.set_state(r.state);
    reference.set_state(r.state);
    fast.set_motor_thrusts(r.thrust_n);
    reference.set_motor_thrusts(r.thrust_n);
    fast.step(kDt);
    reference.step(kDt);
    const VehicleSample f = fast.state();
    const VehicleSample ref = reference.state();
    const double dp = (f.position_m - ref.position_m).norm();
    const double da = attitude_difference_rad(f.euler_rad, ref.euler_rad);
    if (da > worst_attitude_rad) worst_tick = r.tick;
    worst_position_m = std::max(worst_position_m, dp);
    worst_attitude_rad = std::max(worst_attitude_rad, da);
    worst_velocity_mps = std::max(worst_velocity_mps, (f.velocity_mps - ref.velocity_mps).norm());
    largest_rate_radps = std::max(largest_rate_radps, r.state.body_rates_radps.norm());
  }
  // THEN one step of the fast integrator lands within 1e-9 m and 1e-9 rad of the reference's
  // (measured: ~9e-11 m and ~7.5e-10 rad, RK4's truncation error at the fastest attitude
  // manoeuvres; the reference itself is ~1e-10 m from the exact solution)
  EXPECT_LE(worst_position_m, 1e-9);
  EXPECT_LE(worst_attitude_rad, 1e-9) << "worst at tick " << worst_tick;
  EXPECT_LE(worst_velocity_mps, 1e-8);
  // and the flight did manoeuvre (the comparison is not between two hovering bodies)
  EXPECT_GT(largest_rate_radps, 0.5);
  RecordProperty("worst_position_m", std::to_string(worst_position_m));
  RecordProperty("worst_attitude_rad", std::to_string(worst_attitude_rad));
  std::cout << "one-step fast - reference: position " << worst_position_m << " m, attitude "
            << worst_attitude_rad << " rad, velocity " << worst_velocity_mps << " m/s\n";
}

TEST(RigidBodyTest, SubstepsConvergeOnTheReference) {
  // GIVEN a body tumbling at several rad/s under uneven thrust
  VehicleConfig c = asymmetric_vehicle();
  VehicleSample init;
  init.position_m = Vec3(0.0, 0.0, 5.0);
  init.euler_rad = Vec3(0.3, -0.2, 1.0);
  init.body_rates_radps = Vec3(2.0, -3.0, 1.0);
  const MotorThrusts thrust = {1.0, 4.0, 2.0, 3.0};
  auto one_step = [&](VehicleConfig::Integrator integrator, std::uint32_t substeps, double dt_s) {
    VehicleConfig v = c;
    v.integrator = integrator;
    v.physics_substeps = substeps;
    RigidBody body(v);
    body.set_state(init);
    body.set_motor_thrusts(thrust);
    body.step(dt_s);
    return body.state();
  };
  // WHEN a long tick (0.05 s, a 20 Hz scenario) is taken in 1, 2, 4 and 8 RK4 substeps
  const double dt = 0.05;
  const VehicleSample ref = one_step(VehicleConfig::Integrator::kReference, 1, dt);
  double previous = 0.0;
  for (std::uint32_t n : {1u, 2u, 4u, 8u}) {
    const VehicleSample f = one_step(VehicleConfig::Integrator::kFast, n, dt);
    const double error = attitude_difference_rad(f.euler_rad, ref.euler_rad);
    // THEN the error falls as 1/n^4 (a factor 16 per halving; at least 8 leaves room for the
    // reference's own error), until it reaches the reference's accuracy
    if (n > 1) {
      EXPECT_TRUE(error < previous / 8.0 || error < 1e-10) << n << " substeps";
    }
    previous = error;
    // and the time lands exactly on dt whatever the number of substeps
    EXPECT_EQ(f.time_s, dt);
  }
  // (measured 3.7e-5, 2.2e-6, 1.4e-7 and 8.5e-9 rad)
  EXPECT_LT(previous, 1e-8);
}

// Several vehicles of a tick integrated side by side (dynamics' ParallelJobs).
TEST(ParallelJobsTest, BodiesSteppedOnSeveralThreadsEndBitIdenticalToOneThread) {
  // GIVEN seven differently commanded bodies, twice
  const auto make = [] {
    std::vector<RigidBody> bodies;
    for (int i = 0; i < 7; ++i) {
      VehicleConfig c;
      c.initial_position_m = {1.0 * i, 0.0, 2.0};
      bodies.emplace_back(c);
      const double t = (0.22 + 0.01 * i) * kGravity;
      bodies.back().set_motor_thrusts({t, t * 1.01, t, t * 0.99});
    }
    return bodies;
  };
  std::vector<RigidBody> serial = make(), parallel = make();
  // WHEN one set takes 100 ticks one body after the other and the other on three threads
  ParallelJobs one(1), three(3);
  ASSERT_EQ(three.threads(), 3u);
  for (int k = 0; k < 100; ++k) {
    one.run(serial.size(), [&](std::size_t i) { serial[i].step(0.01); });
    three.run(parallel.size(), [&](std::size_t i) { parallel[i].step(0.01); });
  }
  // THEN every body's state is bit-identical, and they differ from each other (they moved)
  for (std::size_t i = 0; i < serial.size(); ++i) {
    EXPECT_TRUE(bit_identical(serial[i].state(), parallel[i].state())) << "body " << i;
  }
  EXPECT_FALSE(bit_identical(parallel[0].state(), parallel[6].state()));
}

TEST(ParallelJobsTest, EveryJobRunsOnceAndTheFirstFailureIsRethrown) {
  ParallelJobs jobs(2);
  std::vector<std::atomic<int>> ran(50);
  // WHEN 50 jobs run, jobs 7 and 30 throwing
  try {
    jobs.run(ran.size(), [&](std::size_t i) {
      ++ran[i];
      if (i == 7 || i == 30) throw std::runtime_error("job " + std::to_string(i));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    // THEN the lowest-numbered failure is rethrown
    EXPECT_STREQ(e.what(), "job 7");
  }
  // and every job still ran exactly once; the pool runs the next batch as usual
  for (std::size_t i = 0; i < ran.size(); ++i) EXPECT_EQ(ran[i].load(), 1) << i;
  std::atomic<int> sum{0};
  jobs.run(10, [&](std::size_t i) { sum += static_cast<int>(i); });
  EXPECT_EQ(sum.load(), 45);
  // and the thread count is one per job at most, one per core by default
  EXPECT_EQ(ParallelJobs::count_for(1, 0), 1u);
  EXPECT_EQ(ParallelJobs::count_for(10, 4), 4u);
  EXPECT_EQ(ParallelJobs::count_for(3, 8), 3u);
  EXPECT_GE(ParallelJobs::count_for(10, 0), 1u);
}

// ---- The contacts the dynamics tells (Step::contacts), with their fields -----------------------

// Steps vehicle 0 of `step` with its motors off until a contact begins (at most 3 s at 100 Hz).
std::vector<ContactEvent> fall_until_contact(Step& step) {
  for (std::int64_t k = 0; k < 300; ++k) {
    const StepOutputs out = step.publish(k);
    if (k > 0) {
      std::vector<ContactEvent> events = step.contacts(k, out.states);
      if (!events.empty()) return events;
    }
    step.integrate([](std::size_t n, const std::function<void(std::size_t)>& job) {
      for (std::size_t i = 0; i < n; ++i) job(i);
    });
  }
  return {};
}

TEST(ContactsTest, AHardFallIsAGroundCrashWithItsFieldsAndASoftOneATouchdown) {
  // GIVEN a vehicle dropped from 1.5 m (about 5 m/s at the ground, above crash_speed_mps)
  Scenario s;
  s.vehicle.initial_position_m = {1.0, 2.0, 1.5};
  s.run.vehicle_id = 7;
  Step hard(s);
  // WHEN it falls THEN it tells one ground crash: no index, its speed, how deep, where
  const std::vector<ContactEvent> events = fall_until_contact(hard);
  ASSERT_EQ(events.size(), 1u);
  const ContactEvent& e = events[0];
  EXPECT_EQ(e.kind, "crash");
  EXPECT_EQ(e.hit, "ground");
  EXPECT_EQ(e.hit_index, -1);
  EXPECT_EQ(e.vehicle_id, 7u);
  EXPECT_NEAR(e.speed_mps, std::sqrt(2.0 * kGravity * (1.5 - s.vehicle.gear_height_m)), 0.15);
  EXPECT_LT(e.clearance_m, 0.0);
  EXPECT_GT(e.clearance_m, -0.05);
  EXPECT_NEAR(e.position_m.x(), 1.0, 1e-6);
  EXPECT_NEAR(e.position_m.y(), 2.0, 1e-6);
  EXPECT_NEAR(e.position_m.z(), s.vehicle.gear_height_m, 0.05);
  EXPECT_DOUBLE_EQ(e.time_s, static_cast<double>(e.tick) * s.run.dt());
  EXPECT_EQ(e.text.rfind("ground at ", 0), 0u) << e.text;
  // AND from 0.2 m (under 2 m/s) the same contact is a touchdown
  Scenario soft;
  soft.vehicle.initial_position_m = {0.0, 0.0, 0.2};
  Step low(soft);
  const std::vector<ContactEvent> landed = fall_until_contact(low);
  ASSERT_EQ(landed.size(), 1u);
  EXPECT_EQ(landed[0].kind, "touchdown");
  EXPECT_EQ(landed[0].hit, "ground");
  EXPECT_LT(landed[0].speed_mps, soft.vehicle.crash_speed_mps);
}

TEST(ContactsTest, ObstacleWalkerAndVehicleContactsNameWhatTheyHit) {
  // GIVEN a box with its face at x = 4.5, three standing walkers at y = 10, 20, 30, and two
  // vehicles (ids 4 and 9) flying at 1 m
  Scenario s;
  Obstacle box;
  box.kind = Obstacle::Kind::kBox;
  box.center_m = {5.0, 0.0, 1.0};
  box.size_m = {1.0, 1.0, 2.0};
  s.world.obstacles = {box};
  for (double y : {10.0, 20.0, 30.0}) {
    Walker w;
    w.speed_mps = 0.0;
    w.waypoints_m = {{0.0, y}};
    s.world.walkers.push_back(w);
  }
  VehicleSpec a, b;
  a.id = 4;
  a.initial_position_m = {0.0, -10.0, 1.0};
  b.id = 9;
  b.initial_position_m = {0.0, -20.0, 1.0};
  s.vehicles = {a, b};
  s.run.vehicle_id = 4;
  s.vehicle.crash_ends_flight = false;  // each crash of vehicle 4 told, to see each named
  Step step(s);
  // The world as the world role publishes it: the map, and the (standing) walkers of each tick.
  step.set_map(*world::from_bytes(world::to_bytes(*world::build_map(s.world))));
  const std::vector<WalkerSample> walkers = walkers_at(walker_paths(s.world), 0.0);
  const double r = s.vehicle.radius_m;
  const auto states = [&](const Vec3& pa, const Vec3& pb, std::int64_t k) {
    std::vector<VehicleSample> v(2);
    v[0].position_m = pa;
    v[1].position_m = pb;
    v[0].velocity_mps = Vec3(0.8, 0.0, 0.0);
    v[1].velocity_mps = Vec3(0.0, -0.6, 0.0);
    for (VehicleSample& x : v) {
      x.tick = k;
      x.time_s = 0.01 * static_cast<double>(k);
    }
    return v;
  };
  const Vec3 far_b(0.0, -20.0, 1.0);
  // WHEN vehicle 4 flies clear, then into the box's face
  EXPECT_TRUE(step.contacts(1, states({0.0, -10.0, 1.0}, far_b, 1), walkers).empty());
  std::vector<ContactEvent> e =
      step.contacts(2, states({4.5 - r + 0.1, 0.0, 1.0}, far_b, 2), walkers);
  // THEN it tells an obstacle crash: the map has no index; its speed, depth and place
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].kind, "crash");
  EXPECT_EQ(e[0].hit, "obstacle");
  EXPECT_EQ(e[0].hit_index, -1);
  EXPECT_EQ(e[0].vehicle_id, 4u);
  EXPECT_EQ(e[0].tick, 2);
  EXPECT_DOUBLE_EQ(e[0].speed_mps, 0.8);
  EXPECT_NEAR(e[0].clearance_m, -0.1, s.world.resolution_m);
  EXPECT_EQ(e[0].position_m, Vec3(4.5 - r + 0.1, 0.0, 1.0));
  // AND staying in it tells nothing more
  EXPECT_TRUE(step.contacts(3, states({4.5 - r + 0.1, 0.0, 1.0}, far_b, 3), walkers).empty());
  // WHEN it flies into the second walker THEN the crash names walker 1
  e = step.contacts(4, states({0.3 + r - 0.05, 20.0, 1.0}, far_b, 4), walkers);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].hit, "walker");
  EXPECT_EQ(e[0].hit_index, 1);
  EXPECT_NEAR(e[0].clearance_m, -0.05, 1e-12);
  EXPECT_EQ(e[0].text.rfind("walker 1 at ", 0), 0u) << e[0].text;
  // WHEN the two vehicles touch (centres 0.5 m apart) THEN each tells it, naming the other's id
  e = step.contacts(5, states({0.0, -10.0, 1.0}, {0.5, -10.0, 1.0}, 5), walkers);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].vehicle_id, 4u);
  EXPECT_EQ(e[0].hit, "vehicle");
  EXPECT_EQ(e[0].hit_index, 9);
  EXPECT_NEAR(e[0].clearance_m, 0.5 - 2.0 * r, 1e-12);
  EXPECT_EQ(e[0].text.rfind("vehicle 9 at ", 0), 0u) << e[0].text;
  EXPECT_EQ(e[1].vehicle_id, 9u);
  EXPECT_EQ(e[1].hit, "vehicle");
  EXPECT_EQ(e[1].hit_index, 4);
  EXPECT_DOUBLE_EQ(e[1].speed_mps, 0.6);
  EXPECT_EQ(e[1].position_m, Vec3(0.5, -10.0, 1.0));
}

// A vehicle hovering at 1 m moving at 1 m/s toward the face of a box (x = 4.5), its rotors
// commanded to hover every tick, for 3 s: the contacts it told and the largest x it reached.
struct IntoTheWall {
  std::vector<ContactEvent> events;
  double max_x = -1e9;
  VehicleSample last;
};
IntoTheWall fly_into_the_wall(bool crash_ends_flight) {
  Scenario s;
  Obstacle box;
  box.kind = Obstacle::Kind::kBox;
  box.center_m = {5.0, 0.0, 1.5};
  box.size_m = {1.0, 2.0, 3.0};
  s.world.obstacles = {box};
  s.vehicle.initial_position_m = {4.5 - s.vehicle.radius_m - 0.05, 0.0, 1.0};
  s.vehicle.crash_ends_flight = crash_ends_flight;
  Step step(s);
  step.set_map(*world::from_bytes(world::to_bytes(*world::build_map(s.world))));
  VehicleSample start = step.body(0).state();
  start.velocity_mps = Vec3(1.0, 0.0, 0.0);
  step.body(0).set_state(start);
  const double hover = hover_thrust(s.vehicle);
  IntoTheWall out;
  for (std::int64_t k = 0; k < 300; ++k) {
    const StepOutputs o = step.publish(k);
    out.max_x = std::max(out.max_x, o.states[0].position_m.x());
    out.last = o.states[0];
    if (k > 0) {
      for (ContactEvent& e : step.contacts(k, o.states)) out.events.push_back(e);
    }
    step.command(0, {hover, hover, hover, hover}, k);
    step.integrate([](std::size_t n, const std::function<void(std::size_t)>& job) {
      for (std::size_t i = 0; i < n; ++i) job(i);
    });
  }
  return out;
}

TEST(ContactsTest, ACrashEndsTheFlightTheVehicleFallsFromWhereItTouched) {
  // GIVEN a vehicle flying into a wall with its rotors commanded to hover throughout
  // WHEN it touches the wall
  const IntoTheWall r = fly_into_the_wall(true);
  // THEN it tells one crash, saying the flight ends, and nothing of its fall after it
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].hit, "obstacle");
  EXPECT_NE(r.events[0].text.find("the flight ends"), std::string::npos) << r.events[0].text;
  // AND it goes no deeper than the one step that brought it in: its centre stays outside
  const double radius = Scenario().vehicle.radius_m;
  EXPECT_LT(r.max_x, r.events[0].position_m.x() + 1e-9);
  EXPECT_GT(4.5 - r.max_x, radius - 0.02);
  // AND the commands no longer drive it: the motors are cut and it lies on the ground
  EXPECT_TRUE(r.last.motors_cut);
  EXPECT_NEAR(r.last.position_m.z(), Scenario().vehicle.gear_height_m, 0.02);
  EXPECT_NEAR(r.last.position_m.x(), r.events[0].position_m.x(), 0.05);
}

TEST(ContactsTest, WithoutCrashEndsFlightTheVehicleFliesOnThroughTheWall) {
  // GIVEN the same flight with vehicle.crash_ends_flight false
  const IntoTheWall r = fly_into_the_wall(false);
  // THEN it tells the crash and flies on into the box, its motors on
  ASSERT_GE(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].hit, "obstacle");
  EXPECT_EQ(r.events[0].text.find("the flight ends"), std::string::npos);
  EXPECT_GT(r.max_x, 5.0);
  EXPECT_FALSE(r.last.motors_cut);
}

}  // namespace
}  // namespace uav::dynamics
