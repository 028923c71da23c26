// A scenario: everything one run needs, loaded from YAML and validated against the parameter
// declarations in scenario.cpp (default, range, unit, meaning of every key). Plain structs only:
// the service libraries take these, never YAML or DDS types.
#pragma once

#include <any>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "uav/params.hpp"

namespace uav {

enum class TimeMode { kLockstep, kRealtime };

struct RunConfig {
  std::string name;          // scenario name (file stem unless run.name is given)
  double duration_s = 30.0;  // [s] simulated time of the run
  double rate_hz = 100.0;    // [Hz] tick rate of dynamics and every service
  TimeMode mode = TimeMode::kLockstep;
  double settle_s = 5.0;          // [s] metrics ignore the first settle_s seconds
  std::uint32_t vehicle_id = 1;   // [-] DDS key of the vehicle
  std::uint32_t seed = 5678;      // [-] seed for anything random in the run
  double step_timeout_s = 10.0;   // [s] lockstep: a tick not answered within this fails the run
  double ready_timeout_s = 30.0;  // [s] services must be matched within this
  std::uint32_t observers = 0;    // [-] observers the run waits for before tick 0
  bool composed = false;          // deploy/run.sh: every service of ours in one process
  bool csv = true;                // the recorder writes a CSV per topic (run.mcap always)
  double dt() const { return 1.0 / rate_hz; }
  std::int64_t ticks() const;  // number of integration steps
};

struct VehicleConfig {
  double mass_kg = 1.0;
  std::array<double, 3> inertia_kgm2 = {0.0123, 0.0123, 0.0224};  // Jxx, Jyy, Jzz, body frame
  double arm_length_m = 0.2;           // [m] centre to each rotor (X configuration)
  double thrust_coefficient = 1.0e-5;  // k_f [N/(rad/s)^2]: T_i = k_f w_i^2 (section 2.4)
  double torque_coefficient = 1.6e-7;  // k_tau [N m/(rad/s)^2]: reaction torque = k_tau w_i^2
  double max_motor_thrust_n = 6.0;     // [N] per rotor
  double radius_m = 0.35;              // [m] drone radius used for clearance (report table 5.1)
  std::array<double, 3> initial_position_m = {-2.0, 0.5, 0.2};  // [m] world frame
  double initial_yaw_rad = 0.0;                                 // [rad]
  double motor_timeout_s = 0.5;  // [s] realtime: no motor command for this long cuts the motors
  // Ground contact (the plane z = 0): four feet this far below the centre of mass, plus the four
  // rotor hubs. The vehicle rests on its feet at z = gear_height_m.
  double gear_height_m = 0.05;   // [m] centre of mass to the bottom of the feet
  double crash_speed_mps = 2.0;  // [m/s] a ground contact faster than this is a crash
  // A crash ends the flight: the motors cut for good and the body falls from where it touched,
  // its horizontal motion and rotation stopped (no recording shows it flying on inside what it
  // hit). false: it flies on through, as before (contacts told, nothing acts).
  bool crash_ends_flight = true;
  // Beyond the ideal plant: RotorPy's aerodynamics and motor model (spencerfolk/rotorpy,
  // rotorpy/vehicles/multirotor.py), term for term, each off at its default of 0, which leaves
  // the ideal plant bit for bit. v_b is the body-frame velocity through the air (the body's less
  // the wind's), v_i = v_b + omega x r_i the airspeed at rotor i's hub, w_i its speed [rad/s].
  // tau_m: the rotor speeds follow their command, dw_i/dt = (w_cmd,i - w_i) / tau_m, and each
  // rotor's thrust is k_f w_i^2 (its command T_cmd,i is w_cmd,i = sqrt(T_cmd,i / k_f)).
  double motor_time_constant_s = 0.0;  // [s] tau_m, rotor-speed lag
  // Parasitic drag at the centre of mass: -|v_b| diag(c_Dx, c_Dy, c_Dz) v_b (RotorPy's c_D).
  std::array<double, 3> drag_quadratic = {0, 0, 0};  // [N/(m/s)^2] c_Dx, c_Dy, c_Dz
  std::array<double, 3> drag_linear = {0, 0, 0};     // [N/(m/s)] -k v per body axis (not RotorPy)
  // Rotor drag (the H force) at each hub: -w_i diag(k_d, k_d, k_z) v_i, with its moment r_i x H_i.
  double rotor_drag_kd = 0.0;  // [N/(m/s)/(rad/s)] k_d, in the rotor plane
  double rotor_drag_kz = 0.0;  // [N/(m/s)/(rad/s)] k_z, along the rotor axis (induced inflow)
  // Translational lift: each rotor's thrust plus k_h (v_i,x^2 + v_i,y^2).
  double translational_lift_kh = 0.0;  // [N/(m/s)^2] k_h
  // Flapping moment at each hub: -k_flap w_i (v_i x e_z).
  double flapping_moment_kflap = 0.0;  // [N m/(m/s)/(rad/s)] k_flap
  // Whether any term through which the air acts on the body is set: without one the wind does
  // nothing.
  bool feels_air() const {
    for (int a = 0; a < 3; ++a) {
      if (drag_quadratic[a] != 0.0 || drag_linear[a] != 0.0) return true;
    }
    return rotor_drag_kd != 0.0 || rotor_drag_kz != 0.0 || translational_lift_kh != 0.0 ||
           flapping_moment_kflap != 0.0;
  }
  // Ground effect (Cheeseman and Bennett): each rotor's thrust times 1 / (1 - (R / 4 z)^2) at
  // height z of its hub, R = rotor_radius_m, with z floored at R / 2 (a factor of 4/3 at most).
  bool ground_effect = false;
  double rotor_radius_m = 0.0635;  // [m] propeller radius (a 5 inch propeller)
  // fast: fixed-step Runge-Kutta 4 on Simbody's equations of motion, physics_substeps per tick;
  // reference: Simbody's error-controlled Runge-Kutta-Merson (1e-8) restarted every tick, the
  // yardstick of fast (one-step difference ~1e-10 at 100 Hz) at about seven times the cost.
  // A real airframe's published figures (RotorPy's hummingbird_params.py, crazyflie_params.py):
  // applied before the section's other keys, which override any of them.
  enum class Preset { kNone, kHummingbird, kCrazyflie };
  Preset preset = Preset::kNone;
  // The preset's parameters over this config: mass, inertia, arm, k_f, k_tau, the rotor-speed
  // limit (as max_motor_thrust_n = k_f w_max^2), the parasitic and rotor drag, the translational
  // lift, the flapping moment, the motor lag and the rotor radius. kNone changes nothing.
  void apply_preset(Preset p);
  enum class Integrator { kFast, kReference };
  Integrator integrator = Integrator::kFast;
  std::uint32_t physics_substeps = 1;  // [-] fast: RK4 steps per tick
  // Reaction torque per newton of thrust [m]: k_tau / k_f.
  double torque_per_thrust_m() const { return torque_coefficient / thrust_coefficient; }
};

enum class TargetKind { kLine, kSine, kPlanner };

struct TargetConfig {
  double rate_hz = 0.0;  // [Hz] the service's tick rate; 0: run.rate_hz
  TargetKind kind = TargetKind::kSine;
  std::array<double, 2> start_m = {0.0, 0.0};  // [m] world frame
  double heading_rad = 0.0;                    // [rad] line/sine: direction of travel
  double speed_mps = 0.8;                      // [m/s] walking speed along the path
  double amplitude_m = 1.0;                    // [m] sine: lateral amplitude
  double wavelength_m = 8.0;                   // [m] sine: distance travelled per period
  double start_delay_s = 0.0;  // [s] the target stands still this long before walking
  // planner
  std::array<double, 2> goal_m = {10.0, 0.0};
  std::uint32_t seed = 5678;      // OMPL seed (report section 3.6)
  double radius_m = 0.3;          // [m] target's bounding radius checked against voxels
  double plan_time_s = 5.0;       // [s] RRT-Connect time limit
  double bezier_strength = 0.25;  // [-] quadratic Bezier corner strength (section 3.7)
  std::array<double, 4> bounds_m = {-5.0, 25.0, -10.0, 10.0};  // [m] xmin xmax ymin ymax
  double map_timeout_s = 30.0;                                 // [s] waiting for world/octomap
};

struct ControllerConfig {
  double rate_hz = 0.0;  // [Hz] the service's tick rate; 0: run.rate_hz
  // Gains are SI at the control rate; "report" is the value of the report's tables (section 5),
  // which acts per 50 ms simulation step, and its SI equivalent on our vehicle (mapping in
  // services/controller/include/controller/follow_controller.hpp).
  double follow_distance_m = 1.2;  // d_f (section 2.6); report 1.2 m
  double height_m = 1.5;           // h: height above the target's ground point; report 1.5 m
  double lateral_offset_m = 0.0;   // [m] to the target's left; report 0.0 m
  // heading: the report's setpoint, d_f behind the target along its heading (section 2.6);
  // trail: the point of the target's walked path at straight distance d_f behind it, so the
  // drone flies where the person walked (kept clear by the planner) instead of cutting corners.
  enum class Setpoint { kHeading, kTrail };
  Setpoint setpoint = Setpoint::kHeading;
  // Altitude PID with velocity feedback (section 3.1), output is specific thrust [m/s^2].
  // Closed-loop poles -3.75 +- 1.5j (damping 0.93) and -0.49; the last is cancelled by the
  // integral's zero (see the integrand in follow_controller.cpp), so a step leaves no slow tail,
  // while a thrust or mass error is integrated out with a 2 s time constant (kp / ki).
  double altitude_kp = 16.0;  // [1/s^2]; report 10.0 (already SI)
  double altitude_ki = 8.0;   // [1/s^3]; report 0.2 per step on a sum of e = 4 1/s^3
  double altitude_kv = 8.0;   // [1/s] damping on vertical velocity; report -1.5 (1.5 1/s)
  // [m s] clamp of the integral: ki times it is 3.2 m/s^2, a third of the hover thrust, enough
  // for any plausible mass error and small enough that a wound-up integral cannot fling the
  // vehicle.
  double altitude_integral_limit = 0.4;
  // Horizontal position loop (section 3.3): desired acceleration from the heading-frame error.
  // Critically damped at 2.5 rad/s, a sixth of the attitude loop's bandwidth; a 1 m error asks
  // for 0.57 rad of tilt, just inside max_tilt_rad.
  double position_kp = 6.25;         // [1/s^2]; report 0.01 (0.001 in scenario 2) = 0.39 1/s^2
  double position_kd = 5.0;          // [1/s]; report 0.5 per step (0.3, 2.0) = 0.98 1/s (0.59, 3.9)
  bool velocity_feedforward = true;  // feed the setpoint's velocity forward (PX4/ArduPilot do)
  double max_tilt_rad = 0.6;         // roll/pitch saturation; report 0.6 rad
  // Attitude PD inner loop (section 3.4), output is angular acceleration [rad/s^2]. Natural
  // frequency 14 rad/s, damping 0.85; with one tick of latency at 100 Hz the loop keeps 50
  // degrees of phase margin and 12 dB of gain margin.
  double attitude_kp = 200.0;  // [1/s^2]; report 0.25 per rad = 28 1/s^2
  double attitude_kd = 24.0;   // [1/s]; report 1.5 per step (2.5, 2.0) = 8.5 1/s (14, 11)
  // Yaw PD (section 3.2), critically damped at 3 rad/s.
  double yaw_kp = 9.0;  // [1/s^2]; report 0.1 (0.01 in scenario 1) = 0.70 1/s^2
  double yaw_kd = 6.0;  // [1/s]; report 2.0 per step (1.0) = 0.70 1/s (0.35)
  // [rad/s^2] at 4 rad/s^2 the yaw torque takes 1.4 N of each rotor's 2.45 N hover thrust,
  // leaving room for roll and pitch (the mixer gives up yaw first anyway).
  double max_yaw_accel = 4.0;
  // Avoidance coupling (section 4.5): tracking scaled by (1 - k_w w), force added.
  double tracking_attenuation = 0.5;  // k_w; report 0.5
  double avoidance_accel_gain = 3.0;  // [m/s^2] per unit of avoidance force (|F| <= 1: 17 deg)
  // Staged failsafe (every stage and time a parameter). Target lost (no sample newer than
  // target_timeout): follow its predicted motion for predict_s, then hold position, then after
  // hold_s land at land_speed. Sensing or avoidance lost (their newest sample older than
  // sensing_timeout, or the beams behind it stale): stop approaching and hold position.
  // Every change of stage blends setpoint and its velocity over resume_s (no step in tilt).
  double target_timeout_s = 0.25;   // [s]
  double predict_s = 1.0;           // [s] T1
  double hold_s = 5.0;              // [s] T2
  double land_speed_mps = 0.4;      // [m/s]
  double sensing_timeout_s = 0.25;  // [s]
  double resume_s = 1.0;            // [s]
};

struct SensorsConfig {
  double rate_hz = 0.0;         // [Hz] the service's tick rate; 0: run.rate_hz
  double range_m = 1.5;         // d0: beam range and field influence radius
  double self_radius_m = 0.35;  // [m] voxels closer than this to the centre are the vehicle
  double noise_range_sigma_m = 0.0;
  double noise_dropout = 0.0;  // [-] probability a beam reports nothing
  // Time-of-flight model (VL53L1X class): the probability of a signal fail grows with the square
  // of the range, noise_dropout at the full range (a weaker return); a reading whose noise draw
  // exceeds 3 sigma is flagged sigma fail; either reports no hit, with its status.
  bool tof = false;
  // A beam's field of view (a VL53L1X sees a 27 degree cone, 0.47 rad): beam_rays rays spread
  // evenly across beam_fov_rad in the horizontal plane, the beam's range the nearest of them
  // (along its axis). 0: one ray, the report's beam.
  double beam_fov_rad = 0.0;
  std::uint32_t beam_rays = 5;
  std::uint32_t noise_seed = 1;
  // Navigation sensors (report 6.2), each off unless enabled; every sample carries its
  // measurement time. IMU: every sensors tick, the mean specific force and body rate over the
  // tick (a delta-velocity, delta-angle IMU) with white noise and a bias random walk (PX4's
  // ADIS16448 defaults).
  bool imu = false;
  double imu_gyro_noise_density = 3.39e-4;  // [rad/s/sqrt(Hz)]
  double imu_gyro_random_walk = 3.88e-5;    // [rad/s^2/sqrt(Hz)]
  double imu_gyro_bias_sigma = 1.0e-3;      // [rad/s] turn-on bias, per axis
  double imu_accel_noise_density = 4.0e-3;  // [m/s^2/sqrt(Hz)]
  double imu_accel_random_walk = 6.0e-3;    // [m/s^3/sqrt(Hz)]
  double imu_accel_bias_sigma = 0.05;       // [m/s^2] turn-on bias, per axis
  // Position fix (GNSS- or motion-capture-like): at position_rate_hz (0: none) with Gaussian
  // noise per world axis, measured position_latency_s before the tick that delivers it.
  double position_rate_hz = 0.0;
  std::array<double, 3> position_sigma_m = {0.03, 0.03, 0.05};
  double position_latency_s = 0.0;
  // Altimeter: the height of the centre of mass above the ground plane, at altimeter_rate_hz
  // (0: none), with Gaussian noise.
  double altimeter_rate_hz = 0.0;
  double altimeter_sigma_m = 0.02;
  bool navigation() const { return imu || position_rate_hz > 0.0 || altimeter_rate_hz > 0.0; }
};

// Wind (report 6.2), a world input the dynamics draws and publishes on world/wind: a constant
// mean plus Dryden turbulence (MIL-F-8785C forms: longitudinal first order, lateral and vertical
// second order), seeded. Off while the mean is zero and gust_sigma_mps is 0.
struct WindConfig {
  std::array<double, 3> mean_mps = {0.0, 0.0, 0.0};  // [m/s] world frame
  double gust_sigma_mps = 0.0;                       // [m/s] turbulence intensity per axis
  // [m] Dryden length scales: longitudinal and lateral (L_u = L_v), vertical (L_w); the
  // low-altitude values at 1.5 m are about 11.6 m and 1.5 m.
  double length_horizontal_m = 11.6;
  double length_vertical_m = 1.5;
  std::uint32_t seed = 1;
  bool enabled() const {
    return gust_sigma_mps > 0.0 || mean_mps[0] != 0.0 || mean_mps[1] != 0.0 || mean_mps[2] != 0.0;
  }
};

// The estimator (role estimator): an error-state EKF over IMU, position fix and altimeter. Its
// process and measurement noises are the sensors section's declared ones.
struct EstimatorConfig {
  double rate_hz = 0.0;  // [Hz] must equal the sensors' rate (one IMU sample per step)
  // Initial uncertainty (1 sigma) and the error of the initial guess (the vehicle's declared
  // start pose plus this), to test convergence.
  double initial_position_sigma_m = 0.5;
  double initial_velocity_sigma_mps = 0.2;
  double initial_attitude_sigma_rad = 0.05;
  std::array<double, 3> initial_position_error_m = {0.0, 0.0, 0.0};
  // Chi-square gates on the normalised innovation: a fix or altimeter sample beyond is rejected.
  double position_gate = 16.27;   // 3 degrees of freedom, 99.9 %
  double altimeter_gate = 10.83;  // 1 degree of freedom, 99.9 %
  double history_s = 0.5;         // [s] how far back a delayed measurement can be fused
};

struct AvoidanceConfig {
  double rate_hz = 0.0;  // [Hz] the service's tick rate; 0: run.rate_hz
  // How the beam hits make the raw force: the closest hit alone (the report's "best obstacle",
  // section 4.6) or the sum over every hit.
  enum class Combine { kClosest, kSum };
  bool enabled = true;
  Combine combine = Combine::kClosest;
  double repulsive_gain = 0.8;  // k_rep
  double vortex_gain = 0.4;     // k_vor
  double influence_m = 1.5;     // d0
  double drone_radius_m = 0.35;
  // true: sigma(d)^3 on the surface clearance, floored at d_min (section 4.3, the heuristic);
  // false: the classical law of section 4.1, (1/d - 1/d0) / d^2 on the centre distance, which
  // grows without bound near an obstacle (scenario 2, no heuristics).
  bool shaping = true;
  double min_distance_m = 0.25;  // d_min, distance shaping lower bound
  bool smoothing = true;
  double smoothing_factor = 0.2;  // alpha
  bool saturation = true;
  double max_force = 1.0;
  bool damping = true;
  double damping_gain = 0.7;
  bool blending = true;
  double d_on = 0.6;    // [m]
  double d_off = 1.2;   // [m]
  double d_soft = 0.4;  // [m]
  bool hysteresis = true;
  // Moving obstacles (report 6.2: "account for the velocity vector of moving obstacles"): a hit
  // on an obstacle moving faster than moving_min_speed_mps turns the vortex to pass behind it,
  // and one approaching is felt as if moving_lookahead_s nearer (avoidance/vortex_field.hpp).
  bool moving_obstacles = false;
  double moving_lookahead_s = 0.6;    // [s]
  double moving_min_speed_mps = 0.2;  // [m/s]
  // Doorways and corridors (report 6.2: "an adaptive influence radius d0"): with hits on
  // opposite sides, d0 shrinks to the centred clearance plus adaptive_margin_m and the vortex,
  // which cannot take the vehicle round a wall it is between, is left out.
  bool adaptive_influence = false;
  double adaptive_margin_m = 0.15;  // [m]
};

struct Obstacle {
  enum class Kind { kBox, kCylinder, kWall } kind = Kind::kBox;
  std::array<double, 3> center_m = {0, 0, 0};  // box: centre, world frame
  std::array<double, 2> base_m = {0, 0};       // cylinder: base centre x, y on the ground
  std::array<double, 3> size_m = {1, 1, 1};    // box: edge lengths
  double radius_m = 0.3;                       // cylinder
  double height_m = 3.0;                       // cylinder / wall
  double yaw_rad = 0.0;                        // box / wall
  std::array<double, 2> from_m = {0, 0};       // wall: segment start
  std::array<double, 2> to_m = {1, 0};         // wall: segment end
  double thickness_m = 0.2;                    // wall
};

// The detector (role detector, report 6.2: "an onboard computer vision module"): a camera on
// the vehicle that sees the person, publishing detections only, never the truth.
struct DetectorConfig {
  double rate_hz = 20.0;                // [Hz] frames; run.rate_hz must be a multiple
  double fov_horizontal_rad = 1.2;      // [rad] full angle
  double fov_vertical_rad = 0.9;        // [rad] full angle
  double camera_pitch_rad = 0.5;        // [rad] optical axis below the body x axis
  double range_m = 12.0;                // [m] nothing farther is seen
  double latency_s = 0.05;              // [s] a frame shows the world this long before it arrives
  double bearing_sigma_rad = 0.01;      // [rad] per bearing angle
  double range_sigma_per_m = 0.03;      // [-] range noise sigma per metre of range
  double detection_probability = 0.98;  // [-] at zero range
  double detection_probability_far = 0.6;  // [-] at range_m (linear between)
  double false_detections = 0.05;          // [-] expected false detections per frame (Poisson)
  double target_height_m = 1.0;            // [m] the point of the person it sees (the chest)
  std::uint32_t seed = 1;
};

// The tracker (role tracker): a constant-velocity Kalman filter from detections to
// target/estimate, the controller's target when the run has one.
struct TrackerConfig {
  double rate_hz = 0.0;             // [Hz] 0: run.rate_hz
  double acceleration_psd = 0.5;    // [m^2/s^3] white acceleration of the person (CV model)
  double gate = 13.82;              // chi-square, 2 dof, 99.9 %: a detection beyond is rejected
  double lost_timeout_s = 1.0;      // [s] no detection for this long: the track is lost
  double reacquire_radius_m = 3.0;  // [m] lost: a detection this near the prediction restarts it
  double initial_velocity_sigma_mps = 1.0;
};

// A walker (report 6.2's moving obstacles): a person-sized cylinder walking a path at a constant
// speed, seeded or given; its place is a function of the time alone (uav/walkers.hpp), so every
// service computes the same walkers from the scenario.
struct Walker {
  double radius_m = 0.3;
  double height_m = 1.8;
  double speed_mps = 1.0;
  // loop: back to the first waypoint and on; back_and_forth: turns at each end; random: a walk
  // between points drawn (seed) in bounds, the waypoints then give only its start.
  enum class Mode { kLoop, kBackAndForth, kRandom } mode = Mode::kBackAndForth;
  std::vector<std::array<double, 2>> waypoints_m;  // [m] world x, y; at least one
  double start_s = 0.0;                            // [s] it stands at its first waypoint until then
  std::uint32_t seed = 1;
  std::array<double, 4> bounds_m = {-5.0, 25.0, -10.0, 10.0};  // random: xmin xmax ymin ymax
};

struct WorldConfig {
  double resolution_m = 0.05;
  std::vector<Obstacle> obstacles;
  std::vector<Walker> walkers;
  std::string map_file;  // an existing .bt/.ot file instead of primitives (empty: none)
  // [-] the most voxels the obstacles may rasterise (their bounding boxes' count, checked before
  // any service builds the map): each takes about 50 bytes until the map is pruned, in each
  // service that builds it.
  std::uint32_t max_voxels = 20000000;
  bool empty() const { return obstacles.empty() && map_file.empty(); }
};

// One vehicle of the run (the vehicles: list; a scenario without one has a single vehicle, from
// vehicle: and run.vehicle_id). Every vehicle shares the vehicle: section's airframe; each has its
// own start and follows a person of Scenario::people, at its formation offset.
struct VehicleSpec {
  std::uint32_t id = 1;                                         // [-] its DDS key (vehicle_id)
  std::array<double, 3> initial_position_m = {-2.0, 0.5, 0.2};  // [m] world frame
  double initial_yaw_rad = 0.0;                                 // [rad]
  std::size_t person = 0;  // whom it follows: an index of Scenario::people
  // [m] behind, left, up: added to its follow point (controller.follow_distance_m,
  // lateral_offset_m, height_m) in the person's heading frame.
  std::array<double, 3> formation_m = {0.0, 0.0, 0.0};
};

// Role -> executable (a name under build/bin, or a path).
struct ServicesConfig {
  std::map<std::string, std::string> executables;
  bool has(const std::string& role) const { return executables.count(role) != 0; }
};

struct Scenario {
  std::string file;
  // The built-in roles' sections stay typed members: other roles' steps, the cross-checks and the
  // per-vehicle views below read them. Their declarations (Schema) are their roles'
  // (services/ROLE/src/role.cpp, uav/roles.hpp).
  RunConfig run;
  VehicleConfig vehicle;
  TargetConfig target;
  ControllerConfig controller;
  SensorsConfig sensors;
  AvoidanceConfig avoidance;
  WindConfig wind;
  EstimatorConfig estimator;
  DetectorConfig detector;
  TrackerConfig tracker;
  WorldConfig world;
  ServicesConfig services;
  // The vehicles: list; empty: one vehicle, from vehicle: and run.vehicle_id. vehicles[0] has
  // run.vehicle_id, the id of the run's world topics (sim/clock, world/octomap, ...).
  std::vector<VehicleSpec> vehicles;
  // The people vehicles follow beyond the first, which is the target: section (VehicleSpec::person
  // 0; person p > 0 is more_people[p - 1]).
  std::vector<TargetConfig> more_people;

