// Unit tests of the follow controller and its mixer, open loop and closed around a small
// test-only rigid-body plant (the real simulator is a separate service).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "controller/follow_controller.hpp"
#include "controller/step.hpp"
#include "uav/math.hpp"
#include "uav/rotors.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::controller {
namespace {

using math::Vec2;
using math::Vec3;

constexpr double kControlDt = 0.01;                          // [s] 100 Hz, the default run rate
constexpr int kSubsteps = 10;                                // 1 ms plant steps per control tick
constexpr double kHoverThrust = 1.0 * math::kGravity / 4.0;  // [N] per rotor, m = 1 kg

// Prints a measured figure and attaches it to the test's XML record.
void figure(const std::string& name, double value) {
  std::printf("[  FIGURE  ] %s = %.6g\n", name.c_str(), value);
  ::testing::Test::RecordProperty(name, std::to_string(value));
}

// 12-state rigid body: Newton in the world frame, Euler's equation J w_dot + w x J w = tau in
// the body frame, eta_dot = W(eta) w, integrated by RK4. Rotor forces and reaction torques are
// summed from the rotor positions (r x F), not from the allocation matrix, so the mixer is
// checked against the physics rather than against itself.
class RigidBodyPlant {
 public:
  struct State {
    Vec3 position = Vec3::Zero();  // world
    Vec3 velocity = Vec3::Zero();  // world
    Vec3 euler = Vec3::Zero();     // ZYX roll, pitch, yaw
    Vec3 rates = Vec3::Zero();     // body p, q, r
  };

  explicit RigidBodyPlant(const VehicleConfig& vehicle)
      : vehicle_(vehicle), rotors_(RotorGeometry::x_configuration(vehicle.arm_length_m)) {
    inertia_ = Vec3(vehicle.inertia_kgm2[0], vehicle.inertia_kgm2[1], vehicle.inertia_kgm2[2])
                   .asDiagonal();
  }

  // Body-frame total thrust [N] and torque [N m] of the rotor thrusts.
  void wrench(const MotorThrusts& thrust, double* collective, Vec3* torque) const {
    *collective = 0.0;
    *torque = Vec3::Zero();
    for (int i = 0; i < 4; ++i) {
      *collective += thrust[i];
      *torque += rotors_.position_m[i].cross(Vec3(0.0, 0.0, thrust[i]));
      torque->z() -= rotors_.spin[i] * vehicle_.torque_per_thrust_m() * thrust[i];
    }
  }

  void advance(const MotorThrusts& thrust, double dt) {
    double collective;
    Vec3 torque;
    wrench(thrust, &collective, &torque);
    const State k1 = derivative(state, collective, torque);
    const State k2 = derivative(add(state, k1, dt / 2), collective, torque);
    const State k3 = derivative(add(state, k2, dt / 2), collective, torque);
    const State k4 = derivative(add(state, k3, dt), collective, torque);
    state.position += dt / 6 * (k1.position + 2 * k2.position + 2 * k3.position + k4.position);
    state.velocity += dt / 6 * (k1.velocity + 2 * k2.velocity + 2 * k3.velocity + k4.velocity);
    state.euler += dt / 6 * (k1.euler + 2 * k2.euler + 2 * k3.euler + k4.euler);
    state.rates += dt / 6 * (k1.rates + 2 * k2.rates + 2 * k3.rates + k4.rates);
  }

  VehicleSample sample(std::int64_t tick) const {
    VehicleSample s;
    s.tick = tick;
    s.time_s = static_cast<double>(tick) * kControlDt;
    s.position_m = state.position;
    s.velocity_mps = state.velocity;
    s.euler_rad =
        Vec3(math::wrap_angle(state.euler.x()), state.euler.y(), math::wrap_angle(state.euler.z()));
    s.body_rates_radps = state.rates;
    s.euler_rates_radps = math::euler_rates_matrix(state.euler) * state.rates;
    return s;
  }

  State state;

 private:
  State derivative(const State& s, double collective, const Vec3& torque) const {
    State d;
    d.position = s.velocity;
    d.velocity = math::rotation_from_euler(s.euler) * Vec3(0, 0, collective / vehicle_.mass_kg) -
                 Vec3(0, 0, math::kGravity);
    d.euler = math::euler_rates_matrix(s.euler) * s.rates;
    d.rates = inertia_.inverse() * (torque - s.rates.cross(inertia_ * s.rates));
    return d;
  }
  static State add(const State& s, const State& d, double h) {
    State r;
    r.position = s.position + h * d.position;
    r.velocity = s.velocity + h * d.velocity;
    r.euler = s.euler + h * d.euler;
    r.rates = s.rates + h * d.rates;
    return r;
  }

  VehicleConfig vehicle_;
  RotorGeometry rotors_;
  math::Mat3 inertia_;
};

// The control law alone: no setpoint blend at a change of failsafe stage (the tests of the
// blend set resume_s themselves), so a step response is the gains' own.
ControllerConfig law_only() {
  ControllerConfig c;
  c.resume_s = 0.0;
  return c;
}

// Controller and plant in a loop with one tick of latency: the command computed from the state
// of tick k drives the plant from tick k+1 to k+2, as the real lockstep chain does.
class ClosedLoop {
 public:
  explicit ClosedLoop(const ControllerConfig& config = law_only(),
                      const VehicleConfig& vehicle = VehicleConfig{})
      : plant(vehicle), controller(config, vehicle) {
    applied_.fill(vehicle.mass_kg * math::kGravity / 4.0);
  }

