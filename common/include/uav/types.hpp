// Plain samples the service libraries exchange with their nodes (never DDS types in a library):
// one struct per topic between the roles, so a role's step
// (services/<role>/include/<role>/step.hpp) returns what the next role's step takes, alike in its
// DDS node, the composed process and uav_floor. The nodes convert them to and from the IDL messages
// (uav/convert.hpp and node.cpp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "uav/beams.hpp"
#include "uav/math.hpp"

namespace uav {

struct VehicleSample {
  std::int64_t tick = 0;
  double time_s = 0.0;                                // [s]
  math::Vec3 position_m = math::Vec3::Zero();         // world frame
  math::Vec3 velocity_mps = math::Vec3::Zero();       // world frame
  math::Vec3 euler_rad = math::Vec3::Zero();          // ZYX roll, pitch, yaw
  math::Vec3 body_rates_radps = math::Vec3::Zero();   // p, q, r
  math::Vec3 euler_rates_radps = math::Vec3::Zero();  // W(eta) * (p, q, r)
  bool motors_cut = false;
  std::int64_t command_tick = -1;  // the motor command the rotors hold (-1: none yet)
};

struct TargetSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  math::Vec3 position_m = math::Vec3::Zero();    // world frame, z = ground
  math::Vec3 velocity_mps = math::Vec3::Zero();  // world frame
  double yaw_rad = 0.0;                          // heading
  double yaw_rate_radps = 0.0;
  double path_length_m = 0.0;  // arc length walked
  bool finished = false;
};

struct AvoidanceSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  math::Vec2 force = math::Vec2::Zero();  // total avoidance term, world x, y
  math::Vec2 repulsive = math::Vec2::Zero();
  math::Vec2 vortex = math::Vec2::Zero();
  double blend_weight = 0.0;  // w in [0, 1]
  bool avoid_mode = false;
  bool obstacle_found = false;
  double closest_distance_m = -1.0;  // -1: nothing sensed
  bool sensing_ok = true;            // false: computed from stale beams
};

using MotorThrusts = std::array<double, 4>;  // [N] per rotor

// The tick a role's step runs for: in a DDS node the stamp of its first kCurrent input
// (service::TickInfo is this), in uav_floor the same.
struct TickInfo {
  std::int64_t tick = 0;
  double time_s = 0.0;  // [s] simulation time of the tick
  double dt_s = 0.0;    // [s] the role's step: its period in ticks over run.rate_hz
  // The vehicle this step is for: its index in the run (Scenario::vehicle_spec). A role serves
  // every vehicle of the run, stepping once per vehicle per tick, in order (vehicle 0 first).
  std::size_t vehicle = 0;
};

// sensors/proximity: the ranger's verdict on a beam (VL53L1X-like range status codes).
enum class BeamStatus : std::uint8_t {
  kValid = 0,       // a hit, range_m valid
  kSigmaFail = 1,   // tof: the noise draw beyond 3 sigma, no hit reported
  kSignalFail = 2,  // dropped out (tof: probability growing with range^2), no hit reported
  kOutOfRange = 4,  // nothing within range_m
};

struct BeamSample {
  bool hit = false;
  BeamStatus status = BeamStatus::kOutOfRange;
  double range_m = 0.0;                              // [m] from origin; range_max when no hit
  math::Vec3 origin_m = math::Vec3::Zero();          // world frame, the vehicle centre
  math::Vec3 direction = math::Vec3::UnitX();        // world frame, unit
  math::Vec3 hit_point_m = math::Vec3::Zero();       // origin + range * direction
  math::Vec2 hit_velocity_mps = math::Vec2::Zero();  // of what it hit: a walker's; 0 static
};

// sensors/proximity: the eight beams of a tick, in the order of uav/beams.hpp.
struct ProximitySample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  double range_max_m = 0.0;  // [m]
  std::array<BeamSample, kBeamCount> beams;
};

// sensors/imu: the mean specific force and body rate over the sensors step.
struct ImuSample {
  std::int64_t tick = 0;
  double time_s = 0.0;                         // [s] end of the interval
  double dt_s = 0.0;                           // [s] its length (0 at the first step)
  math::Vec3 accel_mps2 = math::Vec3::Zero();  // body frame
  math::Vec3 gyro_radps = math::Vec3::Zero();  // body frame
};

