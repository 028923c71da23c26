// What a reader refuses: any NaN, Inf or out-of-range value in a received message. Every reader
// (dds::Reader) checks each sample with invalid_reason() before it reaches a service, so a lying
// or broken peer never propagates into a control law; refusals are counted and logged once per
// second. Ranges are physical sanity bounds, far outside any valid flight.
#pragma once

#include <uav_msgs/uav_msgs.h>

#include <cmath>
#include <string>

#include "uav/topic_table.hpp"

namespace uav::validate {

constexpr double kMaxPosition_m = 1e5;
constexpr double kMaxSpeed_mps = 1e3;
constexpr double kMaxRate_radps = 1e4;
constexpr double kMaxThrust_n = 1e4;
constexpr double kAngleSlack_rad = 1e-6;

namespace detail {
inline bool in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
template <std::size_t N>
bool all_in(const std::array<double, N>& a, double lo, double hi) {
  for (double v : a) {
    if (!in(v, lo, hi)) return false;
  }
  return true;
}
inline std::string common(long long tick, double time_s) {
  if (tick < -1) return "tick " + std::to_string(tick) + " < -1";
  if (!in(time_s, 0.0, 1e9)) return "time_s is not a finite time >= 0";
  return "";
}
}  // namespace detail

inline std::string invalid_reason(const msg::SimClock& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::in(m.dt_s(), 1e-6, 10.0)) return "dt_s out of (0, 10] s";
  return "";
}

namespace detail {
// The pose, velocity and rates of a vehicle/state or vehicle/estimate sample.
template <typename M>
std::string vehicle_reason(const M& m) {
  if (auto r = common(m.tick(), m.time_s()); !r.empty()) return r;
  const double pi = 3.14159265358979323846 + kAngleSlack_rad;
  if (!all_in(m.position_m(), -kMaxPosition_m, kMaxPosition_m)) return "position_m out of range";
  if (!all_in(m.velocity_mps(), -kMaxSpeed_mps, kMaxSpeed_mps)) return "velocity_mps out of range";
  if (!all_in(m.euler_rad(), -pi, pi) || std::abs(m.euler_rad()[1]) > pi / 2) {
    return "euler_rad outside the ZYX ranges";
  }
  if (!all_in(m.body_rates_radps(), -kMaxRate_radps, kMaxRate_radps)) return "body rates";
  // Euler rates are unbounded at the pitch singularity; only finiteness is required.
  for (double v : m.euler_rates_radps()) {
    if (!std::isfinite(v)) return "euler_rates_radps not finite";
  }
  return "";
}
}  // namespace detail

inline std::string invalid_reason(const msg::VehicleState& m) { return detail::vehicle_reason(m); }

inline std::string invalid_reason(const msg::TargetState& m) {
  using detail::all_in;
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!all_in(m.position_m(), -kMaxPosition_m, kMaxPosition_m)) return "position_m out of range";
  if (!all_in(m.velocity_mps(), -kMaxSpeed_mps, kMaxSpeed_mps)) return "velocity_mps out of range";
  if (!detail::in(m.yaw_rad(), -10.0, 10.0)) return "yaw_rad out of range";
  if (!detail::in(m.yaw_rate_radps(), -kMaxRate_radps, kMaxRate_radps)) return "yaw_rate_radps";
  if (!detail::in(m.path_length_m(), 0.0, 1e7)) return "path_length_m out of range";
  return "";
}

inline std::string invalid_reason(const msg::AvoidanceCommand& m) {
  using detail::all_in;
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  const double big = 1e6;  // the classical field is unbounded by design, but finite
  if (!all_in(m.force(), -big, big) || !all_in(m.repulsive(), -big, big) ||
      !all_in(m.vortex(), -big, big)) {
    return "force not finite";
  }
  if (!detail::in(m.blend_weight(), 0.0, 1.0)) return "blend_weight outside [0, 1]";
  if (!detail::in(m.closest_distance_m(), -1.0, kMaxPosition_m)) return "closest_distance_m";
  return "";
}

inline std::string invalid_reason(const msg::MotorCommand& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::all_in(m.thrust_n(), 0.0, kMaxThrust_n)) return "thrust_n outside [0, 1e4] N";
  return "";
}

inline std::string invalid_reason(const msg::Proximity& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::in(m.range_max_m(), 0.0, 1e3)) return "range_max_m out of range";
  for (const auto& b : m.beams()) {
    if (!detail::in(b.range_m(), 0.0, m.range_max_m() + 1e-9)) return "beam range out of range";
    if (!detail::all_in(b.hit_point_m(), -kMaxPosition_m, kMaxPosition_m) ||
        !detail::all_in(b.origin_m(), -kMaxPosition_m, kMaxPosition_m) ||
        !detail::all_in(b.direction(), -1.0 - 1e-9, 1.0 + 1e-9)) {
      return "beam geometry out of range";
    }
  }
  return "";
}

