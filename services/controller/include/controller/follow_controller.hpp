// Cascaded follow controller and mixer (report sections 2.4, 2.6, 3.1-3.4, 4.5).
//
// Reads, once per control tick: the vehicle's 12-state (world position and velocity, ZYX Euler
// angles, body rates), the target's pose and velocity when there is one, and the avoidance
// command (world-frame force and blending weight w) when there is one.
// Writes: four rotor thrusts [N] and the intermediate quantities (setpoint, errors, collective
// thrust, attitude commands, torques) for the debug topic.
// Missing inputs:
//   - no target: holds the position where the vehicle was on the first tick without a target
//     (latched, at that altitude but never below kMinHoldAltitude) and the yaw it had then; the
//     latch is released as soon as a target is seen again.
//   - no avoidance: pure tracking, as if w = 0 and the force were zero.
//   - motors cut (vehicle.motors_cut): the law still runs, but the altitude integral is frozen
//     because the vehicle cannot respond and the integral would only wind up.
// The step is explicit (no clock, no globals): the same sequence of inputs and dt gives the same
// outputs bit for bit.
//
// The law, in SI units at our control rate (100 Hz by default); the report's gains act per
// simulation step of h = 50 ms, and its derivative terms are differences of consecutive steps, so a
// per-step difference gain k is a derivative gain k * h here. The report's values are kept beside
// ours in scenario.hpp (ControllerConfig) and mapped below.
//
// 1. Setpoint (section 2.6). With target position p_t, yaw psi_t, follow distance d_f, lateral
//    offset l and height h:
//      p_d = p_t - d_f (cos psi_t, sin psi_t, 0) + l (-sin psi_t, cos psi_t, 0) + (0, 0, h),
//      psi_d = psi_t.
//    Its velocity, used only with velocity_feedforward, is
//      v_d = v_t - psi_t_dot (d_f (-sin psi_t, cos psi_t, 0) + l (cos psi_t, sin psi_t, 0)).
//    PX4 and ArduPilot feed it forward. The report has no explicit feed-forward, although its
//    derivative term, a difference of the body-frame setpoint sp, does contain v_d.
//
// 2. Altitude (section 3.1), a PID with velocity feedback whose output is a specific thrust:
//      a_z = g + altitude_kp e_z + altitude_ki I + altitude_kv (v_z,d - v_z),
//      I = int(e_z + (altitude_kv / altitude_kp) (v_z,d - v_z)) dt, clamped to
//          +-altitude_integral_limit,
//    with e_z = z_d - z. The integrand adds the velocity error scaled by kv / kp to the report's
//    e_z (what a PX4-style integral of the velocity-loop error amounts to): the integral's zero
//    then cancels its own slow closed-loop pole, so a step settles without the overshoot and the
//    slow tail a plain int(e_z) leaves, while a constant thrust error is still integrated out;
//    at rest the two are the same. Report: thrust = 9.81 + 10 e + 0.2 cumul - 1.5 v_z, where
//    cumul is the sum of e over steps (no dt), so its integral gain is 0.2 / h = 4 1/s^3 in SI;
//    kp = 10 1/s^2 and kv = 1.5 1/s are already SI.
//    Newtons: collective = m a_z / max(cos phi cos theta, kMinTiltCosine) (tilt compensation:
//    the vertical component of the thrust stays m a_z while tilted), clamped to
//    [0, 4 max_motor_thrust].
//
// 3. Horizontal (section 3.3). The setpoint error and velocities are expressed in the heading
//    (yaw-only) frame of the vehicle, which plays the report's body-frame sp without the tilt:
//      a_track = position_kp e + position_kd (v_d - v)   (v_d = 0 without feed-forward),
//    and avoidance (sections 4.5, 4.6), when present, attenuates it and adds its force F (world
//    x, y, dimensionless, |F| <= ~1):
//      a = (1 - tracking_attenuation w) a_track + avoidance_accel_gain R_heading F.
//    The report scales the body-frame setpoint sp by (1 - k_w w), which scales both its terms;
//    we scale the whole tracking acceleration likewise. The report adds the force to its
//    reference motion; we add it as an acceleration so that a unit force is
//    avoidance_accel_gain m/s^2 of push, independent of the tracking gains.
//    Tilt setpoints, the exact inverse of the ZYX thrust direction for level flight (thrust
//    direction in the heading frame is (cos phi sin theta, -sin phi, cos phi cos theta)):
//      pitch_d = atan(a_x / g)                  (positive pitch accelerates +x),
//      roll_d  = -atan(a_y cos(pitch_d) / g)    (positive roll accelerates -y),
//    which for small angles is roll_d = -atan(a_y / g). Each is clamped to +-max_tilt_rad and
//    tilt_saturated is set when either is at its limit.
//    Report mapping: its position terms add directly to the motor correction alphaCorr (a
//    thrust fraction) whose attitude proportional gain is 0.25 per rad. The tilt each metre
//    of error stands for is 0.01 / 0.25 = 0.04 rad, i.e. 0.04 g = 0.39 1/s^2; its per-step
//    difference gain 0.5 (0.3 in scenario 4, 2.0 in scenario 1) is 0.5 / 0.25 * h = 0.1 rad per
//    m/s, i.e. 0.98 1/s (0.59, 3.9): a position loop of 0.6 rad/s, slow against a walking
//    target's turns, which is why ours are larger.
//
// 4. Attitude (section 3.4), PD on the Euler-angle error with rate damping:
//      roll_accel  = attitude_kp (phi_d - phi) - attitude_kd p,
//      pitch_accel = attitude_kp (theta_d - theta) - attitude_kd q,
//    torque_x = Jxx roll_accel, torque_y = Jyy pitch_accel. Euler-angle errors are used as
//    body-axis errors and p, q as the Euler rates: the small-angle approximation, fine within
//    max_tilt. The gyroscopic term w x J w is added to the torque (Euler's equation, section
//    2.3), so the PD sets the body angular acceleration itself. Report mapping: alphaCorr is a
//    thrust fraction; on our vehicle a unit of it is a roll acceleration of m g (L / sqrt 2) / Jxx
//    = 113 rad/s^2 per unit, so the report's 0.25 per rad is 28 1/s^2 and its derivative gain 1.5
//    per step (2.5, 2.0 in the tables) is 1.5 h * 113 = 8.5 1/s (14, 11).
//
// 5. Yaw (section 3.2), PD with the target's yaw rate as the rate reference when feed-forward is
//    on (zero otherwise; the report's difference of the relative yaw contains it too):
//      r_dot_d = yaw_kp wrap(psi_d - psi) + yaw_kd (psi_t_dot - r), clamped to +-max_yaw_accel,
//    torque_z = Jzz r_dot_d (+ the gyroscopic term; small angles: r is the yaw rate). Report
//    mapping: rotCorr is a thrust fraction, a unit of which on our vehicle is m g c / Jzz = 7.0
//    rad/s^2 (c = k_tau/k_f), so its 0.1 per rad is 0.70 1/s^2 and its derivative gain 2.0 per step
//    (1.0) is 2.0 h * 7.0 = 0.70 1/s (0.35).
//
// 6. Mixer (section 2.4): thrusts = A^-1 (collective, torque), with A the allocation matrix of
//    RotorGeometry (the one the dynamics applies), then the rotor limits; see Mixer.
//
// Beyond the report:
//  - Recovery, attitude first. A tilt (angle between body z and world z) above
//    max_tilt_rad + kRecoveryMarginRad (a controller started while the vehicle tumbles or falls,
//    or one that lost it) suspends the altitude and position laws until the tilt is back within
//    max_tilt_rad: the vehicle is levelled at its current yaw by a rotation-matrix attitude error,
//    valid at any attitude where the Euler-angle PD is not,
//      e_R = vee(R_d^T R - R^T R_d) / 2,  R_d = Rz(psi),  w_dot = -attitude_kp e_R - attitude_kd w,
//    with the collective m g cos(tilt) (none upside down: it would push the vehicle down), and
//    the altitude integral frozen. Then altitude and position resume from where the vehicle is,
//    through the usual blend (resume_s). Status reason "recovering attitude".
//  - Landing. The land stage descends at land_speed to vehicle.gear_height_m (the centre of mass
//    of a vehicle on its feet); once within kLandedM of it and slower than kLandedSpeedMps, the
//    motors idle (zero thrust) until the stage changes. Status reason "landed".
#pragma once

