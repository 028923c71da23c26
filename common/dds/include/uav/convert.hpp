// Conversions between the plain samples of the libraries and the DDS messages (nodes only).
#pragma once

#include <uav_msgs/uav_msgs.h>

#include <array>

#include "uav/types.hpp"

namespace uav {

inline std::array<double, 3> to_array(const math::Vec3& v) { return {v.x(), v.y(), v.z()}; }
inline math::Vec3 to_vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
inline std::array<double, 2> to_array(const math::Vec2& v) { return {v.x(), v.y()}; }
inline math::Vec2 to_vec(const std::array<double, 2>& a) { return {a[0], a[1]}; }

inline msg::VehicleState to_msg(const VehicleSample& s, std::uint32_t vehicle_id) {
  msg::VehicleState m;
  m.vehicle_id(vehicle_id);
  m.tick(s.tick);
  m.time_s(s.time_s);
  m.position_m(to_array(s.position_m));
  m.velocity_mps(to_array(s.velocity_mps));
  m.euler_rad(to_array(s.euler_rad));
  m.body_rates_radps(to_array(s.body_rates_radps));
  m.euler_rates_radps(to_array(s.euler_rates_radps));
  m.motors_cut(s.motors_cut);
  m.command_tick(s.command_tick);
  return m;
}

// The pose, velocity and rates of a vehicle/state or vehicle/estimate sample.
template <typename M>
VehicleSample vehicle_from_msg(const M& m) {
  VehicleSample s;
  s.tick = m.tick();
  s.time_s = m.time_s();
  s.position_m = to_vec(m.position_m());
  s.velocity_mps = to_vec(m.velocity_mps());
  s.euler_rad = to_vec(m.euler_rad());
  s.body_rates_radps = to_vec(m.body_rates_radps());
  s.euler_rates_radps = to_vec(m.euler_rates_radps());
  return s;
}

inline VehicleSample from_msg(const msg::VehicleState& m) {
  VehicleSample s = vehicle_from_msg(m);
  s.motors_cut = m.motors_cut();
  s.command_tick = m.command_tick();
  return s;
}

// An estimate as the vehicle sample the controller and avoidance fly on (motors_cut false and no
// command tick: the estimator knows neither).
inline VehicleSample from_msg(const msg::VehicleEstimate& m) { return vehicle_from_msg(m); }

inline msg::TargetState to_msg(const TargetSample& t, std::uint32_t vehicle_id) {
  msg::TargetState m;
  m.vehicle_id(vehicle_id);
  m.tick(t.tick);
  m.time_s(t.time_s);
  m.position_m(to_array(t.position_m));
  m.velocity_mps(to_array(t.velocity_mps));
  m.yaw_rad(t.yaw_rad);
  m.yaw_rate_radps(t.yaw_rate_radps);
  m.path_length_m(t.path_length_m);
  m.finished(t.finished);
  return m;
}

// The position, velocity and heading of a target/state or target/estimate sample.
template <typename M>
TargetSample target_from_msg(const M& m) {
  TargetSample t;
  t.tick = m.tick();
  t.time_s = m.time_s();
  t.position_m = to_vec(m.position_m());
  t.velocity_mps = to_vec(m.velocity_mps());
  t.yaw_rad = m.yaw_rad();
  return t;
}

inline TargetSample from_msg(const msg::TargetState& m) {
  TargetSample t = target_from_msg(m);
  t.yaw_rate_radps = m.yaw_rate_radps();
  t.path_length_m = m.path_length_m();
  t.finished = m.finished();
  return t;
}

// The tracker's person as the target sample the controller follows (predicted to the track's
// tick; its yaw the heading of its velocity).
inline TargetSample from_msg(const msg::TargetTrack& m) { return target_from_msg(m); }

inline msg::AvoidanceCommand to_msg(const AvoidanceSample& a, std::uint32_t vehicle_id) {
  msg::AvoidanceCommand m;
  m.vehicle_id(vehicle_id);
  m.tick(a.tick);
  m.time_s(a.time_s);
  m.force(to_array(a.force));
  m.repulsive(to_array(a.repulsive));
  m.vortex(to_array(a.vortex));
  m.blend_weight(a.blend_weight);
  m.avoid_mode(a.avoid_mode);
  m.obstacle_found(a.obstacle_found);
  m.closest_distance_m(a.closest_distance_m);
  m.sensing_ok(a.sensing_ok);
  return m;
}

inline AvoidanceSample from_msg(const msg::AvoidanceCommand& m) {
  AvoidanceSample a;
  a.tick = m.tick();
  a.time_s = m.time_s();
  a.force = to_vec(m.force());
  a.repulsive = to_vec(m.repulsive());
  a.vortex = to_vec(m.vortex());
  a.blend_weight = m.blend_weight();
  a.avoid_mode = m.avoid_mode();
  a.obstacle_found = m.obstacle_found();
  a.closest_distance_m = m.closest_distance_m();
  a.sensing_ok = m.sensing_ok();
  return a;
}

}  // namespace uav