  // One control tick; `in.vehicle` is filled from the plant.
  // fresh: the inputs given are one tick old, as in a lockstep run (their time_s is set here);
  // otherwise their own time_s is kept (a lost input keeps its age growing).
  Output tick(Input in, bool fresh = true) {
    in.vehicle = plant.sample(tick_);
    if (fresh && in.has_target) in.target.time_s = in.vehicle.time_s - kControlDt;
    if (fresh && in.has_avoidance) in.avoidance.time_s = in.vehicle.time_s - kControlDt;
    const Output out = controller.step(in, kControlDt);
    for (int i = 0; i < kSubsteps; ++i) plant.advance(applied_, kControlDt / kSubsteps);
    applied_ = out.thrust_n;
    ++tick_;
    return out;
  }
  double time_s() const { return static_cast<double>(tick_) * kControlDt; }

  RigidBodyPlant plant;
  FollowController controller;

 private:
  MotorThrusts applied_;
  std::int64_t tick_ = 0;
};

Input with_target(const TargetSample& target) {
  Input in;
  in.has_target = true;
  in.target = target;
  return in;
}

// The setpoint of a target standing at the origin facing +x (defaults: 1.2 m behind, 1.5 m up).
Vec3 still_target_setpoint() {
  const ControllerConfig c;
  return Vec3(-c.follow_distance_m, 0.0, c.height_m);
}

double horizontal_distance(const Vec3& a, const Vec3& b) { return (a - b).head<2>().norm(); }

// --- Mixer --------------------------------------------------------------------------------------

TEST(Mixer, ReproducesFeasibleCommandsExactly) {
  // GIVEN the default vehicle's mixer and commands the four rotors can deliver
  const VehicleConfig vehicle;
  const Mixer mixer(vehicle);
  const std::vector<Eigen::Vector4d> commands = {
      {9.81, 0.0, 0.0, 0.0},   {12.0, 0.3, -0.2, 0.05},
      {5.0, -0.1, 0.1, -0.02}, {20.0, 0.2, 0.2, 0.0},
      {2.0, 0.0, 0.0, 0.03},   {22.0, 0.05, -0.05, 0.01}};  // last: 5.83 of 6 N
  for (const auto& command : commands) {
    // WHEN they are mixed
    const MotorThrusts thrust = mixer.mix(command[0], command.tail<3>());
    // THEN the forward allocation gives the command back: A^-1 is exact up to rounding (1e-9),
    // and no rotor leaves its physical range
    const Eigen::Vector4d back = mixer.wrench(thrust);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(back[k], command[k], 1e-9) << "component " << k;
    for (double t : thrust) {
      EXPECT_GE(t, 0.0);
      EXPECT_LE(t, vehicle.max_motor_thrust_n);
    }
  }
}

TEST(Mixer, TorquesAreTheOnesTheRigidBodyFeels) {
  // GIVEN the mixer and the rotor forces summed as r x F plus reaction torques
  const VehicleConfig vehicle;
  const Mixer mixer(vehicle);
  const RigidBodyPlant plant(vehicle);
  // WHEN a pure roll, pitch and yaw torque are mixed in turn
  for (const Vec3& torque : {Vec3(0.2, 0, 0), Vec3(0, 0.2, 0), Vec3(0, 0, 0.05)}) {
    double collective;
    Vec3 felt;
    plant.wrench(mixer.mix(9.81, torque), &collective, &felt);
    // THEN the body feels exactly that torque and thrust: the allocation matrix has the same
    // signs as the physics (a sign error would flip an axis and make the loop unstable)
    EXPECT_NEAR(collective, 9.81, 1e-9);
    EXPECT_NEAR((felt - torque).norm(), 0.0, 1e-9);
  }
}

TEST(Mixer, GivesUpYawFirstWhenOutsideTheFeasibleSet) {
  // GIVEN a command whose yaw torque alone needs 4.7 N of differential thrust per rotor
  const VehicleConfig vehicle;
  const Mixer mixer(vehicle);
  const Eigen::Vector4d command(12.0, 0.3, -0.2, 0.3);
  // WHEN it is mixed
  const MotorThrusts thrust = mixer.mix(command[0], command.tail<3>());
  const Eigen::Vector4d back = mixer.wrench(thrust);
  // THEN every rotor is within [0, max] (rotors cannot pull or exceed their motor)
  for (double t : thrust) {
    EXPECT_GE(t, 0.0);
    EXPECT_LE(t, vehicle.max_motor_thrust_n);
  }
  // AND collective and roll/pitch torque are kept exactly (they hold altitude and attitude)
  EXPECT_NEAR(back[0], command[0], 1e-9);
  EXPECT_NEAR(back[1], command[1], 1e-9);
  EXPECT_NEAR(back[2], command[2], 1e-9);
  // AND the yaw torque is reduced but keeps its sign, reduced no more than needed: one rotor
  // sits on a limit, otherwise more yaw would have fitted
  EXPECT_GT(back[3], 0.0);
  EXPECT_LT(back[3], command[3]);
  const auto at_limit = [&](double t) {
    return std::abs(t) < 1e-9 || std::abs(t - vehicle.max_motor_thrust_n) < 1e-9;
  };
  EXPECT_TRUE(std::any_of(thrust.begin(), thrust.end(), at_limit));
  figure("mixer_yaw_kept_fraction", back[3] / command[3]);
}

TEST(Mixer, ShiftsCollectiveToKeepRollPitchNearFullThrust) {
  // GIVEN 22 N of collective (5.5 N per rotor) and a roll torque needing +-1.4 N per rotor
  const VehicleConfig vehicle;
  const Mixer mixer(vehicle);
  const MotorThrusts thrust = mixer.mix(22.0, Vec3(0.8, 0.0, 0.1));
  const Eigen::Vector4d back = mixer.wrench(thrust);
  // THEN the roll torque survives whole (attitude first), yaw is dropped, and the collective is
  // lowered just enough that the most loaded rotor is at its maximum
  EXPECT_NEAR(back[1], 0.8, 1e-9);
  EXPECT_NEAR(back[2], 0.0, 1e-9);
  EXPECT_NEAR(back[3], 0.0, 1e-9);
  EXPECT_LT(back[0], 22.0);
  EXPECT_NEAR(*std::max_element(thrust.begin(), thrust.end()), vehicle.max_motor_thrust_n, 1e-9);
  figure("mixer_shifted_collective_n", back[0]);

  // GIVEN a roll/pitch torque whose rotor spread (10.6 N) exceeds the rotor range (6 N)
  const MotorThrusts scaled = mixer.mix(12.0, Vec3(1.5, 1.5, 0.0));
  const Eigen::Vector4d scaled_back = mixer.wrench(scaled);
  // THEN the torque is scaled down with its direction kept, and the rotors stay in range
  EXPECT_NEAR(scaled_back[1], scaled_back[2], 1e-9);
  EXPECT_LT(scaled_back[1], 1.5);
  for (double t : scaled) {
    EXPECT_GE(t, 0.0);
    EXPECT_LE(t, vehicle.max_motor_thrust_n);
  }

  // GIVEN a negative collective (an impossible pull) THEN every rotor is off
  for (double t : mixer.mix(-3.0, Vec3::Zero())) EXPECT_EQ(t, 0.0);
}

// --- Closed loop: regulation --------------------------------------------------------------------

struct StepFigures {
  double overshoot_fraction;  // largest excursion past the setpoint along the initial error
  double settling_time_s;     // last time the error was outside 2 cm
  double final_error_m;
  double max_cross_axis_m;  // largest deviation orthogonal to the initial error
};

StepFigures run_step(const Vec3& offset, double duration_s) {
  ClosedLoop loop;
  const Vec3 setpoint = still_target_setpoint();
  loop.plant.state.position = setpoint + offset;
  const Input in = with_target(TargetSample{});
  const Vec3 toward = -offset.normalized();
  StepFigures f{0.0, 0.0, 0.0, 0.0};
  while (loop.time_s() < duration_s - 1e-9) {
    loop.tick(in);
    const Vec3 error = loop.plant.state.position - setpoint;
    const double along = error.dot(toward);  // > 0: past the setpoint
    f.overshoot_fraction = std::max(f.overshoot_fraction, along / offset.norm());
    f.max_cross_axis_m = std::max(f.max_cross_axis_m, (error - error.dot(toward) * toward).norm());
    if (error.norm() > 0.02) f.settling_time_s = loop.time_s();
  }
  f.final_error_m = (loop.plant.state.position - setpoint).norm();
  return f;
}

// Overshoot bound: a second-order loop overshoots exp(-pi z / sqrt(1 - z^2)), 4.6 % at damping
// z = 0.7; staying under 5 % says the loop is at least that well damped.
constexpr double kMaxOvershoot = 0.05;

TEST(FollowController, SettlesOneMetreHorizontalErrorsWithoutOvershoot) {
  for (const Vec3& offset : {Vec3(1, 0, 0), Vec3(0, 1, 0)}) {
    // GIVEN the vehicle hovering 1 m off its setpoint along x (then y), target standing still
    // WHEN the loop runs for 10 s
    const StepFigures f = run_step(offset, 10.0);
    const std::string axis = offset.x() != 0.0 ? "x" : "y";
    figure("step_" + axis + "_overshoot_fraction", f.overshoot_fraction);
    figure("step_" + axis + "_settling_time_s", f.settling_time_s);
    figure("step_" + axis + "_cross_axis_m", f.max_cross_axis_m);
    // THEN it overshoots less than 5 % (damping >= 0.7)
    EXPECT_LT(f.overshoot_fraction, kMaxOvershoot) << axis;
    // AND stays within 2 cm after 3.0 s: a critically damped pair at 2.5 rad/s needs
    // 5.8 / 2.5 = 2.3 s to reach 2 %, plus the attitude loop's lag
    EXPECT_LT(f.settling_time_s, 3.0) << axis;
    EXPECT_LT(f.final_error_m, 0.02) << axis;
    // AND the altitude and the other horizontal axis move less than 5 mm: tilt compensation
    // keeps the vertical thrust at m g while the vehicle leans (without it the 0.57 rad lean
    // loses 16 % of the lift and the vehicle dips about 2 cm)
    EXPECT_LT(f.max_cross_axis_m, 0.005) << axis;
  }
}

TEST(FollowController, SettlesOneMetreAltitudeErrorWithoutOvershoot) {
  // GIVEN the vehicle hovering 1 m below its setpoint, target standing still
  // WHEN the loop runs for 10 s
  const StepFigures f = run_step(Vec3(0, 0, -1), 10.0);
  figure("step_z_overshoot_fraction", f.overshoot_fraction);
  figure("step_z_settling_time_s", f.settling_time_s);
  figure("step_z_final_error_m", f.final_error_m);
  // THEN it overshoots less than 5 %, settles within 2 cm by 2 s (a pair at 4.0 rad/s with
  // damping 0.93 needs about 1.5 s to reach 2 %) and the integral leaves no slow tail: its pole
  // is cancelled by its zero, so the error is under 2 mm at 10 s
  EXPECT_LT(f.overshoot_fraction, kMaxOvershoot);
  EXPECT_LT(f.settling_time_s, 2.0);
  EXPECT_LT(f.final_error_m, 0.002);
  // AND it does not drift sideways (a vertical step asks for no tilt)
  EXPECT_LT(f.max_cross_axis_m, 1e-3);
}

TEST(FollowController, IntegratesOutAMassError) {
  // GIVEN a vehicle 10 % heavier than the controller believes, hovering on its setpoint
  VehicleConfig heavier;
  heavier.mass_kg = 1.1;
  ClosedLoop loop(law_only(), VehicleConfig{});
  loop.plant = RigidBodyPlant(heavier);
  loop.plant.state.position = still_target_setpoint();
  const Input in = with_target(TargetSample{});
  double sag = 0.0;
  // WHEN the loop runs 10 s
  while (loop.time_s() < 10.0) {
    loop.tick(in);
    sag = std::max(sag, still_target_setpoint().z() - loop.plant.state.position.z());
  }
  const double final_error = std::abs(loop.plant.state.position.z() - still_target_setpoint().z());
  figure("mass_error_max_sag_m", sag);
  figure("mass_error_final_m", final_error);
  // THEN the vehicle sags by less than the 0.98 m/s^2 shortfall over kp (6 cm) and the integral
  // (time constant kp / ki = 2 s) has removed the error to 2 mm after five time constants
  EXPECT_LT(sag, 0.06);
  EXPECT_LT(final_error, 0.002);
}

TEST(FollowController, HoversOnQuarterWeightPerRotor) {
  // GIVEN the vehicle at rest on its setpoint, target standing still
  ClosedLoop loop;
  loop.plant.state.position = still_target_setpoint();
  const Input in = with_target(TargetSample{});
  double worst = 0.0;
  // WHEN the loop runs 5 s
  while (loop.time_s() < 5.0) {
    const Output out = loop.tick(in);
    for (double t : out.thrust_n) worst = std::max(worst, std::abs(t - kHoverThrust));
  }
  figure("hover_max_thrust_deviation_n", worst);
  // THEN each rotor carries a quarter of the weight, m g / 4 = 2.4525 N, to 1 mN: at the
  // equilibrium every feedback term is zero and gravity compensation is the whole command
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT((loop.plant.state.position - still_target_setpoint()).norm(), 1e-3);
}

TEST(FollowController, TurnsToTargetHeadingTheShortWay) {
  // GIVEN the vehicle on its setpoint but yawed 1 rad away from the target's heading
  ClosedLoop loop;
  loop.plant.state.position = still_target_setpoint();
  loop.plant.state.euler.z() = 1.0;
  const Input in = with_target(TargetSample{});
  double overshoot = 0.0, settling = 0.0;
  // WHEN the loop runs 6 s
  while (loop.time_s() < 6.0) {
    loop.tick(in);
    const double yaw = math::wrap_angle(loop.plant.state.euler.z());
    overshoot = std::max(overshoot, -yaw);
    if (std::abs(yaw) > 0.02) settling = loop.time_s();
  }
  figure("yaw_step_overshoot_rad", overshoot);
  figure("yaw_step_settling_time_s", settling);
  // THEN it turns back without overshooting 5 % (critically damped PD at 3 rad/s) and is within
  // 0.02 rad by 3 s (5.8 / 3 = 1.9 s, plus the time at the max_yaw_accel clamp)
  EXPECT_LT(overshoot, kMaxOvershoot * 1.0);
  EXPECT_LT(settling, 3.0);
  // AND the position did not move: yaw torque comes from reaction torques, not from tilt
  EXPECT_LT((loop.plant.state.position - still_target_setpoint()).norm(), 1e-3);

  // GIVEN the vehicle at yaw 3.0 rad and the target's heading -3.0 rad (0.28 rad apart across pi)
  TargetSample across;
  across.yaw_rad = -3.0;
  ClosedLoop wrap;
  wrap.plant.state.position =
      Vec3(-1.2 * std::cos(-3.0), -1.2 * std::sin(-3.0), still_target_setpoint().z());
  wrap.plant.state.euler.z() = 3.0;
  double lowest = 3.0;
  while (wrap.time_s() < 6.0) {
    wrap.tick(with_target(across));
    lowest = std::min(lowest, wrap.plant.state.euler.z());
  }
  // THEN it turns the short way through pi (the unwrapped yaw only grows), not 6 rad back
  EXPECT_GE(lowest, 3.0 - 1e-3);
  EXPECT_NEAR(math::wrap_angle(wrap.plant.state.euler.z() + 3.0), 0.0, 0.02);
}

TEST(FollowController, TiltCommandsSaturateAtMaxTilt) {
  const ControllerConfig config = law_only();
  for (double sign : {1.0, -1.0}) {
    // GIVEN a setpoint 20 m ahead and 20 m to the left of the vehicle (then behind and right)
    FollowController controller(config, VehicleConfig{});
    Input in = with_target(TargetSample{});
    in.vehicle.position_m = still_target_setpoint() - sign * Vec3(20.0, 20.0, 0.0);
    // WHEN one step is taken
    const Output out = controller.step(in, kControlDt);
    // THEN pitch and roll sit exactly on +-max_tilt (positive pitch accelerates +x, positive
    // roll accelerates -y), and the saturation is reported for the tilt metric
    EXPECT_EQ(out.pitch_cmd_rad, sign * config.max_tilt_rad);
    EXPECT_EQ(out.roll_cmd_rad, -sign * config.max_tilt_rad);
    EXPECT_TRUE(out.tilt_saturated);
  }
  // GIVEN a small error THEN no saturation is reported
  FollowController controller(config, VehicleConfig{});
  Input in = with_target(TargetSample{});
  in.vehicle.position_m = still_target_setpoint() - Vec3(0.1, 0.0, 0.0);
  const Output out = controller.step(in, kControlDt);
  EXPECT_FALSE(out.tilt_saturated);
  EXPECT_GT(out.pitch_cmd_rad, 0.0);
}

// --- Closed loop: following ---------------------------------------------------------------------

struct FollowFigures {
  double max_abs_error_m = 0.0;  // max |distance - d_f| after the settling time
  double mean_error_m = 0.0;     // mean (distance - d_f)
  double rms_error_m = 0.0;
  double max_altitude_error_m = 0.0;  // max |z - z_target - h|
  double max_yaw_error_rad = 0.0;     // max |wrap(psi - psi_t)|
};

// Runs the loop for `duration_s` with the target given by `target_at(t)`, the vehicle starting at
// rest on the initial setpoint facing the target's heading; statistics from `settle_s` on.
FollowFigures run_follow(const std::function<TargetSample(double)>& target_at, bool feedforward,
                         double duration_s, double settle_s) {
  ControllerConfig config;
  config.velocity_feedforward = feedforward;
  ClosedLoop loop(config);
  const TargetSample start = target_at(0.0);
  loop.plant.state.position =
      start.position_m + Vec3(-config.follow_distance_m * std::cos(start.yaw_rad),
                              -config.follow_distance_m * std::sin(start.yaw_rad), config.height_m);
  loop.plant.state.euler.z() = start.yaw_rad;
  FollowFigures f;
  double sum = 0.0, sum_sq = 0.0;
  int n = 0;
  while (loop.time_s() < duration_s - 1e-9) {
    loop.tick(with_target(target_at(loop.time_s())));
    const TargetSample now = target_at(loop.time_s());  // target where the plant now is
    if (loop.time_s() < settle_s) continue;
    const double error =
        horizontal_distance(loop.plant.state.position, now.position_m) - config.follow_distance_m;
    sum += error;
    sum_sq += error * error;
    ++n;
    f.max_abs_error_m = std::max(f.max_abs_error_m, std::abs(error));
    f.max_altitude_error_m =
        std::max(f.max_altitude_error_m,
                 std::abs(loop.plant.state.position.z() - now.position_m.z() - config.height_m));
    f.max_yaw_error_rad = std::max(
        f.max_yaw_error_rad, std::abs(math::wrap_angle(loop.plant.state.euler.z() - now.yaw_rad)));
  }
  f.mean_error_m = sum / n;
  f.rms_error_m = std::sqrt(sum_sq / n);
  return f;
}

TargetSample walking_straight(double t) {
  TargetSample s;
  s.time_s = t;
  s.position_m = Vec3(1.0 * t, 0.0, 0.0);
  s.velocity_mps = Vec3(1.0, 0.0, 0.0);
  return s;
}

TEST(FollowController, KeepsFollowDistanceBehindStraightWalkWithFeedForward) {
  // GIVEN a target walking straight at 1.0 m/s from t = 0, the vehicle at rest behind it
  // WHEN the loop runs 20 s with the setpoint velocity fed forward
  const FollowFigures with_ff = run_follow(walking_straight, true, 20.0, 5.0);
  figure("line_ff_max_abs_error_m", with_ff.max_abs_error_m);
  // THEN after 5 s (twice the 2.5 s settling of a step) the distance stays within 5 cm of
  // 1.2 m: with v_d fed forward a constant-velocity setpoint leaves no steady error
  EXPECT_LT(with_ff.max_abs_error_m, 0.05);

  // WHEN the same run has no feed-forward
  const FollowFigures without_ff = run_follow(walking_straight, false, 20.0, 5.0);
  figure("line_no_ff_mean_lag_m", without_ff.mean_error_m);
  // THEN the vehicle trails: its damping -kd v must be balanced by kp e, so the steady lag is
  // kd v / kp = 5.0 * 1.0 / 6.25 = 0.8 m (within 5 cm), far beyond the feed-forward error
  const ControllerConfig config;
  EXPECT_NEAR(without_ff.mean_error_m, config.position_kd * 1.0 / config.position_kp, 0.05);
  EXPECT_GT(without_ff.mean_error_m, 10.0 * with_ff.max_abs_error_m);
}

TargetSample walking_sine(double t) {
  // x = v t, y = A sin(2 pi x / lambda); yaw along the tangent, yaw rate its time derivative.
  constexpr double kSpeed = 0.8, kAmplitude = 1.0, kWavelength = 8.0;
  const double k = 2.0 * math::kPi / kWavelength;
  const double x = kSpeed * t;
  const double slope = kAmplitude * k * std::cos(k * x);  // dy/dx
  TargetSample s;
  s.time_s = t;
  s.position_m = Vec3(x, kAmplitude * std::sin(k * x), 0.0);
  s.velocity_mps = Vec3(kSpeed, slope * kSpeed, 0.0);
  s.yaw_rad = std::atan(slope);
  s.yaw_rate_radps = -kAmplitude * k * k * kSpeed * std::sin(k * x) / (1.0 + slope * slope);
  return s;
}

TEST(FollowController, FollowsSineWalkWithinFiveCentimetresRms) {
  // GIVEN a target walking a sine (0.8 m/s along x, 1 m amplitude, 8 m wavelength) for 30 s,
  // three periods
  // WHEN the loop follows it with feed-forward
  const FollowFigures f = run_follow(walking_sine, true, 30.0, 5.0);
  figure("sine_rms_error_m", f.rms_error_m);
  figure("sine_max_abs_error_m", f.max_abs_error_m);
  figure("sine_max_altitude_error_m", f.max_altitude_error_m);
  figure("sine_max_yaw_error_rad", f.max_yaw_error_rad);
  // THEN after 5 s the RMS of (distance - 1.2 m) is under 5 cm: the setpoint's acceleration is
  // not fed forward, so a residual lag of about a_d / kp (0.4 m/s^2 / 6.25 = 6 cm at the peaks
  // of curvature) remains, and its RMS must stay at half the 10 cm the integration test allows
  EXPECT_LT(f.rms_error_m, 0.05);
  // AND the altitude stays within 5 cm of 1.5 m: tilt compensation holds the vertical thrust
  EXPECT_LT(f.max_altitude_error_m, 0.05);
  // AND the heading follows the target's within 0.05 rad: with its yaw rate fed forward only
  // the yaw acceleration is left to the PD (without it the lag would be kd r / kp, up to 0.3 rad)
  EXPECT_LT(f.max_yaw_error_rad, 0.05);
}

// --- Missing inputs and avoidance ---------------------------------------------------------------

TEST(FollowController, LatchesAndHoldsPositionWithoutTarget) {
  // GIVEN a vehicle flying at (3, -2, 2) at 1 m/s with yaw 0.3 rad, and no target from now on
  ClosedLoop loop;
  loop.plant.state.position = Vec3(3.0, -2.0, 2.0);
  loop.plant.state.velocity = Vec3(1.0, 0.5, 0.0);
  loop.plant.state.euler.z() = 0.3;
  const Input no_target;
  // WHEN the loop runs 10 s
  const Output first = loop.tick(no_target);
  Output out = first;
  bool setpoint_constant = true;
  while (loop.time_s() < 10.0) {
    out = loop.tick(no_target);
    setpoint_constant = setpoint_constant && out.setpoint_m == first.setpoint_m &&
                        out.yaw_cmd_rad == first.yaw_cmd_rad;
  }
  // THEN the setpoint is the position and yaw of the first tick without target, never updated
  // (a setpoint that followed the vehicle would let it drift away)
  EXPECT_EQ(first.setpoint_m, Vec3(3.0, -2.0, 2.0));
  EXPECT_DOUBLE_EQ(first.yaw_cmd_rad, 0.3);
  EXPECT_TRUE(setpoint_constant);
  // AND the vehicle, after braking from 1.1 m/s, is back on it within 2 cm and 0.01 rad
  const double hold_error = (loop.plant.state.position - first.setpoint_m).norm();
  figure("hold_error_after_10s_m", hold_error);
  EXPECT_LT(hold_error, 0.02);
  EXPECT_NEAR(math::wrap_angle(loop.plant.state.euler.z() - 0.3), 0.0, 0.01);

  // GIVEN a target again THEN the latch is released and the setpoint follows the target
  const Output following = loop.tick(with_target(TargetSample{}));
  EXPECT_EQ(following.setpoint_m, still_target_setpoint());
  // GIVEN the target lost again THEN a new latch is taken where the vehicle is now
  const Vec3 here = loop.plant.state.position;
  EXPECT_EQ(loop.tick(no_target).setpoint_m, here);
}

TEST(FollowController, HoldsAtLeastHalfAMetreUp) {
  // GIVEN a vehicle 0.2 m above ground (at take-off) with no target
  FollowController controller(law_only(), VehicleConfig{});
  Input in;
  in.vehicle.position_m = Vec3(-2.0, 0.5, 0.2);
  // WHEN one step is taken
  const Output out = controller.step(in, kControlDt);
  // THEN it holds x, y but at 0.5 m: a hold on the ground would keep it in ground contact
  EXPECT_EQ(out.setpoint_m, Vec3(-2.0, 0.5, kMinHoldAltitude));
  EXPECT_GT(out.collective_thrust_n, 1.0 * math::kGravity);
}

TEST(FollowController, AvoidanceForcePushesAndAttenuatesTracking) {
  const ControllerConfig config = law_only();  // tracking_attenuation k_w = 0.5
  const double g = math::kGravity;
  // Commanded heading-frame acceleration recovered from the tilt commands (tan(pitch) g is a_x).
  const auto accel_from_tilt = [g](const Output& out) {
    return Vec2(std::tan(out.pitch_cmd_rad) * g,
                -std::tan(out.roll_cmd_rad) * g / std::cos(out.pitch_cmd_rad));
  };

  // GIVEN the vehicle on its setpoint, yaw 0, avoidance w = 1 with a unit force toward +y world
  {
    FollowController controller(config, VehicleConfig{});
    Input in = with_target(TargetSample{});
    in.vehicle.position_m = still_target_setpoint();
    in.has_avoidance = true;
    in.avoidance.blend_weight = 1.0;
    in.avoidance.force = Vec2(0.0, 1.0);
    // WHEN one step is taken
    const Output out = controller.step(in, kControlDt);
    // THEN the vehicle is commanded to accelerate toward +y: negative roll (positive roll
    // accelerates -y), no pitch, by avoidance_accel_gain m/s^2
    EXPECT_LT(out.roll_cmd_rad, 0.0);
    EXPECT_NEAR(out.pitch_cmd_rad, 0.0, 1e-12);
    EXPECT_NEAR(accel_from_tilt(out).y(), config.avoidance_accel_gain, 1e-9);
    EXPECT_EQ(out.avoidance_weight, 1.0);
  }
  // GIVEN the same force with the vehicle (and target) facing +y world: the push is now along
  // the vehicle's heading, so it must come out as positive pitch (the force is a world vector)
  {
    FollowController controller(config, VehicleConfig{});
    TargetSample target;
    target.yaw_rad = math::kPi / 2;
    Input in = with_target(target);
    in.vehicle.position_m = Vec3(0.0, -config.follow_distance_m, config.height_m);
    in.vehicle.euler_rad.z() = math::kPi / 2;
    in.has_avoidance = true;
    in.avoidance.blend_weight = 1.0;
    in.avoidance.force = Vec2(0.0, 1.0);
    const Output out = controller.step(in, kControlDt);
    EXPECT_GT(out.pitch_cmd_rad, 0.0);
    EXPECT_NEAR(out.roll_cmd_rad, 0.0, 1e-12);
    EXPECT_NEAR(accel_from_tilt(out).x(), config.avoidance_accel_gain, 1e-9);
  }
  // GIVEN a 0.5 m tracking error along x and no avoidance force
  const auto tracking_accel = [&](bool has_avoidance, double weight) {
    FollowController controller(config, VehicleConfig{});
    Input in = with_target(TargetSample{});
    in.vehicle.position_m = still_target_setpoint() - Vec3(0.5, 0.0, 0.0);
    in.has_avoidance = has_avoidance;
    in.avoidance.blend_weight = weight;
    return accel_from_tilt(controller.step(in, kControlDt)).x();
  };
  // WHEN the blending weight is 1 THEN the tracking acceleration is halved, (1 - k_w w) = 0.5,
  // so the tracking goal yields to the avoidance (section 4.5)
  const double free = tracking_accel(false, 0.0);
  EXPECT_NEAR(free, config.position_kp * 0.5, 1e-9);
  EXPECT_NEAR(tracking_accel(true, 1.0), 0.5 * free, 1e-9);
  // AND with w = 0 avoidance changes nothing
  EXPECT_NEAR(tracking_accel(true, 0.0), free, 1e-12);
}

// --- Failsafe -----------------------------------------------------------------------------------

TEST(Failsafe, TargetLostPredictsThenHoldsThenLandsAndResumesSmoothly) {
  // GIVEN the vehicle following a target walking +x at 0.8 m/s for 8 s
  ControllerConfig config;  // target_timeout 0.25 s, predict 1 s, hold 5 s, land 0.4 m/s
  ClosedLoop loop(config);
  const auto walker = [](double t) {
    TargetSample s;
    s.position_m = Vec3(0.8 * t, 0.0, 0.0);
    s.velocity_mps = Vec3(0.8, 0.0, 0.0);
    s.time_s = t;
    return s;
  };
  while (loop.time_s() < 8.0) loop.tick(with_target(walker(loop.time_s())));
  // WHEN its samples stop (the target service died at t = 8 s) and the controller keeps the last
  const TargetSample last = walker(loop.time_s() - kControlDt);
  std::map<Stage, double> entered;
  Stage stage = Stage::kFollow;
  Vec3 hold_point = Vec3::Zero();  // the setpoint once the blend into hold is over
  std::vector<Vec3> held;          // the vehicle's positions while holding
  while (loop.time_s() < 8.0 + 9.0) {
    const Output out = loop.tick(with_target(last), /*fresh=*/false);
    if (out.stage != stage) {
      entered[out.stage] = loop.time_s() - kControlDt - last.time_s;  // age of the last sample
      stage = out.stage;
    }
    if (stage == Stage::kHold) {
      held.push_back(loop.plant.state.position);
      hold_point = out.setpoint_m;
    }
  }
  double worst_hold_m = 0.0;
  for (const Vec3& p : held) worst_hold_m = std::max(worst_hold_m, (p - hold_point).norm());
  // THEN predict begins once the sample is older than target_timeout, hold after T1 more, land
  // after T2 more (one tick of resolution)
  ASSERT_TRUE(entered.count(Stage::kPredict) && entered.count(Stage::kHold) &&
              entered.count(Stage::kLand));
  EXPECT_NEAR(entered[Stage::kPredict], config.target_timeout_s, kControlDt + 1e-9);
  EXPECT_NEAR(entered[Stage::kHold], config.target_timeout_s + config.predict_s, kControlDt + 1e-9);
  EXPECT_NEAR(entered[Stage::kLand], config.target_timeout_s + config.predict_s + config.hold_s,
              kControlDt + 1e-9);
  figure("failsafe_worst_distance_from_hold_point_m", worst_hold_m);
  // While holding it stays near its hold point: it enters hold at 0.8 m/s and the hold point is
  // where braking evenly over the 1 s blend stops it, 0.4 m on.
  EXPECT_LT(worst_hold_m, 0.5);
  // Landing: 2.75 s at 0.4 m/s from 1.5 m brings it down by about 1.1 m.
  EXPECT_LT(loop.plant.state.position.z(), 0.6);

  // GIVEN the target back (restarted) WHEN following resumes THEN the tilt command never steps:
  // at most 0.02 rad between ticks (2 rad/s; the attitude loop follows that easily)
  double largest_step = 0.0, previous_pitch = 0.0, previous_roll = 0.0;
  bool first = true;
  const double back = loop.time_s();
  while (loop.time_s() < back + 4.0) {
    const Output out = loop.tick(with_target(walker(loop.time_s() - 9.0)));
    if (!first) {
      largest_step = std::max({largest_step, std::abs(out.pitch_cmd_rad - previous_pitch),
                               std::abs(out.roll_cmd_rad - previous_roll)});
    }
    first = false;
    previous_pitch = out.pitch_cmd_rad;
    previous_roll = out.roll_cmd_rad;
    EXPECT_EQ(out.stage, Stage::kFollow);
  }
  figure("failsafe_resume_largest_tilt_step_rad", largest_step);
  EXPECT_LT(largest_step, 0.02);
}

TEST(Failsafe, BlindWhenAvoidanceIsLateOrItsBeamsAre) {
  // GIVEN a run with an avoidance service, the target fresh
  ControllerConfig config;
  FollowController controller(config, VehicleConfig{});
  Input in = with_target(TargetSample{});
  in.vehicle.time_s = 10.0;
  in.target.time_s = 9.99;
  in.avoidance_expected = true;
  in.has_avoidance = true;
  in.avoidance.time_s = 9.99;
  in.avoidance.force = Vec2(0.0, 1.0);
  // WHEN avoidance is fresh THEN it follows
  EXPECT_EQ(controller.step(in, kControlDt).stage, Stage::kFollow);
  // WHEN the avoidance command is older than sensing_timeout THEN blind_hold, and the stale
  // force is not applied (no roll from the +y push)
  in.vehicle.time_s = 10.0 + config.sensing_timeout_s + 0.05;
  in.target.time_s = in.vehicle.time_s - 0.01;
  const Output late = controller.step(in, kControlDt);
  EXPECT_EQ(late.stage, Stage::kBlindHold);
  EXPECT_EQ(late.avoidance_weight, 0.0);
  // WHEN the command is fresh but computed from stale beams (sensors dead) THEN blind too
  in.avoidance.time_s = in.vehicle.time_s - 0.01;
  in.avoidance.sensing_ok = false;
  EXPECT_EQ(controller.step(in, kControlDt).stage, Stage::kBlindHold);
  // AND without an avoidance service in the run nothing is blind
  in.avoidance_expected = false;
  in.has_avoidance = false;
  EXPECT_EQ(controller.step(in, kControlDt).stage, Stage::kFollow);
}

// --- Determinism --------------------------------------------------------------------------------

std::vector<Output> record_sine_run(ClosedLoop& loop, int ticks) {
  std::vector<Output> outputs;
  for (int k = 0; k < ticks; ++k)
    outputs.push_back(loop.tick(with_target(walking_sine(k * kControlDt))));
  return outputs;
}

void expect_identical(const std::vector<Output>& a, const std::vector<Output>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].thrust_n, b[k].thrust_n) << "tick " << k;
    ASSERT_EQ(a[k].torque_nm, b[k].torque_nm) << "tick " << k;
    ASSERT_EQ(a[k].collective_thrust_n, b[k].collective_thrust_n) << "tick " << k;
    ASSERT_EQ(a[k].setpoint_m, b[k].setpoint_m) << "tick " << k;
  }
}