inline std::string invalid_reason(const msg::ImuSample& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::in(m.dt_s(), 0.0, 10.0)) return "dt_s out of [0, 10] s";
  if (!detail::all_in(m.accel_mps2(), -1e4, 1e4)) return "accel_mps2 out of range";
  if (!detail::all_in(m.gyro_radps(), -kMaxRate_radps, kMaxRate_radps)) return "gyro_radps";
  return "";
}
inline std::string invalid_reason(const msg::PositionFix& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::in(m.measurement_time_s(), 0.0, m.time_s())) return "measurement_time_s";
  if (!detail::all_in(m.position_m(), -kMaxPosition_m, kMaxPosition_m)) return "position_m";
  if (!detail::all_in(m.sigma_m(), 0.0, 1e4)) return "sigma_m out of range";
  return "";
}
inline std::string invalid_reason(const msg::AltimeterSample& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::in(m.measurement_time_s(), 0.0, m.time_s())) return "measurement_time_s";
  if (!detail::in(m.height_m(), -kMaxPosition_m, kMaxPosition_m)) return "height_m";
  if (!detail::in(m.sigma_m(), 0.0, 1e4)) return "sigma_m out of range";
  return "";
}
inline std::string invalid_reason(const msg::WindState& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::all_in(m.velocity_mps(), -kMaxSpeed_mps, kMaxSpeed_mps)) return "velocity_mps";
  if (!detail::all_in(m.mean_mps(), -kMaxSpeed_mps, kMaxSpeed_mps)) return "mean_mps";
  return "";
}
inline std::string invalid_reason(const msg::VehicleEstimate& m) {
  if (auto r = detail::vehicle_reason(m); !r.empty()) return r;
  for (double v : m.covariance()) {
    if (!std::isfinite(v)) return "covariance not finite";
  }
  return "";
}

inline std::string invalid_reason(const msg::TargetDetections& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!detail::in(m.measurement_time_s(), 0.0, m.time_s())) return "measurement_time_s";
  for (const auto& d : m.detections()) {
    if (!detail::in(d.azimuth_rad(), -10.0, 10.0) || !detail::in(d.elevation_rad(), -10.0, 10.0))
      return "detection bearing out of range";
    if (!detail::in(d.range_m(), 0.0, kMaxPosition_m)) return "detection range out of range";
    if (!detail::in(d.sigma_bearing_rad(), 0.0, 10.0) || !detail::in(d.sigma_range_m(), 0.0, 1e4))
      return "detection sigma out of range";
  }
  return "";
}
inline std::string invalid_reason(const msg::TargetTrack& m) {
  using detail::all_in;
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  if (!all_in(m.position_m(), -kMaxPosition_m, kMaxPosition_m)) return "position_m out of range";
  if (!all_in(m.velocity_mps(), -kMaxSpeed_mps, kMaxSpeed_mps)) return "velocity_mps out of range";
  if (!detail::in(m.yaw_rad(), -10.0, 10.0)) return "yaw_rad out of range";
  for (double v : m.covariance()) {
    if (!std::isfinite(v)) return "covariance not finite";
  }
  return "";
}
inline std::string invalid_reason(const msg::WalkerStates& m) {
  if (auto r = detail::common(m.tick(), m.time_s()); !r.empty()) return r;
  for (const auto& w : m.walkers()) {
    if (!detail::all_in(w.position_m(), -kMaxPosition_m, kMaxPosition_m) ||
        !detail::all_in(w.velocity_mps(), -kMaxSpeed_mps, kMaxSpeed_mps))
      return "walker out of range";
  }
  return "";
}

inline std::string invalid_reason(const msg::ControlDebug& m) {
  return detail::common(m.tick(), m.time_s());
}
inline std::string invalid_reason(const msg::ControlStatus& m) {
  return detail::common(m.tick(), m.time_s());
}
inline std::string invalid_reason(const msg::SimEvent& m) {
  return detail::common(m.tick(), m.time_s());
}
inline std::string invalid_reason(const msg::LockstepAck& m) {
  return m.tick() < -1 ? "tick < -1" : "";
}
inline std::string invalid_reason(const msg::SimEnd& m) { return m.tick() < 0 ? "tick < 0" : ""; }
inline std::string invalid_reason(const msg::ServiceHello& m) {
  return m.service().size() == 0 ? "no service name" : "";
}
inline std::string invalid_reason(const msg::OctomapMsg& m) {
  return detail::in(m.resolution_m(), 1e-4, 100.0) ? "" : "resolution_m out of range";
}
inline std::string invalid_reason(const msg::TargetPath& m) {
  if (m.x_m().size() != m.y_m().size()) return "x_m and y_m differ in length";
  for (std::size_t i = 0; i < m.x_m().size(); ++i) {
    if (!detail::in(m.x_m()[i], -kMaxPosition_m, kMaxPosition_m) ||
        !detail::in(m.y_m()[i], -kMaxPosition_m, kMaxPosition_m)) {
      return "waypoint out of range";
    }
  }
  return "";
}

// What a reader of `topic` refuses: as above, and an ack on another role's topic than the one it
// names. A role acknowledges only as itself: on sim/ack/ROLE only acks naming ROLE count (with
// DDS Security only ROLE may write there; without it this still keeps one service from
// answering for another). Last in the file: the template must see every overload above.
template <typename Msg>
std::string invalid_reason(const Msg& m, const std::string& /*topic*/) {
  return invalid_reason(m);
}
inline std::string invalid_reason(const msg::LockstepAck& m, const std::string& topic) {
  if (std::string why = invalid_reason(m); !why.empty()) return why;
  const std::string service = m.service().to_string();
  const std::string own = table::ack_topic(service);
  if (own == topic) return "";
  return "an ack naming '" + service + "' (tick " + std::to_string(m.tick()) +
         "): a role answers only as itself, on its own topic (" + own + ")";
}

}  // namespace uav::validate