  std::size_t vehicle_count() const { return vehicles.empty() ? 1 : vehicles.size(); }
  // Whether some service of the run writes `topic` (a row of the topic table): a role of
  // services: declares it (uav/roles.hpp), and its own switch is on (world/wind: the wind;
  // sensors/imu, sensors/position, sensors/altimeter: the sensors' imu and rates);
  // sim/ack/observer with observers only; sim/hello always.
  bool writes_topic(std::string_view topic) const;
  std::size_t people_count() const { return 1 + more_people.size(); }
  // Vehicle i (a scenario without vehicles: has vehicle 0 only, from vehicle: and run).
  VehicleSpec vehicle_spec(std::size_t i) const;
  // The index of the vehicle whose id is `id`; throws ParamError when the run has none.
  std::size_t vehicle_index(std::uint32_t id) const;
  // The vehicle: section with vehicle i's start.
  VehicleConfig vehicle_of(std::size_t i) const;
  // The controller: section with vehicle i's formation offset added to its follow point.
  ControllerConfig controller_of(std::size_t i) const;
  // The sensors: and detector: sections with vehicle i's own draws: the section's seed plus i
  // (vehicle 0's are a single-vehicle run's).
  SensorsConfig sensors_of(std::size_t i) const;
  DetectorConfig detector_of(std::size_t i) const;
  // Person p, and the person vehicle i follows.
  const TargetConfig& person(std::size_t p) const {
    return p == 0 ? target : more_people.at(p - 1);
  }
  const TargetConfig& target_of(std::size_t i) const { return person(vehicle_spec(i).person); }