TEST(FollowController, SameInputsGiveIdenticalOutputs) {
  // GIVEN two independent loops following the same sine target
  ClosedLoop first, second;
  // WHEN each runs 10 s
  const std::vector<Output> a = record_sine_run(first, 1000);
  const std::vector<Output> b = record_sine_run(second, 1000);
  // THEN every output is bit-identical: the step reads no clock and no global, which the
  // lockstep run relies on to give the same bytes for the same scenario
  expect_identical(a, b);

  // GIVEN a controller that has run, WHEN it is reset and fed the first run's inputs again
  FollowController controller(ControllerConfig{}, VehicleConfig{});
  std::vector<Input> inputs;
  ClosedLoop replay;
  for (int k = 0; k < 300; ++k) {
    Input in = with_target(walking_sine(k * kControlDt));
    in.vehicle = replay.plant.sample(k);
    inputs.push_back(in);
    replay.tick(in);
  }
  std::vector<Output> once, again;
  for (const Input& in : inputs) once.push_back(controller.step(in, kControlDt));
  controller.reset();
  for (const Input& in : inputs) again.push_back(controller.step(in, kControlDt));
  // THEN it answers exactly as a fresh one: reset forgets the integral
  expect_identical(once, again);
}

// --- controller::Step: the role's tick around the controller, as the node and uav_floor call it
// ---

