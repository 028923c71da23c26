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

inline msg::Proximity to_msg(const ProximitySample& p, std::uint32_t vehicle_id) {
  msg::Proximity m;
  m.vehicle_id(vehicle_id);
  m.tick(p.tick);
  m.time_s(p.time_s);
  m.range_max_m(p.range_max_m);
  for (std::size_t i = 0; i < p.beams.size(); ++i) {
    const BeamSample& in = p.beams[i];
    msg::Beam& b = m.beams()[i];
    b.hit(in.hit);
    b.status(static_cast<std::uint8_t>(in.status));
    b.range_m(in.range_m);
    b.origin_m(to_array(in.origin_m));
    b.direction(to_array(in.direction));
    b.hit_point_m(to_array(in.hit_point_m));
    b.hit_velocity_mps(to_array(in.hit_velocity_mps));
  }
  return m;
}

inline ProximitySample from_msg(const msg::Proximity& m) {
  ProximitySample p;
  p.tick = m.tick();
  p.time_s = m.time_s();
  p.range_max_m = m.range_max_m();
  for (std::size_t i = 0; i < p.beams.size(); ++i) {
    const msg::Beam& in = m.beams()[i];
    BeamSample& b = p.beams[i];
    b.hit = in.hit();
    b.status = static_cast<BeamStatus>(in.status());
    b.range_m = in.range_m();
    b.origin_m = to_vec(in.origin_m());
    b.direction = to_vec(in.direction());
    b.hit_point_m = to_vec(in.hit_point_m());
    b.hit_velocity_mps = to_vec(in.hit_velocity_mps());
  }
  return p;
}

inline msg::ImuSample to_msg(const ImuSample& s, std::uint32_t vehicle_id) {
  msg::ImuSample m;
  m.vehicle_id(vehicle_id);
  m.tick(s.tick);
  m.time_s(s.time_s);
  m.dt_s(s.dt_s);
  m.accel_mps2(to_array(s.accel_mps2));
  m.gyro_radps(to_array(s.gyro_radps));
  return m;
}

inline ImuSample from_msg(const msg::ImuSample& m) {
  ImuSample s;
  s.tick = m.tick();
  s.time_s = m.time_s();
  s.dt_s = m.dt_s();
  s.accel_mps2 = to_vec(m.accel_mps2());
  s.gyro_radps = to_vec(m.gyro_radps());
  return s;
}

inline msg::PositionFix to_msg(const PositionFixSample& s, std::uint32_t vehicle_id) {
  msg::PositionFix m;
  m.vehicle_id(vehicle_id);
  m.tick(s.tick);
  m.time_s(s.time_s);
  m.measurement_time_s(s.measurement_time_s);
  m.position_m(to_array(s.position_m));
  m.sigma_m(to_array(s.sigma_m));
  return m;
}

inline PositionFixSample from_msg(const msg::PositionFix& m) {
  PositionFixSample s;
  s.tick = m.tick();
  s.time_s = m.time_s();
  s.measurement_time_s = m.measurement_time_s();
  s.position_m = to_vec(m.position_m());
  s.sigma_m = to_vec(m.sigma_m());
  return s;
}

inline msg::AltimeterSample to_msg(const AltimeterSample& s, std::uint32_t vehicle_id) {
  msg::AltimeterSample m;
  m.vehicle_id(vehicle_id);
  m.tick(s.tick);
  m.time_s(s.time_s);
  m.measurement_time_s(s.measurement_time_s);
  m.height_m(s.height_m);
  m.sigma_m(s.sigma_m);
  return m;
}

inline AltimeterSample from_msg(const msg::AltimeterSample& m) {
  AltimeterSample s;
  s.tick = m.tick();
  s.time_s = m.time_s();
  s.measurement_time_s = m.measurement_time_s();
  s.height_m = m.height_m();
  s.sigma_m = m.sigma_m();
  return s;
}

inline msg::VehicleEstimate to_msg(const EstimateSample& e, std::uint32_t vehicle_id) {
  msg::VehicleEstimate m;
  m.vehicle_id(vehicle_id);
  m.tick(e.tick);
  m.time_s(e.time_s);
  m.position_m(to_array(e.position_m));
  m.velocity_mps(to_array(e.velocity_mps));
  m.euler_rad(to_array(e.euler_rad));
  m.body_rates_radps(to_array(e.body_rates_radps));
  m.euler_rates_radps(to_array(e.euler_rates_radps));
  m.accel_bias_mps2(to_array(e.accel_bias_mps2));
  m.gyro_bias_radps(to_array(e.gyro_bias_radps));
  m.covariance(e.covariance);
  m.fixes_accepted(e.fixes_accepted);
  m.fixes_rejected(e.fixes_rejected);
  m.fix_nis(e.fix_nis);
  return m;
}

