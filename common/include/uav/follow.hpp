// The follow point (report section 2.6), computed here only: the controller's setpoint in its
// heading mode and the avoidance's virtual target (the direction that decides which way round an
// obstacle is passed) are both this point.
#pragma once

#include <cmath>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav {

// Where a vehicle flies relative to its person, in the person's heading frame.
struct FollowOffset {
  double behind_m = 1.2;  // d_f: along the heading, behind
  double left_m = 0.0;    // to the person's left (the report's lateral_offset)
  double up_m = 1.5;      // h: above the person's ground point
};

// A vehicle's offset: its controller section's (with its formation place, Scenario::controller_of).
inline FollowOffset follow_offset(const ControllerConfig& c) {
  return {c.follow_distance_m, c.lateral_offset_m, c.height_m};
}

// p_d = p_t - d_f (cos psi_t, sin psi_t, 0) + l (-sin psi_t, cos psi_t, 0) + (0, 0, h).
inline math::Vec3 follow_point(const TargetSample& person, const FollowOffset& o) {
  const double c = std::cos(person.yaw_rad), s = std::sin(person.yaw_rad);
  const double d = o.behind_m, l = o.left_m;
  return person.position_m + math::Vec3(-d * c - l * s, -d * s + l * c, o.up_m);
}

// Its velocity: the person's, plus the offset swung round at the person's yaw rate.
inline math::Vec3 follow_point_velocity(const TargetSample& person, const FollowOffset& o) {
  const double c = std::cos(person.yaw_rad), s = std::sin(person.yaw_rad);
  const double d = o.behind_m, l = o.left_m, w = person.yaw_rate_radps;
  return person.velocity_mps + math::Vec3(d * w * s - l * w * c, -d * w * c - l * w * s, 0.0);
}

}  // namespace uav