#include <Eigen/Core>
#include <deque>
#include <optional>

#include "uav/math.hpp"
#include "uav/rotors.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::controller {

// Lowest altitude [m] at which the vehicle holds position when it has no target: a latch taken
// on the ground would otherwise keep it sitting in ground contact.
constexpr double kMinHoldAltitude = 0.5;
// Floor of cos(phi) cos(theta) in the tilt compensation: past 60 degrees of combined tilt the
// compensation would double the thrust and push the vehicle up when it needs it least.
constexpr double kMinTiltCosine = 0.5;
// Recovery starts this far beyond max_tilt_rad and ends back within max_tilt_rad.
constexpr double kRecoveryMarginRad = 0.4;
// Landed: the centre of mass within this of vehicle.gear_height_m, slower than this.
constexpr double kLandedM = 0.03;
constexpr double kLandedSpeedMps = 0.2;

struct Input {
  VehicleSample vehicle;
  bool has_target = false;  // a target sample was ever received (target is the newest)
  TargetSample target;
  bool has_avoidance = false;  // an avoidance sample was ever received (avoidance is the newest)
  AvoidanceSample avoidance;
  bool avoidance_expected = false;  // the run has an avoidance service: without it we are blind
  // The target is a tracker's track (target/estimate): the measurement time of its newest accepted
  // detection. The failsafe then acts on the track's age (now - this), not on the sample's: a
  // track predicted on without detections is a target going stale. And the yaw points the
  // camera at the track, so that the person stays in view.
  std::optional<double> target_seen_s;
};

