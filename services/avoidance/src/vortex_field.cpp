#include "avoidance/vortex_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace uav::avoidance {
namespace {

using math::Vec2;

double cube(double x) { return x * x * x; }

// sigma of section 4.3 with an explicit influence radius (the configured d0, or the doorway's d0').
double activation_within(double clearance_m, double influence, double min_distance) {
  const double shaped = std::max(clearance_m, min_distance);
  // The scenario loader refuses min_distance >= influence; a degenerate band is a step.
  if (influence <= min_distance) return shaped < influence ? 1.0 : 0.0;
  return std::clamp((influence - shaped) / (influence - min_distance), 0.0, 1.0);
}

// Section 4.1 with an explicit influence radius on the clearance (d0 or d0').
double classical_within(double range_m, double influence, double drone_radius) {
  // Section 4.1: |F| = k (1/d - 1/d0) / d^2 for d <= d0, with d the distance from the vehicle's
  // centre; d0 is the same region as the shaped field's: influence on the clearance + radius.
  const double d0 = influence + drone_radius;
  if (range_m >= d0) return 0.0;
  return (1.0 / range_m - 1.0 / d0) / (range_m * range_m);
}

// One hit as the field sees it.
struct Hit {
  Vec2 direction = Vec2::Zero();  // u_obs, toward the obstacle
  double clearance = 0.0;         // d [m], the real surface clearance
  double effective = 0.0;         // d' [m], d less the look-ahead (= d for a static hit)
  double effective_range = 0.0;   // |p_o - q| less the same look-ahead (classical law)
  bool moving = false;            // faster than moving_min_speed_mps (moving_obstacles on)
  Vec2 velocity = Vec2::Zero();   // u, the obstacle's horizontal velocity when moving
  Vec2 repulsive = Vec2::Zero();  // its F_rep, once the tick's d0 is known
};

constexpr double kDoorAheadClear = 0.86602540378443865;  // cos 30 deg

// A door seen from before it: a static hit ahead-left and one ahead-right of the way forward (the
// walls on either side of the opening, met by the diagonal beams), with no hit in between, within
// kDoorAheadClear of the way forward: the way forward is open between two walls. The beams across
// (E, W) meet the jambs only within the wall's thickness, too late to calm the approach.
bool door_ahead(const std::vector<Hit>& hits, std::size_t a, std::size_t b, const Vec2& forward) {
  const double f = forward.norm();
  if (!(f > 0.0)) return false;
  const Vec2 w = forward / f;
  const Vec2& da = hits[a].direction;
  const Vec2& db = hits[b].direction;
  if (!(da.dot(w) > 0.0 && db.dot(w) > 0.0)) return false;
  const double side_a = w.x() * da.y() - w.y() * da.x();
  const double side_b = w.x() * db.y() - w.y() * db.x();
  if (!(side_a * side_b < 0.0)) return false;
  for (const Hit& h : hits) {
    if (h.direction.dot(w) > kDoorAheadClear) return false;  // something straight ahead
  }
  return true;
}

// One hit's field.
struct Contribution {
  Vec2 direction = Vec2::Zero();
  double effective = 0.0;  // d'
  double strength = 0.0;   // sigma(d')^3, or the classical strength
  Vec2 repulsive = Vec2::Zero();
  Vec2 vortex = Vec2::Zero();
};

}  // namespace

double activation(double clearance_m, const AvoidanceConfig& config) {
  return activation_within(clearance_m, config.influence_m, config.min_distance_m);
}

