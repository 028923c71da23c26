#include "avoidance/vortex_field.hpp"

#include <algorithm>
#include <cmath>

namespace uav::avoidance {
namespace {

using math::Vec2;

double cube(double x) { return x * x * x; }

// One hit as the field sees it.
struct Contribution {
  Vec2 direction = Vec2::Zero();  // u_obs, toward the obstacle
  double clearance = 0.0;         // d [m]
  double strength = 0.0;          // sigma^3
  Vec2 repulsive = Vec2::Zero();  // F_rep
  Vec2 vortex = Vec2::Zero();     // F_vor
};

}  // namespace

double activation(double clearance_m, const AvoidanceConfig& config) {
  const double influence = config.influence_m;
  const double min_distance = config.min_distance_m;
  const double shaped = std::max(clearance_m, min_distance);
  // The scenario loader refuses min_distance >= influence; a degenerate band is a step.
  if (influence <= min_distance) return shaped < influence ? 1.0 : 0.0;
  return std::clamp((influence - shaped) / (influence - min_distance), 0.0, 1.0);
}

double classical_strength(double range_m, const AvoidanceConfig& config) {
  // Section 4.1: |F| = k (1/d - 1/d0) / d^2 for d <= d0, with d the distance from the vehicle's
  // centre; d0 is the same region as the shaped field's: influence on the clearance + radius.
  const double d0 = config.influence_m + config.drone_radius_m;
  if (range_m >= d0) return 0.0;
  return (1.0 / range_m - 1.0 / d0) / (range_m * range_m);
}

double blending_weight(double closest_clearance_m, const AvoidanceConfig& config) {
  const double entry = closest_clearance_m + config.d_soft;
  // The scenario loader refuses d_off <= d_on; a degenerate band is a step.
  if (config.d_off <= config.d_on) return entry < config.d_off ? 1.0 : 0.0;
  return cube(std::clamp((config.d_off - entry) / (config.d_off - config.d_on), 0.0, 1.0));
}

int rotation_direction(const Vec2& to_obstacle, const Vec2& to_target) {
  const double cross = to_obstacle.x() * to_target.y() - to_obstacle.y() * to_target.x();
  return cross < 0.0 ? -1 : 1;
}

Vec2 virtual_target(const TargetSample& target, const ControllerConfig& follow) {
  const double c = std::cos(target.yaw_rad);
  const double s = std::sin(target.yaw_rad);
  const double d = follow.follow_distance_m;
  const double l = follow.lateral_offset_m;
  return {target.position_m.x() - d * c - l * s, target.position_m.y() - d * s + l * c};
}

VortexField::VortexField(const AvoidanceConfig& config, const ControllerConfig& follow)
    : config_(config), follow_(follow) {}

void VortexField::reset() {
  avoid_mode_ = false;
  repulsive_ = Vec2::Zero();
  vortex_ = Vec2::Zero();
}

AvoidanceSample VortexField::step(const Input& in, double dt_s) {
  AvoidanceSample out;
  out.tick = in.vehicle.tick;
  out.time_s = in.vehicle.time_s;

  const Vec2 position = in.vehicle.position_m.head<2>();
  const Vec2 velocity = in.vehicle.velocity_mps.head<2>();
  // The direction that decides which way round each obstacle is passed (rho): toward the
  // virtual target, or along the velocity without a target; zero gives rho = +1.
  Vec2 to_target = Vec2::Zero();
  if (in.has_target) {
    to_target = virtual_target(in.target, follow_) - position;
  } else if (velocity.norm() > kMinDirectionSpeed_mps) {
    to_target = velocity;
  }

  // --- Field of every hit (sections 4.3, 4.4) --------------------------------------------------
  bool found = false;
  Contribution closest;
  Vec2 raw_repulsive = Vec2::Zero();
  Vec2 raw_vortex = Vec2::Zero();
  for (const Vec2& hit : in.hits_m) {
    const Vec2 offset = hit - position;
    const double range = offset.norm();
    if (!(range > kMinHitRange_m)) continue;  // no direction (also skips NaN)
    Contribution c;
    c.direction = offset / range;
    c.clearance = std::max(range - config_.drone_radius_m, 0.0);
    c.strength = config_.shaping ? cube(activation(c.clearance, config_))
                                 : classical_strength(range, config_);
    c.repulsive = -config_.repulsive_gain * c.strength * c.direction;
    const Vec2 tangent(-c.direction.y(), c.direction.x());
    c.vortex =
        config_.vortex_gain * c.strength * rotation_direction(c.direction, to_target) * tangent;
    if (!found || c.clearance < closest.clearance) closest = c;
    found = true;
    raw_repulsive += c.repulsive;
    raw_vortex += c.vortex;
  }
  if (config_.combine == AvoidanceConfig::Combine::kClosest) {
    raw_repulsive = found ? closest.repulsive : Vec2::Zero();
    raw_vortex = found ? closest.vortex : Vec2::Zero();
  }
  out.obstacle_found = found;
  out.closest_distance_m = found ? closest.clearance : -1.0;

  if (!config_.enabled) {
    reset();
    return out;
  }

  // --- Avoid mode (section 4.6) ----------------------------------------------------------------
  if (!config_.hysteresis) {
    avoid_mode_ = found && closest.clearance < config_.influence_m;
  } else if (avoid_mode_) {
    if (!found || closest.clearance > config_.d_off) avoid_mode_ = false;
  } else {
    if (found && closest.clearance < config_.d_on) avoid_mode_ = true;
  }
  out.avoid_mode = avoid_mode_;
  if (!avoid_mode_) {
    raw_repulsive = Vec2::Zero();
    raw_vortex = Vec2::Zero();
  }

  // --- 1. Smoothing (section 4.6), at the report's time constant -------------------------------
  if (config_.smoothing) {
    const double alpha = std::clamp(config_.smoothing_factor, 0.0, 1.0);
    const double a = dt_s > 0.0 ? 1.0 - std::pow(1.0 - alpha, dt_s / kReportStep_s) : 0.0;
    repulsive_ = (1.0 - a) * repulsive_ + a * raw_repulsive;
    vortex_ = (1.0 - a) * vortex_ + a * raw_vortex;
  } else {
    repulsive_ = raw_repulsive;
    vortex_ = raw_vortex;
  }
  out.repulsive = repulsive_;
  out.vortex = vortex_;

  // --- 2. Damping of the approach speed toward the closest hit ---------------------------------
  if (config_.damping && avoid_mode_) {
    const double approach_mps = std::max(0.0, velocity.dot(closest.direction));
    out.repulsive -= config_.damping_gain * (approach_mps / kDampingSpeed_mps) * closest.strength *
                     closest.direction;
  }

  // --- 3. Saturation, per component (section 4.6) ----------------------------------------------
  out.force = out.repulsive + out.vortex;
  if (config_.saturation) {
    const double limit = config_.max_force;
    out.force = out.force.cwiseMax(-limit).cwiseMin(limit);
  }

  // --- 4. Blending weight (section 4.5) --------------------------------------------------------
  out.blend_weight =
      config_.blending && avoid_mode_ ? blending_weight(closest.clearance, config_) : 0.0;
  return out;
}

}  // namespace uav::avoidance