// sensors/position: a delayed position fix.
struct PositionFixSample {
  std::int64_t tick = 0;            // the step that delivers it
  double time_s = 0.0;              // [s] of that step
  double measurement_time_s = 0.0;  // [s] of the state it measured
  math::Vec3 position_m = math::Vec3::Zero();
  math::Vec3 sigma_m = math::Vec3::Zero();  // the declared noise, per world axis
};

// sensors/altimeter: the height above the ground plane.
struct AltimeterSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  double measurement_time_s = 0.0;  // [s]
  double height_m = 0.0;
  double sigma_m = 0.0;
};

// vehicle/estimate: the estimator's pose, velocity, biases and covariance.
struct EstimateSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  math::Vec3 position_m = math::Vec3::Zero();         // world frame
  math::Vec3 velocity_mps = math::Vec3::Zero();       // world frame
  math::Vec3 euler_rad = math::Vec3::Zero();          // ZYX roll, pitch, yaw
  math::Vec3 body_rates_radps = math::Vec3::Zero();   // p, q, r
  math::Vec3 euler_rates_radps = math::Vec3::Zero();  // W(eta) * (p, q, r)
  math::Vec3 accel_bias_mps2 = math::Vec3::Zero();
  math::Vec3 gyro_bias_radps = math::Vec3::Zero();
  std::array<double, 81> covariance{};  // 9 x 9 row-major: position, velocity, attitude error
  std::uint32_t fixes_accepted = 0, fixes_rejected = 0;
  double fix_nis = 0.0;  // normalised innovation squared of the newest fix
};

// The estimate as the vehicle the controller, avoidance and tracker fly on: motors_cut false and
// no command tick (the estimator knows neither).
inline VehicleSample pose_of(const EstimateSample& e) {
  VehicleSample v;
  v.tick = e.tick;
  v.time_s = e.time_s;
  v.position_m = e.position_m;
  v.velocity_mps = e.velocity_mps;
  v.euler_rad = e.euler_rad;
  v.body_rates_radps = e.body_rates_radps;
  v.euler_rates_radps = e.euler_rates_radps;
  return v;
}

// sensors/detections: one detection of a frame, body frame.
struct DetectionSample {
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
  double range_m = 0.0;
  double sigma_bearing_rad = 0.0;
  double sigma_range_m = 0.0;
};

// sensors/detections: a frame of the detector (it may see nothing).
struct DetectionsSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  double measurement_time_s = 0.0;  // [s] of the world it shows
  std::vector<DetectionSample> detections;
};

// target/estimate: the tracker's person.
struct TrackSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  bool initialised = false;
  bool lost = true;
  double last_detection_s = 0.0;                 // [s] measurement time of the newest accepted one
  math::Vec3 position_m = math::Vec3::Zero();    // world frame, z = 0
  math::Vec3 velocity_mps = math::Vec3::Zero();  // world frame, z = 0
  double yaw_rad = 0.0;                          // heading of the walk
  std::array<double, 16> covariance{};           // 4 x 4 row-major: x, y, vx, vy
  std::uint32_t accepted = 0, rejected = 0;
};

// The track as the target sample the controller follows.
inline TargetSample target_of(const TrackSample& k) {
  TargetSample t;
  t.tick = k.tick;
  t.time_s = k.time_s;
  t.position_m = k.position_m;
  t.velocity_mps = k.velocity_mps;
  t.yaw_rad = k.yaw_rad;
  return t;
}

// world/walkers: the moving obstacles at a tick.
struct WalkerSample {
  math::Vec2 position_m = math::Vec2::Zero();    // centre of its base, world frame
  math::Vec2 velocity_mps = math::Vec2::Zero();  // world frame
  double radius_m = 0.0;
  double height_m = 0.0;
};
struct WalkersSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  std::vector<WalkerSample> walkers;
};

// sim/events of a contact that began (kind "crash" or "touchdown"), its fields as the IDL's
// SimEvent has them (units and frames there): what was hit, which one, how fast, how deep, where.
struct ContactSample {
  std::int64_t tick = 0;
  double time_s = 0.0;           // [s]
  std::uint32_t vehicle_id = 0;  // the vehicle that touched
  std::string kind;              // "crash" or "touchdown"
  std::string hit;               // "ground", "obstacle", "walker" or "vehicle"
  std::int64_t hit_index = -1;   // walker: index in world.walkers; vehicle: its vehicle_id
  double speed_mps = 0.0;        // ground: at the tick before; else at the contact's
  double clearance_m = 0.0;      // negative: how deep
  math::Vec3 position_m = math::Vec3::Zero();  // centre of mass, world frame
  std::string text;                            // for people
};

}  // namespace uav
