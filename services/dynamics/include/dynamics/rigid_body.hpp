// Rigid-body dynamics of the quadrotor: one free body (mass, principal inertia at the centre of
// mass) under gravity, the four rotor thrusts and the contact of the ground plane z = 0 (Simbody's
// smooth Hunt-Crossley sphere/half-space contact on the feet, the rotor hubs and the top of the
// body, with friction; stiff, so a fast step near the ground takes 0.5 ms substeps), integrated
// by a multibody engine that stays hidden behind a pimpl so that this header can be included by
// the DDS node without pulling in the engine's headers.
//
// Frames follow uav/math.hpp: world z up, body FLU, attitude published as ZYX Euler angles.
// Rotor positions and spin directions come from uav/rotors.hpp. Each rotor pushes T_i = k_f w_i^2
// along body +z at its position and reacts on the body with -spin_i * (k_tau / k_f) * T_i about
// body z. Beyond that ideal plant, each off by default: RotorPy's aerodynamics and motor lag,
// term for term (the parasitic drag, the rotor drag at each hub with its moment, the
// translational lift, the flapping moment, the lag on the rotor speeds: rigid_body.cpp and
// docs/ARCHITECTURE.md, "The plant"), and with vehicle.ground_effect each rotor's thrust scaled
// by Cheeseman and Bennett's factor at its hub's height (the reaction torque follows k_f w_i^2).
// Inputs (thrusts, wind, test wrench) are held constant over a step(), like a zero-order hold.
//
// config.integrator picks how a step() is integrated: kFast (default) takes
// config.physics_substeps fixed Runge-Kutta 4 steps on the engine's equations of motion;
// kReference restarts an error-controlled Runge-Kutta-Merson (accuracy 1e-8) on every step, about
// seven times the cost. At 100 Hz one fast step lands within ~1e-10 m and ~1e-9 rad of the
// reference's (tests/unit/dynamics_test.cpp replays a recorded flight). Both are deterministic:
// a step depends only on the state, the held inputs and dt.
#pragma once

#include <array>
#include <memory>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::dynamics {

class RigidBody {
 public:
  // Body at config.initial_position_m with yaw config.initial_yaw_rad, level, at rest, t = 0.
  // Throws std::invalid_argument for a non-positive mass, an inertia that no rigid body can have
  // (non-positive or violating the triangle inequality), a negative maximum thrust, a
  // non-finite initial pose or physics_substeps outside [1, 1000].
  explicit RigidBody(const VehicleConfig& config);
  ~RigidBody();
  // A moved-from body may only be destroyed or assigned to.
  RigidBody(RigidBody&&) noexcept;
  RigidBody& operator=(RigidBody&&) noexcept;
  RigidBody(const RigidBody&) = delete;
  RigidBody& operator=(const RigidBody&) = delete;

  // Thrust per rotor [N], each clamped to [0, max_motor_thrust_n] (a rotor cannot pull, and a
  // NaN or infinite command is treated as 0 so that a broken controller cannot poison the state).
  // Held until changed. Ignored after cut_motors().
  void set_motor_thrusts(const MotorThrusts& thrust_n);

  // With a motor lag: the rotors spin at these speeds [rad/s] now, on their way to the held
  // command (as after a long command of them). Throws std::logic_error without a lag (the speeds
  // are then the command's) and std::invalid_argument unless each is finite and >= 0.
  void set_rotor_speeds(const std::array<double, 4>& speed_radps);
  // The rotor speeds now [rad/s], in rotor order (uav/rotors.hpp).
  std::array<double, 4> rotor_speeds() const;

  // The rotors' and the air's force and moment about the centre of mass, body frame, at the
  // current state and inputs (gravity, the ground, the test wrench left out) [N], [N m].
  struct Wrench {
    math::Vec3 force_n;
    math::Vec3 moment_nm;
  };
  Wrench rotor_wrench_body() const;

  // An extra constant wrench on top of gravity and the rotors, for unit tests: a force in the
  // world frame applied at the centre of mass, and a torque in the body frame. Held until changed.
  void set_external_wrench_for_test(const math::Vec3& force_world_n,
                                    const math::Vec3& torque_body_nm);

  // The wind, world frame [m/s], held until changed: the drag acts on the velocity through the
  // air (the body's less the wind's), so without drag coefficients the wind does nothing. Throws
  // std::invalid_argument unless finite.
  void set_wind(const math::Vec3& wind_world_mps);

  // Overwrites position, world velocity, attitude (ZYX Euler) and body rates. The sample's time,
  // tick, Euler rates (derived from the body rates) and motors_cut flag are ignored. Throws
  // std::invalid_argument if any used value is not finite.
  void set_state(const VehicleSample& s);

  // Forces every thrust to zero until arm_motors(), as an ESC does when its signal stops;
  // state().motors_cut becomes true and set_motor_thrusts() is ignored meanwhile.
  void cut_motors();
  // Lets set_motor_thrusts() drive the rotors again (the thrusts stay zero until it is called).
  void arm_motors();

  // Height above the ground plane z = 0 of the lowest point of the vehicle's contact spheres
  // (four feet vehicle.gear_height_m below the centre of mass, the rotor hubs, the top of the
  // body) [m]; negative while it presses into the ground.
  double lowest_point_m() const;

  // Integrates from t to t + dt with the held inputs. Throws std::invalid_argument unless dt is
  // positive and finite, std::runtime_error if the integrator fails or the result is not finite
  // (the state is then unchanged).
  void step(double dt_s);

  // time_s, position, world velocity, ZYX Euler angles from the rotation matrix, body-frame
  // angular velocity and Euler rates W(eta) * body rates. tick is left at 0 for the caller.
  VehicleSample state() const;

  // Angular momentum about the centre of mass, expressed in the world frame [kg m^2/s].
  math::Vec3 angular_momentum_world() const;

  double time_s() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uav::dynamics