// The failsafe stage (ControllerConfig's failsafe block; published on control/status).
enum class Stage { kWait, kFollow, kPredict, kHold, kLand, kBlindHold };
const char* stage_name(Stage stage);

struct Output {
  MotorThrusts thrust_n = {0.0, 0.0, 0.0, 0.0};        // [N] per rotor, order of RotorGeometry
  math::Vec3 setpoint_m = math::Vec3::Zero();          // [m] world frame, p_d
  math::Vec2 error_heading_m = math::Vec2::Zero();     // [m] p_d - p, heading frame (x fwd, y left)
  math::Vec2 accel_heading_mps2 = math::Vec2::Zero();  // [m/s^2] commanded, heading frame
  double collective_thrust_n = 0.0;                    // [N] before the mixer's limits
  double roll_cmd_rad = 0.0;                           // [rad] phi_d
  double pitch_cmd_rad = 0.0;                          // [rad] theta_d
  double yaw_cmd_rad = 0.0;                            // [rad] psi_d
  math::Vec3 torque_nm = math::Vec3::Zero();           // [N m] body frame, commanded to the mixer
  bool tilt_saturated = false;                         // roll or pitch command at +-max_tilt_rad
  double avoidance_weight = 0.0;                       // [-] w used this tick (0 without avoidance)
  Stage stage = Stage::kWait;                          // failsafe stage of this tick
  const char* reason = "";                             // why the stage holds
};

// Rotor thrusts from collective thrust and body torques: the exact inverse of
// RotorGeometry::allocation, then the rotor limits [0, max_motor_thrust_n].
// When the command is outside what the rotors can give, the mixer gives up, in this order:
//   1. yaw torque: scaled down (towards zero) just enough to fit, because a yaw error only turns
//      the vehicle about its thrust axis, while roll/pitch errors tilt the thrust and move it;
//   2. collective thrust: shifted (with yaw now zero) just enough to fit the roll/pitch torque,
//      because a short thrust error costs a little altitude while a lost attitude costs the
//      vehicle;
//   3. roll/pitch torque: scaled down, direction kept, only when its rotor spread alone exceeds
//      [0, max_motor_thrust_n].
// Collective thrust is first clamped to [0, 4 max_motor_thrust_n].
class Mixer {
 public:
  explicit Mixer(const VehicleConfig& vehicle);

  MotorThrusts mix(double collective_n, const math::Vec3& torque_nm) const;

  // Forward map: (collective [N], torque_x, torque_y, torque_z [N m]) of the given thrusts.
  Eigen::Vector4d wrench(const MotorThrusts& thrust_n) const;

  double max_motor_thrust_n() const { return max_motor_thrust_n_; }

 private:
  Eigen::Matrix4d allocation_;
  Eigen::Matrix4d inverse_;
  double max_motor_thrust_n_;
};

class FollowController {
 public:
  FollowController(const ControllerConfig& config, const VehicleConfig& vehicle);

  // One control tick of dt_s seconds (the altitude integral advances only when dt_s > 0).
  Output step(const Input& in, double dt_s);

  // Forgets the altitude integral and the hold latch, as at construction.
  void reset();

 private:
  struct Hold {
    math::Vec3 position_m;
    double yaw_rad;
  };

  // The setpoint on the target's walked path (setpoint = trail): the point at straight distance
  // follow_distance behind the target, and the unit direction of the path there.
  struct TrailPoint {
    math::Vec2 position_m;
    math::Vec2 direction;
  };
  TrailPoint trail_point(const TargetSample& target);

  // The stage for this tick from the ages of the inputs (simulation time, so lockstep runs stay
  // deterministic and a dead service in a realtime run is seen by the age of its last sample).
  Stage choose_stage(const Input& in, const char** reason) const;

  // The recovery law (see the block at the top): out with torque, collective and thrusts set.
  Output recover(const VehicleSample& v, Output out) const;

  ControllerConfig config_;
  VehicleConfig vehicle_;
  Mixer mixer_;
  Stage stage_ = Stage::kWait;
  double stage_since_s_ = 0.0;                              // [s] when the current stage began
  math::Vec3 last_setpoint_ = math::Vec3::Zero();           // the previous tick's setpoint ...
  math::Vec3 last_setpoint_velocity_ = math::Vec3::Zero();  // ... and its velocity
  math::Vec3 blend_from_ = math::Vec3::Zero();  // setpoint and velocity at the stage change
  math::Vec3 blend_from_velocity_ = math::Vec3::Zero();
  bool started_ = false;
  std::deque<math::Vec2> trail_;    // target positions, oldest first, >= kTrailSpacing_m apart
  double altitude_integral_ = 0.0;  // [m s] I of the altitude law
  std::optional<Hold> hold_;        // latched when the target is lost
  bool recovering_ = false;         // levelling the vehicle before anything else
  bool landed_ = false;             // land stage on the ground: motors idle
};

}  // namespace uav::controller