TEST(ControllerStep, WithATrackerItFollowsTheTrackOnceInitialisedAndActsOnItsAge) {
  // GIVEN a run with a tracker (and no avoidance), the vehicle hovering at 1.5 m at t = 2 s
  Scenario s;
  s.services.executables["tracker"] = "uav_tracker";
  VehicleSample v;
  v.tick = 200;
  v.time_s = 2.0;
  v.position_m = math::Vec3(0.0, 0.0, 1.5);
  const TickInfo t{200, 2.0, 0.01, 0};
  TrackSample track;
  track.tick = 199;
  track.time_s = 1.99;
  track.position_m = math::Vec3(1.2, 0.0, 0.0);
  TargetSample person;
  person.tick = 199;
  person.time_s = 1.99;
  person.position_m = math::Vec3(1.2, 0.0, 0.0);
  // WHEN the track is not initialised yet THEN there is no target, whatever the person does
  StepInputs in;
  in.vehicle = v;
  in.track = track;
  in.target = person;
  EXPECT_EQ(Step(s, 0).step(in, t).control.stage, Stage::kWait);
  // WHEN it is, with a detection 0.1 s old THEN it follows it
  in.track->initialised = true;
  in.track->last_detection_s = 1.9;
  EXPECT_EQ(Step(s, 0).step(in, t).control.stage, Stage::kFollow);
  // WHEN its newest detection is older than controller.target_timeout_s THEN the failsafe acts
  // on that age, though the track's sample itself is fresh
  in.track->last_detection_s = 2.0 - s.controller.target_timeout_s - 0.05;
  EXPECT_EQ(Step(s, 0).step(in, t).control.stage, Stage::kPredict);
  // AND a run without a tracker follows the person and never reads a track
  Scenario untracked;
  StepInputs plain;
  plain.vehicle = v;
  plain.track = in.track;
  EXPECT_EQ(Step(untracked, 0).step(plain, t).control.stage, Stage::kWait);
  plain.target = person;
  const StepOutputs out = Step(untracked, 0).step(plain, t);
  EXPECT_EQ(out.control.stage, Stage::kFollow);
  EXPECT_EQ(out.tick, v.tick);
}

}  // namespace
}  // namespace uav::controller