double classical_strength(double range_m, const AvoidanceConfig& config) {
  return classical_within(range_m, config.influence_m, config.drone_radius_m);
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

int behind_rotation_direction(const Vec2& to_obstacle, const Vec2& obstacle_velocity) {
  const Vec2 tangent(-to_obstacle.y(), to_obstacle.x());
  return tangent.dot(obstacle_velocity) > 0.0 ? -1 : 1;
}

double approach_speed(const Vec2& to_obstacle, const Vec2& obstacle_velocity,
                      const Vec2& vehicle_velocity) {
  return std::max(0.0, -(obstacle_velocity - vehicle_velocity).dot(to_obstacle));
}

bool doorway_pair(const Vec2& to_a, const Vec2& to_b, const Vec2& forward) {
  if (!(to_a.dot(to_b) < kDoorwayCosine)) return false;
  const double forward_norm = forward.norm();
  if (!(forward_norm > 0.0)) return true;  // no way forward known: every opposite pair counts
  const Vec2 axis = to_a - to_b;           // non-zero: the two are more than 150 degrees apart
  return std::abs(axis.dot(forward)) <= kDoorwayAxisCosine * axis.norm() * forward_norm;
}

double doorway_stiffness(double centred_clearance_m, const AvoidanceConfig& config) {
  const double influence = doorway_influence(centred_clearance_m, config);
  const double min_distance = config.min_distance_m;
  if (config.shaping) {
    // d(sigma^3)/dd = -3 sigma^2 / (d0' - d_min) inside the band, 0 outside (sigma flat).
    if (!(centred_clearance_m > min_distance && centred_clearance_m < influence)) return 0.0;
    const double sigma = activation_within(centred_clearance_m, influence, min_distance);
    return 2.0 * config.repulsive_gain * 3.0 * sigma * sigma / (influence - min_distance);
  }
  // d/dr [(1/r - 1/R) / r^2] = -3 / r^4 + 2 / (R r^3), r the centre distance, R = d0' + radius.
  const double r = centred_clearance_m + config.drone_radius_m;
  const double big_r = influence + config.drone_radius_m;
  if (!(r > kMinHitRange_m && r < big_r)) return 0.0;
  return 2.0 * config.repulsive_gain * (3.0 / (r * r * r * r) - 2.0 / (big_r * r * r * r));
}

double doorway_damping(double centred_clearance_m, const AvoidanceConfig& config,
                       double accel_gain_mps2) {
  if (!(accel_gain_mps2 > 0.0)) return 0.0;
  return 2.0 * std::sqrt(doorway_stiffness(centred_clearance_m, config) / accel_gain_mps2);
}

double doorway_influence(double centred_clearance_m, const AvoidanceConfig& config) {
  const double floor = config.min_distance_m + kDoorwayMinBand_m;
  return std::min(config.influence_m,
                  std::max(centred_clearance_m + config.adaptive_margin_m, floor));
}

Vec2 virtual_target(const TargetSample& target, const FollowOffset& follow) {
  return follow_point(target, follow).head<2>();
}

VortexField::VortexField(const AvoidanceConfig& config, const FollowOffset& follow,
                         double avoidance_accel_gain)
    : config_(config), follow_(follow), avoidance_accel_gain_(avoidance_accel_gain) {}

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

  // --- Every hit: direction, clearance, look-ahead of a moving obstacle -----------------------
  std::vector<Hit> hits;
  hits.reserve(in.hits_m.size());
  double min_clearance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < in.hits_m.size(); ++i) {
    const Vec2 offset = in.hits_m[i] - position;
    const double range = offset.norm();
    if (!(range > kMinHitRange_m)) continue;  // no direction (also skips NaN)
    Hit h;
    h.direction = offset / range;
    h.clearance = std::max(range - config_.drone_radius_m, 0.0);
    h.effective = h.clearance;
    h.effective_range = range;
    if (config_.moving_obstacles && i < in.hit_velocities_mps.size()) {
      const Vec2& u = in.hit_velocities_mps[i];
      if (std::isfinite(u.x()) && std::isfinite(u.y()) && u.norm() > config_.moving_min_speed_mps) {
        h.moving = true;
        h.velocity = u;
        const double shift = std::min(
            approach_speed(h.direction, u, velocity) * config_.moving_lookahead_s, h.clearance);
        h.effective = h.clearance - shift;
        h.effective_range = std::max(range - shift, kMinHitRange_m);
      }
    }
    min_clearance = std::min(min_clearance, h.clearance);
    hits.push_back(h);
  }

  // --- Doorway: two static hits on opposite sides, across the way forward ---------------------
  double influence = config_.influence_m;
  bool doorway = false;
  double centred = std::numeric_limits<double>::infinity();  // c of the doorway pair
  Vec2 doorway_axis = Vec2::Zero();                          // n, from one wall to the other
  if (config_.adaptive_influence) {
    for (std::size_t a = 0; a < hits.size(); ++a) {
      if (hits[a].moving) continue;
      for (std::size_t b = a + 1; b < hits.size(); ++b) {
        if (hits[b].moving) continue;
        if (!doorway_pair(hits[a].direction, hits[b].direction, to_target) &&
            !door_ahead(hits, a, b, to_target)) {
          continue;
        }
        const double pair_centred = 0.5 * (hits[a].clearance + hits[b].clearance);
        if (pair_centred < centred) {
          centred = pair_centred;
          doorway_axis = (hits[a].direction - hits[b].direction).normalized();
        }
      }
    }
    if (centred + config_.adaptive_margin_m < config_.influence_m) {  // false for infinity
      doorway = true;
      influence = doorway_influence(centred, config_);
    }
  }

  // --- Field of every hit (sections 4.3, 4.4) --------------------------------------------------
  bool found = false;
  std::size_t closest_index = 0;
  Contribution closest;
  Vec2 raw_repulsive = Vec2::Zero();
  Vec2 raw_vortex = Vec2::Zero();
  for (std::size_t i = 0; i < hits.size(); ++i) {
    Hit& h = hits[i];
    Contribution c;
    c.direction = h.direction;
    c.effective = h.effective;
    c.strength = config_.shaping
                     ? cube(activation_within(h.effective, influence, config_.min_distance_m))
                     : classical_within(h.effective_range, influence, config_.drone_radius_m);
    c.repulsive = -config_.repulsive_gain * c.strength * c.direction;
    h.repulsive = c.repulsive;
    if (!doorway) {
      const Vec2 tangent(-c.direction.y(), c.direction.x());
      const bool behind =
          h.moving && std::abs(tangent.dot(h.velocity)) > config_.moving_min_speed_mps;
      const int rho = behind ? behind_rotation_direction(c.direction, h.velocity)
                             : rotation_direction(c.direction, to_target);
      c.vortex = config_.vortex_gain * c.strength * rho * tangent;
    }
    if (!found || c.effective < closest.effective) {
      closest = c;
      closest_index = i;
    }
    found = true;
    raw_repulsive += c.repulsive;
    raw_vortex += c.vortex;
  }
  if (config_.combine == AvoidanceConfig::Combine::kClosest) {
    raw_repulsive = found ? closest.repulsive : Vec2::Zero();
    raw_vortex = found ? closest.vortex : Vec2::Zero();
    // In a doorway the wall across from the closest hit pushes back: the closest static hit
    // opposite it (same pair test) adds its repulsion, so that centred the two cancel.
    if (doorway && !hits[closest_index].moving) {
      bool partnered = false;
      std::size_t partner = 0;
      for (std::size_t j = 0; j < hits.size(); ++j) {
        if (hits[j].moving || !doorway_pair(closest.direction, hits[j].direction, to_target)) {
          continue;
        }
        if (!partnered || hits[j].effective < hits[partner].effective) partner = j;
        partnered = true;
      }
      if (partnered) raw_repulsive += hits[partner].repulsive;
    }
  }
  out.obstacle_found = found;
  out.closest_distance_m = found ? min_clearance : -1.0;

  if (!config_.enabled) {
    reset();
    return out;
  }

  // --- Avoid mode (section 4.6) ----------------------------------------------------------------
  if (!config_.hysteresis) {
    avoid_mode_ = found && closest.effective < influence;
  } else if (avoid_mode_) {
    if (!found || closest.effective > config_.d_off) avoid_mode_ = false;
  } else {
    if (found && closest.effective < config_.d_on) avoid_mode_ = true;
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

  // --- 2b. Doorway damping across the doorway axis, critical for the two walls' centring -----
  if (doorway && avoid_mode_) {
    const double damping = doorway_damping(centred, config_, avoidance_accel_gain_);
    out.repulsive -= damping * velocity.dot(doorway_axis) * doorway_axis;
  }

  // --- 3. Saturation, per component (section 4.6) ----------------------------------------------
  out.force = out.repulsive + out.vortex;
  if (config_.saturation) {
    const double limit = config_.max_force;
    out.force = out.force.cwiseMax(-limit).cwiseMin(limit);
  }

  // --- 4. Blending weight (section 4.5) --------------------------------------------------------
  out.blend_weight =
      config_.blending && avoid_mode_ ? blending_weight(closest.effective, config_) : 0.0;
  return out;
}

}  // namespace uav::avoidance