  // The settings of a role section uav_core does not know (its role declares T and the Schema,
  // uav/roles.hpp), kept type-erased: the stored T, made with its defaults on first use.
  template <typename T>
  T& config(const std::string& section) {
    std::any& a = sections_[section];
    if (!a.has_value()) a = T{};
    return std::any_cast<T&>(a);
  }
  // ... read only: the defaults when the section was never loaded.
  template <typename T>
  const T& config(const std::string& section) const {
    static const T defaults{};
    const auto it = sections_.find(section);
    return it == sections_.end() ? defaults : std::any_cast<const T&>(it->second);
  }

  // The tick rate of a role [Hz] (run.rate_hz unless its section sets rate_hz), and its period
  // in ticks: it steps at the ticks that are multiples of it.
  double rate_hz(const std::string& role) const;
  std::uint32_t period_ticks(const std::string& role) const;

  // The scenario as resolved (every declared key of every section, defaults included, and the
  // lists: world.obstacles, world.walkers, services, vehicles with their people), typed, for
  // `uav_scenario resolve` and the tools that read it as JSON. Keys as in the file.
  void emit(ValueSink& sink) const;

  // What is valid but likely not meant, one sentence each naming the file and the keys: wind on
  // a vehicle the air cannot act on (no drag, rotor drag, lift or flapping term).
  std::vector<std::string> warnings() const;

  // Loads and validates; throws ParamError naming the file, key, value and allowed range.
  static Scenario load(const std::string& path);
  static Scenario parse(const std::string& yaml_text, const std::string& file_label);

 private:
  static Scenario parse_checked(const std::string& yaml_text, const std::string& file_label);
  std::map<std::string, std::any> sections_;  // config<T>(): the sections of other roles
};

// The declaration of a person (the target section, a vehicle's own target: and the resolved
// people), bound to `c`; errors name `section`.
Schema person_schema(TargetConfig& c, const std::string& section);

// Prints every declared parameter (key, default, range, unit, meaning) for --help output.
std::string describe_parameters();

}  // namespace uav
