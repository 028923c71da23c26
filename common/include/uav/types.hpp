// Plain samples the service libraries exchange with their nodes (never DDS types in a library).
#pragma once

#include <array>
#include <cstdint>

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

}  // namespace uav