inline msg::TargetDetections to_msg(const DetectionsSample& f, std::uint32_t vehicle_id) {
  msg::TargetDetections m;
  m.vehicle_id(vehicle_id);
  m.tick(f.tick);
  m.time_s(f.time_s);
  m.measurement_time_s(f.measurement_time_s);
  for (const DetectionSample& d : f.detections) {
    msg::Detection out;
    out.azimuth_rad(d.azimuth_rad);
    out.elevation_rad(d.elevation_rad);
    out.range_m(d.range_m);
    out.sigma_bearing_rad(d.sigma_bearing_rad);
    out.sigma_range_m(d.sigma_range_m);
    m.detections().push_back(out);
  }
  return m;
}

inline DetectionsSample from_msg(const msg::TargetDetections& m) {
  DetectionsSample f;
  f.tick = m.tick();
  f.time_s = m.time_s();
  f.measurement_time_s = m.measurement_time_s();
  for (const msg::Detection& d : m.detections()) {
    DetectionSample x;
    x.azimuth_rad = d.azimuth_rad();
    x.elevation_rad = d.elevation_rad();
    x.range_m = d.range_m();
    x.sigma_bearing_rad = d.sigma_bearing_rad();
    x.sigma_range_m = d.sigma_range_m();
    f.detections.push_back(x);
  }
  return f;
}

inline msg::TargetTrack to_msg(const TrackSample& k, std::uint32_t vehicle_id) {
  msg::TargetTrack m;
  m.vehicle_id(vehicle_id);
  m.tick(k.tick);
  m.time_s(k.time_s);
  m.initialised(k.initialised);
  m.lost(k.lost);
  m.last_detection_s(k.last_detection_s);
  m.position_m(to_array(k.position_m));
  m.velocity_mps(to_array(k.velocity_mps));
  m.yaw_rad(k.yaw_rad);
  m.covariance(k.covariance);
  m.accepted(k.accepted);
  m.rejected(k.rejected);
  return m;
}

inline TrackSample from_msg(const msg::TargetTrack& m) {
  TrackSample k;
  k.tick = m.tick();
  k.time_s = m.time_s();
  k.initialised = m.initialised();
  k.lost = m.lost();
  k.last_detection_s = m.last_detection_s();
  k.position_m = to_vec(m.position_m());
  k.velocity_mps = to_vec(m.velocity_mps());
  k.yaw_rad = m.yaw_rad();
  k.covariance = m.covariance();
  k.accepted = m.accepted();
  k.rejected = m.rejected();
  return k;
}

inline msg::WalkerStates to_msg(const WalkersSample& w, std::uint32_t vehicle_id) {
  msg::WalkerStates m;
  m.vehicle_id(vehicle_id);
  m.tick(w.tick);
  m.time_s(w.time_s);
  for (const WalkerSample& p : w.walkers) {
    msg::WalkerInfo info;
    info.position_m(to_array(p.position_m));
    info.velocity_mps(to_array(p.velocity_mps));
    info.radius_m(p.radius_m);
    info.height_m(p.height_m);
    m.walkers().push_back(info);
  }
  return m;
}

inline WalkersSample from_msg(const msg::WalkerStates& m) {
  WalkersSample w;
  w.tick = m.tick();
  w.time_s = m.time_s();
  w.walkers.reserve(m.walkers().size());
  for (const msg::WalkerInfo& info : m.walkers()) {
    WalkerSample p;
    p.position_m = to_vec(info.position_m());
    p.velocity_mps = to_vec(info.velocity_mps());
    p.radius_m = info.radius_m();
    p.height_m = info.height_m();
    w.walkers.push_back(p);
  }
  return w;
}

// sim/events of a contact; from_msg reads any event's fields (a non-contact leaves hit empty).
inline msg::SimEvent to_msg(const ContactSample& c) {
  msg::SimEvent m;
  m.vehicle_id(c.vehicle_id);
  m.tick(c.tick);
  m.time_s(c.time_s);
  m.kind(c.kind.substr(0, 31));
  m.text(c.text.substr(0, 255));
  m.hit(c.hit.substr(0, 15));
  m.hit_index(c.hit_index);
  m.speed_mps(c.speed_mps);
  m.clearance_m(c.clearance_m);
  m.position_m(to_array(c.position_m));
  return m;
}
inline ContactSample from_msg(const msg::SimEvent& m) {
  ContactSample c;
  c.vehicle_id = m.vehicle_id();
  c.tick = m.tick();
  c.time_s = m.time_s();
  c.kind = m.kind().to_string();
  c.text = m.text().to_string();
  c.hit = m.hit().to_string();
  c.hit_index = m.hit_index();
  c.speed_mps = m.speed_mps();
  c.clearance_m = m.clearance_m();
  c.position_m = to_vec(m.position_m());
  return c;
}

}  // namespace uav
