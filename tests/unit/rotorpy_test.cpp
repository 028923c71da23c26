// The plant against RotorPy's model (spencerfolk/rotorpy, rotorpy/vehicles/multirotor.py): for
// each state of tests/unit/data/rotorpy_reference.json (computed once from RotorPy's own
// Multirotor, its commit and parameters recorded in the file), our rotors' and the air's wrench,
// and the state one 10 ms step later under the held rotor-speed command.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "dynamics/rigid_body.hpp"
#include "uav/math.hpp"
#include "uav/rotors.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::dynamics {
namespace {

using math::Vec3;
using nlohmann::json;

json load_reference() {
  const std::string path = std::string(UAV_SOURCE_DIR) + "/tests/unit/data/rotorpy_reference.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  return json::parse(in);
}

Vec3 vec3(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

// RotorPy's quaternion [x, y, z, w], body to world.
math::Mat3 rotation(const json& q) {
  const Eigen::Quaterniond quaternion(q.at(3).get<double>(), q.at(0).get<double>(),
                                      q.at(1).get<double>(), q.at(2).get<double>());
  return quaternion.normalized().toRotationMatrix();
}

// Our rotor index for each of RotorPy's r1..r4, matched by position; their spins must agree
// (RotorPy's yaw moment is +dir k_m w^2, ours -spin k_tau w^2).
std::array<int, 4> rotor_map(const json& params) {
  const RotorGeometry ours = RotorGeometry::x_configuration(params.at("arm_length").get<double>());
  std::array<int, 4> map{};
  for (int r = 0; r < 4; ++r) {
    const Vec3 p = vec3(params.at("rotor_pos_m").at(r));
    int best = 0;
    for (int i = 1; i < 4; ++i) {
      if ((ours.position_m[i] - p).norm() < (ours.position_m[best] - p).norm()) best = i;
    }
    EXPECT_LT((ours.position_m[best] - p).norm(), 1e-9) << "rotor r" << r + 1;
    EXPECT_EQ(-ours.spin[best], params.at("rotor_directions").at(r).get<int>()) << "rotor r" << r + 1;
    map[r] = best;
  }
  return map;
}

VehicleConfig vehicle_of(const json& c) {
  VehicleConfig v;
  const std::string preset = c.at("preset");
  v.apply_preset(preset == "hummingbird" ? VehicleConfig::Preset::kHummingbird
                                         : VehicleConfig::Preset::kCrazyflie);
  const json& p = c.at("params");
  // The preset carries RotorPy's figures: only the flapping case overrides one (k_flap).
  EXPECT_EQ(v.mass_kg, p.at("mass").get<double>());
  EXPECT_EQ(v.inertia_kgm2[0], p.at("Ixx").get<double>());
  EXPECT_EQ(v.inertia_kgm2[1], p.at("Iyy").get<double>());
  EXPECT_EQ(v.inertia_kgm2[2], p.at("Izz").get<double>());
  EXPECT_EQ(v.arm_length_m, p.at("arm_length").get<double>());
  EXPECT_EQ(v.thrust_coefficient, p.at("k_eta").get<double>());
  EXPECT_EQ(v.torque_coefficient, p.at("k_m").get<double>());
  EXPECT_EQ(v.rotor_drag_kd, p.at("k_d").get<double>());
  EXPECT_EQ(v.rotor_drag_kz, p.at("k_z").get<double>());
  EXPECT_EQ(v.translational_lift_kh, p.at("k_h").get<double>());
  EXPECT_EQ(v.drag_quadratic[0], p.at("c_Dx").get<double>());
  EXPECT_EQ(v.drag_quadratic[1], p.at("c_Dy").get<double>());
  EXPECT_EQ(v.drag_quadratic[2], p.at("c_Dz").get<double>());
  EXPECT_EQ(v.motor_time_constant_s, p.at("tau_m").get<double>());
  EXPECT_EQ(p.at("rotor_speed_min").get<double>(), 0.0);  // ours: thrust in [0, max]
  const double w_max = p.at("rotor_speed_max").get<double>();
  EXPECT_NEAR(v.max_motor_thrust_n, v.thrust_coefficient * w_max * w_max, 1e-15);
  v.flapping_moment_kflap = p.at("k_flap").get<double>();
  v.initial_position_m = {0.0, 0.0, 1000.0};
  return v;
}

// One case: our body in the case's state and command. The reference integrator unless
// `substeps` is given (the fast RK4 in that many substeps).
RigidBody body_of(const json& c, const std::array<int, 4>& map, std::uint32_t substeps) {
  VehicleConfig v = vehicle_of(c);
  if (substeps > 0) {
    v.integrator = VehicleConfig::Integrator::kFast;
    v.physics_substeps = substeps;
  } else {
    v.integrator = VehicleConfig::Integrator::kReference;
  }
  RigidBody body(v);
  const json& s = c.at("state");
  VehicleSample sample = body.state();
  sample.position_m = vec3(s.at("x"));
  sample.velocity_mps = vec3(s.at("v"));
  sample.euler_rad = math::euler_from_rotation(rotation(s.at("q_xyzw")));
  sample.body_rates_radps = vec3(s.at("w"));
  body.set_state(sample);
  body.set_wind(vec3(s.at("wind")));
  MotorThrusts command{};
  std::array<double, 4> speeds{};
  for (int r = 0; r < 4; ++r) {
    const double w = c.at("cmd_rotor_speeds").at(r);
    command[map[r]] = v.thrust_coefficient * w * w;  // clamped by the body to its limit
    speeds[map[r]] = s.at("rotor_speeds").at(r).get<double>();
  }
  body.set_motor_thrusts(command);
  body.set_rotor_speeds(speeds);  // after the command: a command restarts the lag from now
  return body;
}

// |a - b| relative to b's size (absolute below 1e-9 of it: a zero moment).
double relative(const Vec3& a, const Vec3& b) { return (a - b).norm() / std::max(b.norm(), 1e-9); }

struct StateDifference {
  double worst = 0.0;  // [m], [m/s], [-] (rotation matrix entries), [rad/s]
  double rotor_speeds = 0.0;  // [rad/s]
};

StateDifference after_step(RigidBody& body, const json& c, const std::array<int, 4>& map,
                           double dt) {
  body.step(dt);
  const VehicleSample got = body.state();
  const json& want = c.at("after");
  StateDifference d;
  const double position = (got.position_m - vec3(want.at("x"))).cwiseAbs().maxCoeff();
  const double velocity = (got.velocity_mps - vec3(want.at("v"))).cwiseAbs().maxCoeff();
  const double attitude = (math::rotation_from_euler(got.euler_rad) - rotation(want.at("q_xyzw")))
                              .cwiseAbs()
                              .maxCoeff();
  const double rates = (got.body_rates_radps - vec3(want.at("w"))).cwiseAbs().maxCoeff();
  d.worst = std::max({position, velocity, attitude, rates});
  const std::array<double, 4> w = body.rotor_speeds();
  for (int r = 0; r < 4; ++r) {
    d.rotor_speeds = std::max(
        d.rotor_speeds, std::abs(w[map[r]] - want.at("rotor_speeds").at(r).get<double>()));
  }
  return d;
}

TEST(RotorPyTest, TheFixtureNamesItsSourceAndCoversTheStates) {
  // GIVEN the fixture
  const json ref = load_reference();
  // THEN it records RotorPy's commit and RotorPy's g, and at least ten states
  EXPECT_NE(ref.at("source").get<std::string>().find("spencerfolk/rotorpy"), std::string::npos);
  EXPECT_EQ(ref.at("gravity_mps2").get<double>(), math::kGravity);
  EXPECT_GE(ref.at("cases").size(), 10u);
}

TEST(RotorPyTest, TheWrenchIsRotorPysInEveryState) {
  // GIVEN each reference state, our body in it with the same rotor speeds, airspeed and rates
  const json ref = load_reference();
  double worst_force = 0.0, worst_moment = 0.0;
  for (const json& c : ref.at("cases")) {
    SCOPED_TRACE(c.at("name").get<std::string>());
    const std::array<int, 4> map = rotor_map(c.at("params"));
    const RigidBody body = body_of(c, map, 0);
    // WHEN the rotors' and the air's wrench is evaluated
    const RigidBody::Wrench w = body.rotor_wrench_body();
    // THEN it is RotorPy's FtotB and MtotB to 1e-6 relative
    const double force = relative(w.force_n, vec3(c.at("force_body_n")));
    const double moment = relative(w.moment_nm, vec3(c.at("moment_body_nm")));
    EXPECT_LT(force, 1e-6);
    EXPECT_LT(moment, 1e-6);
    worst_force = std::max(worst_force, force);
    worst_moment = std::max(worst_moment, moment);
  }
  std::cout << "worst relative difference to RotorPy: force " << worst_force << ", moment "
            << worst_moment << "\n";
}

TEST(RotorPyTest, OneStepLandsOnRotorPysState) {
  // GIVEN each reference state and its held rotor-speed command
  const json ref = load_reference();
  const double dt = ref.at("dt_s");
  double worst_reference = 0.0, worst_fast = 0.0, worst_speeds = 0.0;
  for (const json& c : ref.at("cases")) {
    SCOPED_TRACE(c.at("name").get<std::string>());
    const std::array<int, 4> map = rotor_map(c.at("params"));
    // WHEN one 10 ms step is integrated, by the reference integrator and by the fast one in
    // 0.5 ms substeps (the motor lag's 5 ms time constant needs them: at one substep RK4 meets
    // e^(-2) in a step; at 1 ms the spin-up is 9.9e-7 off)
    RigidBody reference = body_of(c, map, 0);
    RigidBody fast = body_of(c, map, 20);
    const StateDifference r = after_step(reference, c, map, dt);
    const StateDifference f = after_step(fast, c, map, dt);
    // THEN both land on RotorPy's state within 1e-6 (m, m/s, rotation entries, rad/s), and the
    // rotor speeds, solved exactly, within 1e-9 rad/s
    EXPECT_LT(r.worst, 1e-6);
    EXPECT_LT(f.worst, 1e-6);
    EXPECT_LT(r.rotor_speeds, 1e-9);
    EXPECT_LT(f.rotor_speeds, 1e-9);
    worst_reference = std::max(worst_reference, r.worst);
    worst_fast = std::max(worst_fast, f.worst);
    worst_speeds = std::max({worst_speeds, r.rotor_speeds, f.rotor_speeds});
  }
  std::cout << "worst one-step difference to RotorPy: reference integrator " << worst_reference
            << ", fast (20 substeps) " << worst_fast << ", rotor speeds " << worst_speeds
            << " rad/s\n";
}

}  // namespace
}  // namespace uav::dynamics
